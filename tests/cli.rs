//! The `sqp-solve` command line: the JSON contracts of `model` and `dynamics`, and clear errors.

use serde_json::Value;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_sqp-solve");
const RH5: &str = "../shared/models/rh5v2";

fn run(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(BIN).args(args).output().expect("run sqp-solve");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(args: &[&str]) -> Value {
    let (ok, out, err) = run(args);
    assert!(ok, "sqp-solve {args:?} failed: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("not JSON ({e}): {out}"))
}

/// `DIR/summary.json` of a `solve --out DIR`.
/// The hybrid arm's problem file and an output directory of its own for test `tag`.
fn arm_case(tag: &str) -> (String, std::path::PathBuf) {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::env::temp_dir().join(format!("{tag}_{}", std::process::id()));
    (format!("{root}/problems/hybrid_arm_lift.toml"), dir)
}

fn summary_in(dir: &std::path::Path) -> Value {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn model_prints_counts_names_and_constraints_for_rh5v2() {
    let urdf = format!("{RH5}/RH5v2.urdf");
    let loops = format!("{RH5}/submechanisms.yml");
    let v = json(&["model", "--urdf", &urdf, "--loops", &loops]);
    let c = &v["counts"];
    // NOTES.md: 61 movable joints, 30 loop-closure scalars in 12 cuts, 20 active, 20 independent.
    assert_eq!(c["movable_joints"], 61);
    assert_eq!(c["loop_constraints"], 30);
    assert_eq!(c["loops"], 12);
    assert_eq!(c["active"], 20);
    assert_eq!(c["independent"], 20);
    assert_eq!(v["constraints"].as_array().unwrap().len(), 30);
    assert!(v["independent_joints"].as_array().unwrap().iter().any(|j| j == "ALElbow"));
    assert!(v["active_joints"].as_array().unwrap().iter().any(|j| j == "ALElbowAct"));
    let names: Vec<&str> =
        v["constraints"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert!(names.contains(&"ALElbowAct/loopTY") && names.contains(&"BodyActL/loopTX"));
}

#[test]
fn dynamics_prints_tau_matrices_and_frames_by_name() {
    let dir = std::env::temp_dir().join(format!("sqp_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let states = dir.join("states.json");
    std::fs::write(
        &states,
        r#"{"gravity": [0, 0, -9.81], "cases": [{"q": {"elbow": -0.5, "shoulder_pitch": 0.2}, "v": {"elbow": 0.3}, "a": {}}]}"#,
    )
    .unwrap();
    let v = json(&[
        "dynamics",
        "--urdf",
        "models/rrpr_arm.urdf",
        "--loops",
        "models/rrpr_arm.loops.toml",
        "--states",
        states.to_str().unwrap(),
        "--frames",
        "hand,forearm",
    ]);
    let names = v["joint_names"].as_array().unwrap();
    let n = names.len();
    let case = &v["cases"][0];
    assert_eq!(case["tau"].as_object().unwrap().len(), n);
    for key in ["mass_matrix", "dtau_dq", "dtau_dv"] {
        let m = case[key].as_array().unwrap();
        assert_eq!(m.len(), n);
        assert!(m.iter().all(|r| r.as_array().unwrap().len() == n));
    }
    // M is symmetric positive on the diagonal.
    let m = case["mass_matrix"].as_array().unwrap();
    let at = |i: usize, k: usize| m[i].as_array().unwrap()[k].as_f64().unwrap();
    for i in 0..n {
        assert!(at(i, i) > 0.0);
        for k in 0..n {
            assert!((at(i, k) - at(k, i)).abs() < 1e-14);
        }
    }
    let frames = case["frames"].as_object().unwrap();
    assert_eq!(frames.len(), 2);
    assert_eq!(frames["hand"]["rotation"].as_array().unwrap().len(), 3);
    // Unknown joint and frame names are errors naming them.
    std::fs::write(&states, r#"{"cases": [{"q": {"elbw": 0.1}}]}"#).unwrap();
    let (ok, _, err) =
        run(&["dynamics", "--urdf", "models/rrpr_arm.urdf", "--states", states.to_str().unwrap()]);
    assert!(!ok && err.contains("`elbw`"), "{err}");
    std::fs::write(&states, r#"{"cases": [{}]}"#).unwrap();
    let (ok, _, err) = run(&[
        "dynamics",
        "--urdf",
        "models/rrpr_arm.urdf",
        "--states",
        states.to_str().unwrap(),
        "--frames",
        "hnd",
    ]);
    assert!(!ok && err.contains("`hnd`"), "{err}");
}

#[test]
fn assemble_adds_configuration_residual_and_actuator_jacobian() {
    let urdf = format!("{RH5}/RH5v2.urdf");
    let loops = format!("{RH5}/submechanisms.yml");
    let v = json(&[
        "model",
        "--urdf",
        &urdf,
        "--loops",
        &loops,
        "--assemble",
        r#"{"ALElbow": -1.0}"#,
        "--actuator-limits",
        "problems/rh5v2_limits.toml",
    ]);
    let a = &v["assembly"];
    assert_eq!(a["q"].as_object().unwrap().len(), 61);
    assert!(a["max_loop_residual"].as_f64().unwrap() < 1e-12);
    let len = a["actuator_lengths"]["ALElbowAct"].as_f64().unwrap();
    assert!((len * 1000.0 - 244.28).abs() < 0.05, "{len}"); // NOTES.md table
    let j = &a["actuator_jacobian"];
    assert_eq!(j["rows"].as_array().unwrap().len(), 20);
    assert_eq!(j["cols"].as_array().unwrap().len(), 20);
    // A name that is not an independent joint is an error.
    let (ok, _, err) =
        run(&["model", "--urdf", &urdf, "--loops", &loops, "--assemble", r#"{"ALElbowAct": 0.1}"#]);
    assert!(
        !ok && err.contains("`ALElbowAct`") && err.contains("not an independent joint"),
        "{err}"
    );
}

#[test]
fn sweep_and_table_report_implied_limits() {
    let urdf = format!("{RH5}/RH5v2.urdf");
    let loops = format!("{RH5}/submechanisms.yml");
    let v = json(&[
        "model",
        "--urdf",
        &urdf,
        "--loops",
        &loops,
        "--sweep",
        "ALElbow:-1.8:0:36",
        "--actuator-limits",
        "problems/rh5v2_limits.toml",
    ]);
    assert_eq!(v["points"].as_array().unwrap().len(), 37);
    let p = &v["points"][0];
    assert!(p["lever_arms"]["ALElbowAct"].as_f64().unwrap() > 0.08);
    // torque = force x lever arm, speed = actuator speed / lever arm.
    let lever = p["lever_arms"]["ALElbowAct"].as_f64().unwrap();
    assert!((p["torque_limit"].as_f64().unwrap() - 921.0 * lever).abs() < 1e-9);
    assert!((p["speed_limit"].as_f64().unwrap() - 0.266 / lever).abs() < 1e-9);
    let (ok, out, err) = run(&[
        "model",
        "--urdf",
        &urdf,
        "--loops",
        &loops,
        "--lock",
        "HeadActC=0,HeadActL=0,HeadActR=0,HeadPitch=0,HeadRoll=0,HeadYaw=0",
        "--actuator-limits",
        "problems/rh5v2_limits.toml",
        "--table",
    ]);
    assert!(ok, "{err}");
    for joint in ["BodyPitch", "BodyRoll", "ALElbow", "ALWristPitch", "ALWristYaw"] {
        assert!(out.lines().any(|l| l.starts_with(&format!("| {joint} |"))), "{out}");
    }
    assert!(out.contains("107.45 to 141.41"), "Table II values next to ours: {out}");
}

#[test]
fn bad_inputs_give_clear_errors() {
    let (ok, _, err) = run(&["model", "--urdf", "missing.urdf"]);
    assert!(!ok && err.contains("missing.urdf"), "{err}");
    let (ok, _, err) = run(&["model", "--urdf", "models/rrpr_arm.urdf", "--sweep", "elbow:0:x:3"]);
    assert!(!ok && err.contains("`x`"), "{err}");
    let (ok, _, err) = run(&["model", "--urdf", "models/rrpr_arm.urdf", "--lock", "elbow"]);
    assert!(!ok && err.contains("NAME=VALUE"), "{err}");
    let (ok, _, err) = run(&["model", "--urdf", "models/rrpr_arm.urdf", "--table"]);
    assert!(!ok && err.contains("--actuator-limits"), "{err}");
    assert!(!err.contains("panicked"));
}

/// Limits too small to lift the payload: the solve ends unsolved, says so, and names the limits
/// at their bounds (the best iterate is still written).
#[test]
fn solve_with_infeasible_limits_reports_the_active_limits() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::env::temp_dir().join(format!("cli_infeasible_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let limits = std::fs::read_to_string(format!("{root}/problems/hybrid_arm_limits.toml"))
        .unwrap()
        // Too weak to lift, but not more than 10 times too weak to hold the start (such limits
        // are refused before the solve: ocp::checks::MAX_STATIC_RATIO).
        .replace("force = 450.0", "force = 40.0")
        .replace("force = 750.0", "force = 40.0")
        .replace("effort = 40.0", "effort = 2.0")
        .replace("effort = 30.0", "effort = 2.0")
        .replace("effort = 15.0", "effort = 2.0");
    std::fs::write(dir.join("limits.toml"), limits).unwrap();
    let problem = std::fs::read_to_string(format!("{root}/problems/hybrid_arm_lift.toml"))
        .unwrap()
        .replace("\"../models/", &format!("\"{root}/models/"))
        .replace("\"hybrid_arm_limits.toml\"", "\"limits.toml\"");
    std::fs::write(dir.join("p.toml"), problem).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sqp-solve"))
        .args(["solve", "p.toml", "--intervals", "10", "--max-iter", "15", "--quiet", "--out"])
        .arg(dir.join("out"))
        .args(["--qp", "sparse"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("NOT SOLVED"), "{err}");
    assert!(err.contains("say which constraints conflict"), "{err}");
    assert!(err.contains("limits at their bounds") && err.contains("elbow_act effort"), "{err}");
    let summary = summary_in(&dir.join("out"));
    assert_ne!(summary["status"], "solved");
}

/// A solve stopped while its iterate is feasible but not yet optimal says so and does not blame
/// conflicting constraints (the infeasible case is `solve_with_infeasible_limits_...` above).
#[test]
fn unconverged_feasible_solve_says_not_optimal_rather_than_conflict() {
    let (p, dir) = arm_case("cli_unconverged");
    let out = |name: &str| dir.join(name).to_string_lossy().into_owned();
    // The default solve needs 7 iterations; after 6 the iterate is feasible to about 1e-7.
    let (_, _, err) = run(&["solve", &p, "--quiet", "--max-iter", "6", "--out", &out("six")]);
    let s = summary_in(&dir.join("six"));
    assert_eq!(s["status"], "max_iterations", "{err}");
    assert!(s["solver"]["inf_pr"].as_f64().unwrap() <= 1e-6, "{}", s["solver"]);
    assert!(err.contains("it is feasible") && err.contains("not optimal to tolerance"), "{err}");
    assert!(!err.contains("conflict"), "{err}");
}

/// `solve` writes every output; a warm start from its own solution converges at once to the same
/// optimum, and one from the tree abstraction's plan (mapped through loop assembly) is accepted.
#[test]
fn solve_writes_outputs_and_warm_starts() {
    let (p, dir) = arm_case("cli_solve");
    let out = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let (ok, _, err) = run(&["solve", &p, "--quiet", "--out", &out("cold")]);
    assert!(ok, "{err}");
    for f in ["trajectory.json", "summary.json"] {
        assert!(dir.join("cold").join(f).is_file(), "{f} missing");
    }
    let svgs = std::fs::read_dir(dir.join("cold"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "svg"))
        .count();
    assert!(svgs >= 4, "{svgs} plots");
    let summary = |d: &str| summary_in(&dir.join(d));
    let cold = summary("cold");
    assert_eq!(cold["status"], "solved");
    let traj = format!("{}/trajectory.json", out("cold"));
    let (ok, _, err) = run(&["solve", &p, "--quiet", "--warm-start", &traj, "--out", &out("warm")]);
    assert!(ok, "{err}");
    let warm = summary("warm");
    assert_eq!(warm["status"], "solved");
    assert!(warm["iterations"].as_u64().unwrap() <= 2, "{}", warm["iterations"]);
    let (f0, f1) = (cold["objective"].as_f64().unwrap(), warm["objective"].as_f64().unwrap());
    assert!((f0 - f1).abs() <= 1e-6 * f0.abs(), "{f0} vs {f1}");
    let (ok, _, err) = run(&["solve", &p, "--quiet", "--variant", "tree", "--out", &out("tree")]);
    assert!(ok, "{err}");
    let tree = format!("{}/trajectory.json", out("tree"));
    let (ok, _, err) =
        run(&["solve", &p, "--quiet", "--warm-start", &tree, "--out", &out("fromtree")]);
    assert!(ok, "{err}");
    let ft = summary("fromtree");
    assert_eq!(ft["status"], "solved");
    let f2 = ft["objective"].as_f64().unwrap();
    assert!((f0 - f2).abs() <= 1e-6 * f0.abs(), "{f0} vs {f2}");
}

/// `--qp sparse` (and `--backend`, which implies it) solves the unreduced QP with the sparse
/// backend and reaches the structured backend's optimum; contradictory or unknown QP options are
/// rejected by name.
#[test]
fn qp_choice_is_honoured_and_checked() {
    let (p, dir) = arm_case("cli_qp");
    let out = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let objective = |d: &str| -> f64 {
        let s = summary_in(&dir.join(d));
        assert_eq!(s["status"], "solved", "{d}");
        s["objective"].as_f64().unwrap()
    };
    let (ok, log, err) = run(&["solve", &p, "--out", &out("structured")]);
    let log = format!("{log}{err}");
    assert!(ok && log.contains("QP backend riccati"), "{log}");
    let (ok, log, err) = run(&["solve", &p, "--out", &out("sparse"), "--qp", "sparse"]);
    let log = format!("{log}{err}");
    assert!(ok && log.contains("QP backend clarabel"), "{log}");
    let (ok, _, err) =
        run(&["solve", &p, "--quiet", "--out", &out("backend"), "--backend", "clarabel"]);
    assert!(ok, "{err}");
    let f = objective("structured");
    for d in ["sparse", "backend"] {
        let g = objective(d);
        assert!((f - g).abs() <= 1e-6 * f.abs(), "{d}: {f} vs {g}");
    }
    let (ok, _, err) = run(&["solve", &p, "--qp", "structured", "--backend", "osqp"]);
    assert!(!ok && err.contains("--qp sparse"), "{err}");
    let (ok, _, err) = run(&["solve", &p, "--qp", "dense"]);
    assert!(!ok && err.contains("--qp") && err.contains("'dense'"), "{err}");
    let (ok, _, err) = run(&["solve", &p, "--hessian", "exact"]);
    assert!(!ok && err.contains("--hessian") && err.contains("'exact'"), "{err}");
    assert!(!err.contains("panicked"));
}

/// Without the cargo feature `rerun`, `--rerun` and `view` fail before solving and say how to
/// build with it.
#[cfg(not(feature = "rerun"))]
#[test]
fn rerun_outputs_without_the_feature_say_how_to_build_it() {
    let (problem, dir) = arm_case("no_rerun");
    let (ok, _, err) = run(&["solve", &problem, "--out", dir.to_str().unwrap(), "--rerun"]);
    assert!(!ok && err.contains("--features rerun"), "{err}");
    assert!(
        !dir.join("trajectory.json").exists(),
        "solved although the recording cannot be written"
    );
    let (ok, _, err) = run(&["view", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("--features rerun"), "{err}");
}

/// `mpc` on the hybrid arm (plant payload +20 %, effort noise, a 10 N push): exit 0, every output
/// written, the summary's figures equal to the per-tick files' (the hand within 2 mm of the
/// target at the end, open loop at least 10x farther); bad `--push` and `--mismatch` values are
/// refused before solving, naming what is wrong.
#[test]
fn mpc_runs_closed_and_open_loop_and_writes_its_outputs() {
    let (p, dir) = arm_case("cli_mpc");
    let out = dir.join("mpc").to_string_lossy().into_owned();
    let args = [
        "mpc",
        &p,
        "--quiet",
        "--mismatch",
        "payload=+20%,noise=0.5%",
        "--push",
        "hand:10:0.5:0.1",
        "--horizon",
        "10",
        "--duration",
        "1.2",
        "--out",
        &out,
    ];
    let (ok, _, err) = run(&args);
    assert!(ok, "{err}");
    let d = dir.join("mpc");
    for f in ["closed_loop.json", "open_loop.json", "plan.json", "summary.json"] {
        assert!(d.join(f).is_file(), "{f} missing");
    }
    for f in ["tracking.svg", "commands.svg", "timing.svg", "loop_residual.svg"] {
        assert!(d.join(f).is_file(), "{f} missing");
    }
    let s = summary_in(&d);
    assert_eq!(s["plant"]["payload_factor"], 1.2);
    assert_eq!(s["mpc"]["ticks"], 120);
    let closed: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("closed_loop.json")).unwrap())
            .unwrap();
    assert_eq!(closed["ticks"].as_array().unwrap().len(), 120);
    let e_mpc = s["mpc"]["final_target_error"][0][1].as_f64().unwrap();
    let e_open = s["open_loop"]["final_target_error"][0][1].as_f64().unwrap();
    assert_eq!(closed["final_target_error"][0].as_f64().unwrap(), e_mpc);
    assert!(e_mpc < 2e-3 && e_open > 10.0 * e_mpc, "closed {e_mpc} m, open {e_open} m");
    assert!(s["mpc"]["max_loop_residual"].as_f64().unwrap() <= 1e-9);

    let bad = |extra: &[&str], says: &str| {
        let mut a = vec!["mpc", p.as_str(), "--quiet", "--out", out.as_str()];
        a.extend_from_slice(extra);
        let (ok, _, err) = run(&a);
        assert!(!ok && err.contains(says), "{extra:?}: {err}");
    };
    bad(&["--push", "no_such_frame:10:0.5:0.1"], "no_such_frame");
    bad(&["--push", "hand:10:0.5"], "FRAME:N:T0:DT");
    bad(&["--mismatch", "payload=20"], "percentage");
    bad(&["--mismatch", "mass=+20%"], "unknown key `mass`");
    let _ = std::fs::remove_dir_all(&dir);
}
