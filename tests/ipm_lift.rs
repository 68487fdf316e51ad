//! The interior-point solver on lift problems: the hybrid arm (its optimum against the SQP's,
//! and with the elbow force limit lowered to 100 N, where the Gauss-Newton SQP does not
//! converge, against IPOPT's optimum on the same transcription), RH5 tree-lower (the default
//! solver's hand-over of a linearly converging SQP, against the SQP alone), and the wall-time
//! limit of the command line (`--max-time`: status `time_limit`, outputs written, within the
//! limit + 0.5 s).

use hybrid_trajopt::io::problem_file::{ProblemFile, VariantKind};
use hybrid_trajopt::model::TreeLimitSet;
use hybrid_trajopt::ocp::{solve_problem, LiftProblem, NlpSolver, SolveOptions};
use hybrid_trajopt::{ProblemOptions, SolveStatus};
use std::process::Command;
use std::sync::{RwLock, RwLockReadGuard};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The wall-time test measures the solver's own clock, so it runs alone: it takes this lock for
/// writing, every other test of this file for reading (they still run in parallel with each
/// other, never beside the timed one).
static TIMING: RwLock<()> = RwLock::new(());

/// Held by every untimed test: it keeps the timed one waiting.
fn untimed() -> RwLockReadGuard<'static, ()> {
    TIMING.read().unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn arm(force_limit: Option<f64>) -> LiftProblem {
    let path = match force_limit {
        None => format!("{ROOT}/problems/hybrid_arm_lift.toml"),
        Some(f) => {
            // A copy of the problem whose limits file has the elbow actuator's force lowered
            // (README, "Where the Gauss-Newton SQP is weak").
            let dir = std::env::temp_dir().join(format!("ipm_arm_{f}_{}", std::process::id()));
            std::fs::create_dir_all(dir.join("problems")).unwrap();
            let limits = std::fs::read_to_string(format!("{ROOT}/problems/hybrid_arm_limits.toml"))
                .unwrap()
                .replace("force = 450.0", &format!("force = {f:.1}"));
            std::fs::write(dir.join("problems/limits.toml"), limits).unwrap();
            let problem = std::fs::read_to_string(format!("{ROOT}/problems/hybrid_arm_lift.toml"))
                .unwrap()
                .replace("hybrid_arm_limits.toml", "limits.toml")
                .replace("../models/", &format!("{ROOT}/models/"));
            let p = dir.join("problems/arm.toml");
            std::fs::write(&p, problem).unwrap();
            p.display().to_string()
        }
    };
    let file = ProblemFile::from_file(&path).unwrap();
    LiftProblem::from_file(&file, &ProblemOptions::default()).unwrap()
}

#[test]
fn hybrid_arm_lift_reaches_the_sqp_optimum() {
    let _untimed = untimed();
    let ipm =
        solve_problem(arm(None), SolveOptions { solver: NlpSolver::Ipm, ..Default::default() })
            .unwrap();
    let sqp = solve_problem(arm(None), SolveOptions::default()).unwrap();
    assert!(ipm.success() && sqp.success(), "{} / {}", ipm.summary.status, sqp.summary.status);
    assert_eq!(ipm.summary.status, SolveStatus::Solved);
    let (a, b) = (ipm.summary.objective, sqp.summary.objective);
    assert!((a - b).abs() <= 1e-6 * b.abs(), "IPM {a} vs SQP {b}");
}

/// IPOPT (exact Hessian, `python_ref/solve_ipopt.py`) reaches 3.9216310 on this transcription in
/// 73 iterations; the SQP does not converge in 500 (README).
#[test]
fn hybrid_arm_at_a_100_newton_elbow_limit_reaches_ipopts_optimum() {
    let _untimed = untimed();
    let r = solve_problem(
        arm(Some(100.0)),
        SolveOptions { solver: NlpSolver::Ipm, ..Default::default() },
    )
    .unwrap();
    assert_eq!(r.summary.status, SolveStatus::Solved);
    let ipopt = 3.9216310;
    let f = r.summary.objective;
    assert!((f - ipopt).abs() <= 1e-6 * ipopt + 5e-8, "IPM {f} vs IPOPT {ipopt}");
    assert!(r.summary.iterations <= 73, "{} iterations", r.summary.iterations);
    let ipm = r.ipm.as_ref().unwrap();
    assert!(ipm.timing.longest_linear_solve > 0.0);
}

