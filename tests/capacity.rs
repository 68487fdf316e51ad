//! The payload capacity study on our hybrid arm: the boundaries it reports are confirmed by direct
//! `sqp-solve solve --payload-mass` runs (liftable just below, not liftable just above, with the
//! reason; the full model's plans checked against the limits file read here), its files say the
//! same, an unconverged solve is never counted as liftable or infeasible, and bad options are
//! rejected before anything is written.
//!
//! The RH5 confirmation (full model, certified by Pinocchio) is `python_ref/confirm_capacity.py`,
//! run by `.ci/run`.

use hybrid_trajopt::io::output::{write_capacity_outputs, OutputDir};
use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::ocp::checks::check_start;
use hybrid_trajopt::study::{
    capacity, start_guard_top, with_payload_mass, CapacityJudge, CapacityOptions, CapacityVariant,
    Class, MassRange, Reason, Resolution, Verdict, WarmIpm,
};
use hybrid_trajopt::{LiftProblem, ProblemOptions, SolveStatus};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_sqp-solve");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn arm() -> String {
    format!("{ROOT}/problems/hybrid_arm_lift.toml")
}

fn temp(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("capacity_{tag}_{}", std::process::id()))
}

/// Runs `sqp-solve ARGS`: (exit code, stderr).
fn run(args: &[&str]) -> (i32, String) {
    let out = Command::new(BIN).args(args).output().expect("run sqp-solve");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A direct solve of the arm's tree abstraction (upper limit set) at `mass` from the default
/// guess: (summary.json, whether the mapped plan is executable, stderr).
fn direct_tree_solve(mass: f64, tag: &str) -> (Value, bool, String) {
    let out = temp(tag);
    let m = format!("{mass}");
    let o = out.display().to_string();
    let args =
        ["solve", &arm(), "--variant", "tree", "--tree-limits", "upper", "--payload-mass", &m];
    let (code, err) = run(&[&args[..], &["--quiet", "--out", &o]].concat());
    assert_eq!(code, 0, "direct solve at {mass} kg did not converge: {err}");
    let summary = read_json(&out.join("summary.json"));
    let line =
        err.lines().find(|l| l.contains("mapped into actuator space")).unwrap_or_else(|| {
            panic!("no actuator-space line for the tree plan: {err}");
        });
    let executable = line.ends_with(": executable");
    assert!(executable || line.contains("NOT executable"), "{line}");
    let _ = std::fs::remove_dir_all(&out);
    (summary, executable, err)
}

/// The tree abstraction with the upper limit set: the study brackets its capacity to 0.25 kg,
/// and solves run by hand at both ends of the bracket agree: just below, the plan reaches the
/// target and stays within every actuator limit once mapped into actuator space; just above, it
/// needs more than an actuator's force limit (the reason the study gives).
#[test]
fn arm_tree_upper_capacity_is_confirmed_by_direct_solves() {
    let file = ProblemFile::from_file(arm()).unwrap();
    let base = LiftProblem::builder_from_file(&file, &ProblemOptions::default()).unwrap();
    let options = CapacityOptions {
        variants: vec![CapacityVariant::TreeUpper],
        mass_range: MassRange { from: 0.0, to: Some(40.0) },
        ..CapacityOptions::default()
    };
    let report = capacity(&base, &options).unwrap();
    let v = &report.variants[0];
    assert_eq!(v.resolution, Resolution::Resolved, "{:#?}", v.solves);
    let (below, above) = (v.capacity_kg.unwrap(), v.upper_kg.unwrap());
    assert!(above > below && above - below <= 0.25 + 1e-9, "bracket [{below}, {above}]");
    assert_eq!(v.upper_class, Some(Class::NotLiftable));
    // Every solve after the first started from the nearest mass solved before it.
    for (i, r) in v.solves.iter().enumerate().skip(1) {
        let from = r.warm_start_from_kg.expect("warm start");
        let nearest = v.solves[..i]
            .iter()
            .filter(|p| p.status == SolveStatus::Solved)
            .map(|p| (p.mass_kg - r.mass_kg).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(((from - r.mass_kg).abs() - nearest).abs() < 1e-12, "solve {}", r.solve);
    }
    let reason = match &v.limited_by[..] {
        [Reason::ForceLimit { actuator, ratio }] => {
            assert!(*ratio > 1.0);
            actuator.clone()
        }
        other => panic!("expected a force limit at {above} kg, got {other:?}"),
    };

    // Just below: solved from the default guess, target reached, executable.
    let (s, executable, err) = direct_tree_solve(below, "below");
    assert_eq!(s["status"], "solved");
    let worst = s["tracking_error"].as_object().unwrap().values().map(|e| e.as_f64().unwrap());
    assert!(worst.fold(0.0, f64::max) <= 0.005, "{err}");
    assert!(executable, "at {below} kg the mapped plan is not executable: {err}");
    // Just above: solved, but the mapped plan needs more than the actuator's force limit.
    let (s, executable, err) = direct_tree_solve(above, "above");
    assert_eq!(s["status"], "solved");
    assert!(!executable, "at {above} kg the mapped plan is executable: {err}");
    assert!(err.contains(&format!("({reason} @")), "expected {reason} to be the limit: {err}");

    // The files say the same.
    let dir = temp("files");
    write_capacity_outputs(OutputDir::prepare(&dir).unwrap(), &report).unwrap();
    let j = read_json(&dir.join("capacity.json"));
    let jv = &j["variants"][0];
    assert_eq!(jv["variant"], "tree-upper");
    assert_eq!(jv["capacity_kg"].as_f64(), Some(below));
    assert_eq!(jv["solves"].as_array().unwrap().len(), v.solves.len());
    for key in ["mass_kg", "status", "objective", "max_tracking_error_m", "peak_force_ratio"] {
        assert!(jv["solves"][0].get(key).is_some(), "capacity.json solves lack {key}");
    }
    assert!(jv["solves"][0]["verdict"]["verdict"].is_string());
    let plan = read_json(&dir.join("tree-upper/trajectory.json"));
    assert_eq!(plan["model"]["payloads"][0]["mass"].as_f64(), Some(below));
    let above_plan = read_json(&dir.join("tree-upper-above/summary.json"));
    assert_eq!(above_plan["status"], "solved");
    let svg = std::fs::read_to_string(dir.join("capacity.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains(&format!(r#"data-variant="tree-upper" data-capacity-kg="{below}""#)));
    assert_eq!(svg.matches("<circle data-variant=\"tree-upper\"").count(), v.solves.len());
    let md = std::fs::read_to_string(dir.join("capacity.md")).unwrap();
    assert!(md.contains(&format!("| tree-upper | {below:.2} |")), "{md}");
    // The plan's multipliers start an interior-point solve at the same mass near its optimum:
    // it converges in fewer iterations than from the plan alone.
    let warm = |tag: &str, multipliers: bool| {
        let out = temp(tag).display().to_string();
        let plan = dir.join("tree-upper/trajectory.json").display().to_string();
        let mult = dir.join("tree-upper/multipliers.json").display().to_string();
        let m = format!("{below}");
        let problem = arm();
        let mut args = vec!["solve", &problem, "--variant", "tree", "--tree-limits", "upper"];
        args.extend(["--payload-mass", &m, "--warm-start", &plan, "--solver", "ipm"]);
        args.extend(["--quiet", "--out", &out]);
        if multipliers {
            args.extend(["--warm-multipliers", &mult, "--ipm", "mu_init=1e-4"]);
            args.extend(["--ipm", "bound_push=1e-6", "--ipm", "bound_frac=1e-6"]);
        }
        let (code, err) = run(&args);
        assert_eq!(code, 0, "{tag}: {err}");
        let s = read_json(&Path::new(&out).join("summary.json"));
        let _ = std::fs::remove_dir_all(&out);
        assert_eq!(s["status"], "solved", "{tag}");
        s["iterations"].as_u64().unwrap()
    };
    let (with, without) = (warm("with_mult", true), warm("without_mult", false));
    assert!(with < without, "{with} iterations with the multipliers, {without} without");
    // A second run may replace the output (plan subdirectories included).
    write_capacity_outputs(OutputDir::prepare(&dir).unwrap(), &report).unwrap();
    assert!(dir.join("tree-upper/summary.json").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Peak usage of every actuator of the arm's limits file in a full-model plan (trajectory.json),
/// read from the plan's joint speeds and actuator efforts and the limits file alone (not from the
/// library's actuator-space evaluation): actuator -> (max |u| / force, max |v| / speed).
fn full_plan_usage(traj: &Value) -> Vec<(String, f64, f64)> {
    let text = std::fs::read_to_string(format!("{ROOT}/problems/hybrid_arm_limits.toml")).unwrap();
    let limits: toml::Value = toml::from_str(&text).unwrap();
    let names: Vec<&str> =
        traj["joint_names"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    let acts: Vec<&str> =
        traj["actuator_names"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    let rows = |key: &str| -> Vec<Vec<f64>> {
        let rows = traj[key].as_array().unwrap().iter();
        rows.map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()).collect()
    };
    let (v, u) = (rows("v"), rows("u"));
    let mut out = Vec::new();
    for (group, force_key) in [("linear", "force"), ("motor", "effort")] {
        for g in limits[group].as_array().unwrap() {
            let (force, speed) = (g[force_key].as_float().unwrap(), g["speed"].as_float().unwrap());
            for j in g["joints"].as_array().unwrap() {
                let j = j.as_str().unwrap();
                let iv = names.iter().position(|n| *n == j).unwrap();
                let iu = acts.iter().position(|n| *n == j).unwrap();
                let peak_v = v.iter().map(|r| r[iv].abs()).fold(0.0, f64::max);
                let peak_u = u.iter().map(|r| r[iu].abs()).fold(0.0, f64::max);
                out.push((j.to_string(), peak_u / force, peak_v / speed));
            }
        }
    }
    out
}

/// The full arm, judged as the tree plans are (by default): the problem leaves the shoulder
/// motors' speeds free (`motor_speed = false`), and the study's capacity is where the plan first
/// turns a motor faster than its speed limit. Direct solves at both ends (from the study's plan
/// and multipliers, as its solves start) agree, checked on the plans' own speeds and efforts
/// against the limits file: just below, solved, target reached, every actuator within its force
/// and speed limits; just above, solved, the named motor beyond its speed limit. With the old
/// judgement (`imposed`) the same mass above counts as liftable.
#[test]
fn arm_full_capacity_is_where_its_plan_stops_being_executable() {
    let file = ProblemFile::from_file(arm()).unwrap();
    let base = LiftProblem::builder_from_file(&file, &ProblemOptions::default()).unwrap();
    let options = CapacityOptions {
        variants: vec![CapacityVariant::Full],
        mass_range: MassRange { from: 0.0, to: Some(40.0) },
        ..CapacityOptions::default()
    };
    assert_eq!(options.judge, CapacityJudge::Executable);
    let report = capacity(&base, &options).unwrap();
    let v = &report.variants[0];
    assert_eq!(v.resolution, Resolution::Resolved, "{:#?}", v.solves);
    let (below, above) = (v.capacity_kg.unwrap(), v.upper_kg.unwrap());
    assert!(above > below && above - below <= 0.25 + 1e-9, "bracket [{below}, {above}]");
    let motor = match &v.limited_by[..] {
        [Reason::SpeedLimit { actuator, ratio }] => {
            assert!(*ratio > 1.0 + 1e-6, "{ratio}");
            actuator.clone()
        }
        other => panic!("expected a speed limit at {above} kg, got {other:?}"),
    };
    assert!(motor.starts_with("shoulder_"), "{motor}: not a serial motor");
    let dir = temp("full_files");
    write_capacity_outputs(OutputDir::prepare(&dir).unwrap(), &report).unwrap();
    let j = read_json(&dir.join("capacity.json"));
    assert_eq!(j["judge"], "executable");
    let md = std::fs::read_to_string(dir.join("capacity.md")).unwrap();
    assert!(md.contains(&format!("{motor} needs")), "{md}");

    let direct = |mass: f64, plan: &Path, mult: &Path, tag: &str| -> (Value, Value) {
        let out = temp(tag);
        let (m, o) = (format!("{mass}"), out.display().to_string());
        let (plan, mult) = (plan.display().to_string(), mult.display().to_string());
        let problem = arm();
        let mut args = vec!["solve", &problem, "--payload-mass", &m, "--warm-start", &plan];
        args.extend(["--solver", "ipm", "--warm-multipliers", &mult, "--ipm", "mu_init=1e-4"]);
        args.extend(["--ipm", "bound_push=1e-6", "--ipm", "bound_frac=1e-6"]);
        args.extend(["--quiet", "--out", &o]);
        let (code, err) = run(&args);
        assert_eq!(code, 0, "direct solve at {mass} kg: {err}");
        let r = (read_json(&out.join("summary.json")), read_json(&out.join("trajectory.json")));
        let _ = std::fs::remove_dir_all(&out);
        r
    };
    let (plan, mult) = (dir.join("full/trajectory.json"), dir.join("full/multipliers.json"));
    let (s, traj) = direct(below, &plan, &mult, "full_below");
    assert_eq!(s["status"], "solved");
    let worst = s["tracking_error"].as_object().unwrap().values().map(|e| e.as_f64().unwrap());
    assert!(worst.fold(0.0, f64::max) <= 0.005);
    for (a, force, speed) in full_plan_usage(&traj) {
        assert!(force <= 1.0 + 1e-6 && speed <= 1.0 + 1e-6, "{below} kg: {a} {force} {speed}");
    }
    let (s, traj) = direct(above, &plan, &mult, "full_above");
    assert_eq!(s["status"], "solved");
    let usage = full_plan_usage(&traj);
    let (_, _, speed) = usage.iter().find(|(a, _, _)| *a == motor).unwrap();
    assert!(*speed > 1.0 + 1e-6, "{above} kg: {motor} at {speed} x its speed limit");
    let _ = std::fs::remove_dir_all(&dir);

    // The old judgement: the same masses, the full plan on its imposed limits only.
    let imposed = CapacityOptions {
        judge: CapacityJudge::Imposed,
        mass_range: MassRange { from: 0.0, to: Some(above) },
        ..options
    };
    let report = capacity(&base, &imposed).unwrap();
    let v = &report.variants[0];
    assert_eq!((v.resolution, v.capacity_kg), (Resolution::RangeTop, Some(above)), "{v:#?}");
    let top = v.solves.iter().find(|r| (r.mass_kg - above).abs() < 1e-9).unwrap();
    assert_eq!((&top.verdict, top.executable), (&Verdict::Liftable, false));
}

/// With 3 iterations per solve nothing converges on the full arm (its SQP lift takes 7): every
/// solve is unknown, none is counted liftable or infeasible, and the study says it found nothing
/// rather than a capacity. With the default solver choice (`auto`) the first mass is solved by
/// the SQP, then again by the interior-point solver from the same start, and every later solve
/// by the interior-point solver only.
#[test]
fn unconverged_solves_are_unknown_not_infeasible() {
    let file = ProblemFile::from_file(arm()).unwrap();
    let base = LiftProblem::builder_from_file(&file, &ProblemOptions::default()).unwrap();
    let options = CapacityOptions {
        variants: vec![CapacityVariant::Full],
        max_iter: 3,
        ..CapacityOptions::default()
    };
    let report = capacity(&base, &options).unwrap();
    let v = &report.variants[0];
    assert!(!v.solves.is_empty());
    for r in &v.solves {
        assert_ne!(r.status, SolveStatus::Solved);
        assert!(
            matches!(&r.verdict, Verdict::Unknown { cause } if *cause == r.status.name()),
            "{:?}",
            r.verdict
        );
    }
    assert_eq!(v.resolution, Resolution::UnknownBelow);
    assert_eq!((v.capacity_kg, v.upper_kg), (None, Some(0.0)));
    let first = v.solves[0].first_attempt.as_ref().expect("the SQP's attempt is recorded");
    assert_eq!((first.solver.as_str(), first.iterations), ("sqp", 3));
    assert_eq!(v.solves[0].solver, "ipm");
    for r in &v.solves[1..] {
        assert_eq!((r.solver.as_str(), r.first_attempt.is_none()), ("ipm", true), "{r:?}");
    }
    assert!(v.limited_by.is_empty());
}

/// Options that make no sense are rejected with a message naming them, and nothing is written.
#[test]
fn bad_capacity_options_are_rejected_and_nothing_is_written() {
    let out = temp("bad");
    let o = out.display().to_string();
    let cases: &[(&[&str], &str)] = &[
        (&["--mass-range", "5:2"], "must be above FROM"),
        (&["--mass-range=-1:3"], "FROM must be a finite mass >= 0"),
        (&["--mass-range", "abc"], "expected FROM:TO"),
        (&["--mass-range", "1:x"], "`x` in `1:x` is not a number"),
        (&["--mass-range", "0:inf"], "TO must be finite"),
        (&["--tolerance", "0"], "tolerance: must be a finite number > 0"),
        (&["--tolerance", "NaN"], "tolerance: must be a finite number > 0"),
        (&["--mass-range", "0:1", "--tolerance", "2"], "is not smaller than the mass range"),
        (&["--target-tolerance=-5"], "target tolerance: must be a finite number > 0"),
        (&["--target-tolerance", "0.005"], "--target-tolerance is in mm (5 = 5 mm)"),
        (&["--variants", "full,tree-sideways"], "unknown variant `tree-sideways`"),
        (&["--variants", "full,full"], "`full` is listed twice"),
        (&["--variants", ""], "unknown variant ``"),
        (&["--jobs", "0"], "--jobs: expected at least 1"),
        (&["--max-iter", "0"], "max iter: must be >= 1"),
        (&["--judge", "sideways"], "invalid value 'sideways' for '--judge"),
    ];
    let problem = arm();
    for (extra, message) in cases {
        let args = [&["capacity", problem.as_str(), "--out", &o], *extra].concat();
        let (code, err) = run(&args);
        assert_eq!(code, 1, "{extra:?}: {err}");
        assert!(err.contains(message), "{extra:?}: expected `{message}` in: {err}");
        assert!(!out.exists(), "{extra:?}: {} was written", out.display());
    }
    // A problem without payloads has no mass to vary.
    let text = std::fs::read_to_string(arm()).unwrap();
    let text = text
        .replace("\"../models/", &format!("\"{ROOT}/models/"))
        .replace(
            "\"hybrid_arm_limits.toml\"",
            &format!("\"{ROOT}/problems/hybrid_arm_limits.toml\""),
        )
        .lines()
        .filter(|l| !l.starts_with("payloads"))
        .collect::<Vec<_>>()
        .join("\n");
    let p = temp("no_payload.toml");
    std::fs::write(&p, text).unwrap();
    let (code, err) = run(&["capacity", &p.display().to_string(), "--out", &o]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("has no payloads"), "{err}");
    assert!(!out.exists());
    let (code, err) = run(&["solve", &arm(), "--payload-mass=-2", "--out", &o]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("payload mass: must be a finite mass >= 0 kg"), "{err}");
    assert!(!out.exists());
    let _ = std::fs::remove_file(&p);
}

/// The largest mass the start guard accepts, computed from the hold efforts' affinity in the
/// payload mass, agrees with the guard itself (`check_start`): accepted at it, refused one grid
/// step (0.01 kg) above it; and a study's range stops there (`start_guard_kg`).
#[test]
fn the_start_guard_top_is_where_check_start_starts_refusing() {
    let file = ProblemFile::from_file(arm()).unwrap();
    let base = LiftProblem::builder_from_file(&file, &ProblemOptions::default()).unwrap();
    let top = start_guard_top(&base, 0.25).unwrap().expect("the arm's efforts grow with mass");
    assert!(top > 1.0, "{top} kg");
    check_start(&with_payload_mass(&base, top).unwrap().build().unwrap())
        .unwrap_or_else(|e| panic!("refused at the guard top {top} kg: {e}"));
    let e = check_start(&with_payload_mass(&base, top + 0.01).unwrap().build().unwrap())
        .expect_err("accepted above the guard top");
    assert!(e.to_string().contains("cannot be held against gravity"), "{e}");
    let options = CapacityOptions {
        variants: vec![CapacityVariant::Full],
        mass_range: MassRange { from: top + 1.0, to: None },
        ..CapacityOptions::default()
    };
    let e = capacity(&base, &options).unwrap_err().to_string();
    assert!(e.contains("start guard"), "{e}");
}

/// The reach of multiplier-started solves grows after fast solves, shrinks after slow or failed
/// ones, within its bounds.
#[test]
fn the_warm_reach_adapts_within_its_bounds() {
    let w = WarmIpm::default();
    let mut r = w.max_step;
    for _ in 0..20 {
        r = w.adapt(r, w.fast_iter, true);
    }
    assert_eq!(r, w.max_reach);
    assert_eq!(w.adapt(r, w.fast_iter + 1, true), r);
    for _ in 0..40 {
        r = w.adapt(r, 2 * w.fast_iter + 1, true);
    }
    assert_eq!(r, w.min_reach);
    let r = w.adapt(w.max_step, 1, false);
    assert!(r < w.max_step);
}

/// `solve --warm-multipliers` needs the plan and the interior point, and names a bad file.
#[test]
fn warm_multipliers_are_checked() {
    let out = temp("warm_mult");
    let o = out.display().to_string();
    let (code, err) = run(&["solve", &arm(), "--warm-multipliers", "x.json", "--out", &o]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("needs --warm-start"), "{err}");
    std::fs::create_dir_all(&out).unwrap();
    let (code, err) = run(&["solve", &arm(), "--out", &o, "--quiet"]);
    assert_eq!(code, 0, "{err}");
    let plan = out.join("trajectory.json").display().to_string();
    let o2 = format!("{o}-2");
    let args = ["solve", &arm(), "--warm-start", &plan, "--warm-multipliers", &plan];
    let (code, err) = run(&[&args[..], &["--out", &o2]].concat());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("use it with --solver ipm"), "{err}");
    let (code, err) = run(&[&args[..], &["--solver", "ipm", "--out", &o2]].concat());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("trajectory.json"), "{err}");
    assert!(!Path::new(&o2).exists());
    let _ = std::fs::remove_dir_all(&out);
}
