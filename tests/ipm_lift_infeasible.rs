//! A truly infeasible lift ends `locally_infeasible`, naming the conflicting limits, and its
//! feasible neighbours are solved (issue 12's infeasibility acceptance).
//!
//! The case is `problems/rrpr_elbow_stop.toml`: our RRPR arm's tree abstraction with the shoulder
//! locked, so that only the elbow moves (nq = nv = 1), starting at rest with the arm straight, the
//! elbow at its upper position bound, and gravity pushing it further into that bound. The
//! independent reference is a closed form on the first interval alone (a relaxation of the whole
//! problem): its rows are `M a₀ + g(q₀) − u₀ = 0`, `v₁ = dt a₀`, `q₁ = q₀ + dt v₁` with `v₀ = 0`,
//! so the bound `q₁ ≤ q_max = q₀` forces `a₀ ≤ 0` and hence `u₀ = M a₀ + g ≤ g` (M > 0). With
//! `g < u_min` (the hold torque beyond the torque limit) no `u₀` within its limits exists: the
//! problem is infeasible, whatever happens after the first interval. With `g ≥ u_min` the arm can
//! at least be held at the stop; the solver must then not claim infeasibility (it solves it).

use hybrid_trajopt::algorithms::{crba, rnea};
use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::ocp::LiftProblem;
use hybrid_trajopt::ProblemOptions;
use serde_json::Value;
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const BIN: &str = env!("CARGO_BIN_EXE_sqp-solve");

fn problem_path() -> String {
    format!("{ROOT}/problems/rrpr_elbow_stop.toml")
}

/// The closed form at the start with `mass` kg at the hand: `(g, M, u_min, dt)` of the elbow.
fn first_interval(mass: f64) -> (f64, f64, f64, f64) {
    let file = ProblemFile::from_file(problem_path()).unwrap();
    let p = LiftProblem::from_file(&file, &ProblemOptions::default())
        .unwrap()
        .with_payload("hand", mass)
        .unwrap();
    let model = p.model();
    assert_eq!(model.nv(), 1, "only the elbow moves");
    assert_eq!(model.joints()[0].name, "elbow");
    let b = p.bounds();
    let q0 = p.q0()[0];
    assert_eq!(p.v0()[0], 0.0, "the start is at rest");
    assert_eq!(q0, b.q_upper[0], "the start is at the elbow's upper bound");
    let mut data = model.create_data();
    let g = rnea(model, &mut data, &[q0], &[0.0], &[0.0]).unwrap()[0];
    let m = crba(model, &mut data, &[q0]).unwrap()[(0, 0)];
    assert!(m > 0.0);
    (g, m, b.u_lower[0], p.dt())
}

/// `sqp-solve solve P --payload-mass MASS --quiet`: its summary.json.
fn solve(mass: f64, tag: &str) -> Value {
    let dir = std::env::temp_dir().join(format!("elbow_stop_{tag}_{}", std::process::id()));
    let out = Command::new(BIN)
        .args(["solve", &problem_path(), "--quiet", "--payload-mass", &mass.to_string()])
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_else(|e| {
        panic!("no summary.json ({e}): {}", String::from_utf8_lossy(&out.stderr))
    });
    let _ = std::fs::remove_dir_all(&dir);
    serde_json::from_str(&text).unwrap()
}

#[test]
fn the_closed_form_separates_the_infeasible_mass_from_its_feasible_neighbour() {
    // Gravity pushes the straight elbow into its upper bound (the hold torque is negative).
    let (g20, m20, u_min, dt) = first_interval(20.0);
    let (g10, _, u_min10, _) = first_interval(10.0);
    assert_eq!(u_min, u_min10);
    assert!(g20 < 0.0 && g10 < 0.0);
    // The solver relaxes the bound by 1e-8 (`bound_relax_factor`): a₀ ≤ 1e-8 / dt², so
    // u₀ ≤ g + M 1e-8 / dt²; 20 kg is infeasible even so, by a wide margin.
    let slack = m20 * 1e-8 / (dt * dt);
    assert!(g20 + slack < u_min - 10.0, "20 kg: hold torque {g20} vs limit {u_min}");
    // 10 kg: the elbow can be held at the stop (u₀ = g within the limit).
    assert!(g10 > u_min + 5.0, "10 kg: hold torque {g10} vs limit {u_min}");
}

#[test]
fn the_infeasible_lift_ends_locally_infeasible_naming_the_elbow_effort() {
    let (g, _, u_min, _) = first_interval(20.0);
    let s = solve(20.0, "20kg");
    assert_eq!(s["status"], "locally_infeasible", "{s:#}");
    let v = &s["solver"]["infeasibility"];
    assert!(v["certificate"].as_str().unwrap().contains("stationary point"), "{v:#}");
    // The conflicting limit: the elbow's effort at the lower torque limit on every interval.
    let saturated = v["saturated"].as_array().unwrap();
    let effort = saturated
        .iter()
        .find(|e| e["name"] == "elbow" && e["limit"] == "effort")
        .unwrap_or_else(|| panic!("the elbow effort is not named: {v:#}"));
    assert!((effort["bound"].as_f64().unwrap() - u_min).abs() <= 1e-6 * u_min.abs(), "{v:#}");
    assert_eq!(effort["count"], effort["of"], "{v:#}");
    // The unmet rows are the elbow's dynamics, by at least what the closed form says the first
    // interval lacks (g − u_min < 0: the torque short of holding the arm at the stop).
    let unmet = v["unmet"].as_array().unwrap();
    let dynamics = unmet
        .iter()
        .find(|e| e["kind"] == "dynamics" && e["name"] == "elbow")
        .unwrap_or_else(|| panic!("the elbow dynamics are not named: {v:#}"));
    assert!(dynamics["max_residual"].as_f64().unwrap() >= (u_min - g) * (1.0 - 1e-6), "{v:#}");
}

#[test]
fn the_feasible_neighbour_is_solved() {
    let s = solve(10.0, "10kg");
    assert_eq!(s["status"], "solved", "{s:#}");
    for (kind, v) in s["constraint_violation"].as_object().unwrap() {
        assert!(v.as_f64().unwrap() <= 1e-6, "{kind}: {s:#}");
    }
}