/// The default solver ([`NlpSolver::Auto`]) at the elbow limits where the Gauss-Newton SQP
/// stalls (README: 150 N acceptable only after 207 iterations, 100 N not converged in 500):
/// the stall watch stops the SQP early (stalled, or converging linearly) and the interior point
/// ends `solved` at IPOPT's optimum (exact Hessian, `python_ref/solve_ipopt.py`: 1.0354851 in 38
/// iterations at 150 N, 3.9216310 in 73 at 100 N), in at most IPOPT's iterations counting
/// every run (direct attempt, payload continuation, SQP, interior point); `summary.json`'s
/// `solver.runs` says which ran.
#[test]
fn the_default_solver_hands_a_stalled_sqp_to_the_interior_point() {
    let _untimed = untimed();
    for (force, ipopt, ipopt_iterations) in [(150.0, 1.0354851, 38), (100.0, 3.9216310, 73)] {
        let r = solve_problem(arm(Some(force)), SolveOptions::default()).unwrap();
        let s = &r.summary;
        assert_eq!(s.status, SolveStatus::Solved, "{force} N");
        let f = s.objective;
        assert!((f - ipopt).abs() <= 1e-6 * ipopt + 5e-8, "{force} N: {f} vs IPOPT {ipopt}");
        let (last, sqp) = s.solver.runs.split_last().unwrap();
        assert_eq!((last.solver.as_str(), last.status), ("ipm", SolveStatus::Solved));
        for run in sqp {
            assert_eq!((run.solver.as_str(), run.status), ("sqp", SolveStatus::UserStop));
            let why = run.handed_over.as_deref().unwrap_or("");
            assert!(why.contains("stalled") || why.contains("linearly"), "{why}");
        }
        let light = s.solver.continuation.as_ref().map_or(0, |c| c.light_iterations);
        let own: usize = s.solver.runs.iter().map(|r| r.iterations).sum();
        assert_eq!(s.iterations, light + own);
        assert!(s.iterations <= ipopt_iterations, "{force} N: {} iterations", s.iterations);
    }
}

/// RH5 tree with the lower limit set (ALElbow needs 1.79x its effort limit to hold the start,
/// so a payload continuation is planned): the default solver solves it directly, hands the
/// linearly converging SQP to the interior point, and reaches the optimum of the SQP alone
/// without continuation (20 iterations, README) in fewer than 20 iterations in all.
#[test]
fn rh5_tree_lower_hands_a_linearly_converging_sqp_to_the_interior_point() {
    let _untimed = untimed();
    let options = ProblemOptions {
        variant: Some(VariantKind::Tree),
        tree_limits: Some(TreeLimitSet::Lower),
        model_dir: Some(format!("{ROOT}/../shared/models/rh5v2").into()),
        intervals: None,
    };
    let file = ProblemFile::from_file(format!("{ROOT}/problems/rh5_lift_15kg.toml")).unwrap();
    let problem = || LiftProblem::from_file(&file, &options).unwrap();
    let auto = solve_problem(problem(), SolveOptions::default()).unwrap().summary;
    let sqp =
        SolveOptions { solver: NlpSolver::Sqp, payload_continuation: false, ..Default::default() };
    let sqp = solve_problem(problem(), sqp).unwrap().summary;
    assert_eq!(auto.status, SolveStatus::Solved);
    assert_eq!(sqp.status, SolveStatus::Solved);
    let rel = (auto.objective - sqp.objective).abs() / sqp.objective;
    assert!(rel < 1e-7, "objectives {} vs {}", auto.objective, sqp.objective);
    assert!(auto.solver.continuation.is_none());
    let runs: Vec<(&str, SolveStatus)> =
        auto.solver.runs.iter().map(|r| (r.solver.as_str(), r.status)).collect();
    assert_eq!(runs, [("sqp", SolveStatus::UserStop), ("ipm", SolveStatus::Solved)]);
    let why = auto.solver.runs[0].handed_over.as_deref().unwrap_or("");
    assert!(why.contains("linearly"), "{why}");
    assert!(auto.iterations < 20, "{} iterations", auto.iterations);
}

/// Both solvers: `--max-time 3` on a case that needs longer (IPM: the 15 kg lift; SQP: 30 kg
/// per hand, with its payload continuation) ends `time_limit` (exit code 2) within 3.5 s.
#[test]
fn max_time_ends_with_time_limit_and_writes_the_outputs() {
    let _alone = TIMING.write().unwrap_or_else(|poisoned| poisoned.into_inner());
    for (solver, mass) in [("ipm", "7.5"), ("sqp", "30")] {
        time_limit_case(solver, mass);
    }
}

fn time_limit_case(solver: &str, mass: &str) {
    let dir = std::env::temp_dir().join(format!("time_limit_{solver}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_sqp-solve"))
        .args([
            "solve",
            &format!("{ROOT}/problems/rh5_lift_15kg.toml"),
            "--model-dir",
            &format!("{ROOT}/../shared/models/rh5v2"),
            "--solver",
            solver,
            "--payload-mass",
            mass,
            "--max-time",
            "3",
            "--quiet",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(summary["status"], "time_limit");
    let wall = summary["wall_time_s"].as_f64().unwrap();
    assert!(wall <= 3.5, "the solve took {wall} s with --max-time 3");
    assert!(dir.join("trajectory.json").exists());
    if solver == "ipm" {
        let msg = summary["solver"]["message"].as_str().unwrap();
        assert!(msg.contains("wall-time limit"), "{msg}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
