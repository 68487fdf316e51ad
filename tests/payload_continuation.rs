//! Payload continuation (`ocp::continuation`): a lift whose start the actuators cannot hold
//! still is solved at lighter payloads first. Checked: the light stage's payload scale is the
//! exact one (its hold efforts, recomputed by inverse statics, put the binding actuator at
//! `HOLD_FRACTION` of its limit), no continuation where the start can be held, and a heavy
//! hybrid-arm lift solved with the continuation reaches the optimum of the direct solve.

use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::ocp::continuation::{plan, HOLD_FRACTION};
use hybrid_trajopt::ocp::static_efforts;
use hybrid_trajopt::ocp::{solve_problem, LiftProblem, SolveOptions, SolveStatus, StallSettings};
use hybrid_trajopt::ProblemOptions;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The hybrid-arm lift with `mass` (kg) at the hand.
fn arm(mass: f64) -> LiftProblem {
    let file = ProblemFile::from_file(format!("{ROOT}/problems/hybrid_arm_lift.toml")).unwrap();
    let p = LiftProblem::from_file(&file, &ProblemOptions::default()).unwrap();
    let frame = p.source().payloads[0].frame.clone();
    p.with_payload(&frame, mass).unwrap()
}

/// Largest hold effort over its limit.
fn worst_hold_ratio(p: &LiftProblem) -> f64 {
    let (u, _) = static_efforts(p).unwrap();
    let b = p.bounds();
    (0..u.len())
        .map(|a| u[a].abs() / b.u_upper[a].min(-b.u_lower[a]))
        .filter(|r| r.is_finite())
        .fold(0.0, f64::max)
}

#[test]
fn the_light_stage_holds_the_start_at_the_hold_fraction() {
    // 3 kg (the file's payload): held within the limits, no continuation.
    assert!(worst_hold_ratio(&arm(3.0)) < 1.0);
    assert!(plan(&arm(3.0)).unwrap().is_none());
    let heavy = arm(15.0);
    let ratio = worst_hold_ratio(&heavy);
    assert!(ratio > 1.0, "15 kg must exceed a limit at the start, ratio {ratio}");
    let stage = plan(&heavy).unwrap().expect("a continuation");
    assert!((stage.ratio - ratio).abs() < 1e-12);
    assert!(stage.scale > 0.0 && stage.scale < 1.0);
    assert!((stage.light.source().payloads[0].mass - 15.0 * stage.scale).abs() < 1e-12);
    // Inverse statics on the rebuilt light problem: the binding actuator is exactly at the
    // hold fraction (the efforts are affine in the payload mass).
    let light = worst_hold_ratio(&stage.light);
    assert!((light - HOLD_FRACTION).abs() < 1e-9, "light stage ratio {light}");
}

/// The continuation first (`direct_first: false`), the direct solve, and the default (the
/// direct attempt first, which succeeds on this lift: no continuation) reach the same optimum.
#[test]
fn a_heavy_arm_lift_with_continuation_reaches_the_direct_optimum() {
    let stall = StallSettings { direct_first: false, ..Default::default() };
    let with = solve_problem(arm(10.0), SolveOptions { stall, ..Default::default() }).unwrap();
    let default = solve_problem(arm(10.0), SolveOptions::default()).unwrap().summary;
    assert_eq!(default.status, SolveStatus::Solved);
    assert!(default.solver.continuation.is_none());
    let direct = solve_problem(
        arm(10.0),
        SolveOptions { payload_continuation: false, ..Default::default() },
    )
    .unwrap();
    assert_eq!(with.summary.status, SolveStatus::Solved);
    assert_eq!(direct.summary.status, SolveStatus::Solved);
    let c = with.summary.solver.continuation.as_ref().expect("a continuation record");
    assert_eq!(c.light_status, SolveStatus::Solved, "{c:?}");
    assert!(direct.summary.solver.continuation.is_none());
    let rel = (with.summary.objective - direct.summary.objective).abs() / direct.summary.objective;
    assert!(rel < 1e-7, "objectives {} vs {}", with.summary.objective, direct.summary.objective);
    let rel = (default.objective - direct.summary.objective).abs() / direct.summary.objective;
    assert!(rel < 1e-7, "objectives {} vs {}", default.objective, direct.summary.objective);
    // Iterations of both stages are counted.
    assert!(with.summary.iterations > c.light_iterations);
}
