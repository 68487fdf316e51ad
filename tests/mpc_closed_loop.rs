//! Closed loops against the plant simulator, each with 20 % more payload than the controller
//! assumes and a push on a hand:
//! - a short one on our hybrid arm (`problems/hybrid_arm_lift.toml`, N = 10, 100 Hz, a 10 N push
//!   and effort noise): hand within 2 mm of the target at the end;
//! - issue 18's acceptance run, the RH5 15 kg lift (`problems/rh5_lift_15kg.toml` with its
//!   `[mpc]` table: N = 4 at 100 Hz, a 30 N push for 0.1 s on the left hand): both hands within
//!   5 mm of their targets at the end.
//!
//! Both check that the plan played open loop on the same plant ends at least 10x farther from
//! the targets, that every command lies within the actuator limits (the QP's efforts before the
//! clamp against round-off included), and that the plant's loops stay closed.

use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::io::problem_file::ProblemOptions;
use hybrid_trajopt::mpc::{run_closed_loop, run_open_loop, Mpc, MpcSettings, Reference, Run};
use hybrid_trajopt::ocp::static_efforts;
use hybrid_trajopt::ocp::{solve_problem, LiftProblem, SolveOptions};
use hybrid_trajopt::sim::{payload_scaled_model, Plant, PlantSettings, Push};
use nalgebra::Vector3;

/// The plant: the controller's model with 20 % more payload, a downward push of `force` N on
/// `hand` from 0.5 s for 0.1 s, effort noise of standard deviations `noise`.
fn plant(problem: &LiftProblem, hand: &str, force: f64, noise: &[f64]) -> Plant {
    delayed_plant(problem, hand, force, noise, 0)
}

/// [`plant`] with an actuator delay of `delay` ticks.
fn delayed_plant(
    problem: &LiftProblem,
    hand: &str,
    force: f64,
    noise: &[f64],
    delay: usize,
) -> Plant {
    let model = payload_scaled_model(problem.model(), 1.2).unwrap();
    let (u0, _) = static_efforts(problem).unwrap();
    let settings =
        PlantSettings { noise_seed: 3, actuator_delay: delay, ..PlantSettings::default() };
    let frame = model.frame_index(hand).unwrap();
    let mut p = Plant::new(model, problem.q0(), problem.v0(), &u0, settings).unwrap();
    let push = Push { frame, force: Vector3::new(0.0, 0.0, -force), start: 0.5, duration: 0.1 };
    p.add_push(push).unwrap();
    p.set_effort_noise(noise).unwrap();
    p
}

/// Every command within the actuator limits (also before the clamp, up to round-off), the
/// plant's loops closed to `loop_tol` (m), no QP failed numerically.
fn check_limits_and_loops(problem: &LiftProblem, run: &Run, loop_tol: f64) {
    let (lo, hi) = (&problem.bounds().u_lower, &problem.bounds().u_upper);
    for t in &run.ticks {
        assert!(
            t.limit_excess <= 1e-6,
            "t = {:.2}: efforts {:e} outside the limits",
            t.t,
            t.limit_excess
        );
        for (a, &u) in t.command.iter().enumerate() {
            assert!(
                u >= lo[a] && u <= hi[a],
                "t = {:.2}: command {a} = {u} outside its limits",
                t.t
            );
        }
        assert!(
            t.loop_residual <= loop_tol,
            "t = {:.2}: plant loop residual {:e}",
            t.t,
            t.loop_residual
        );
        assert_ne!(t.qp_status, "NumericalError", "t = {:.2}", t.t);
    }
}

fn load(file: &str) -> LiftProblem {
    let root = env!("CARGO_MANIFEST_DIR");
    let file = ProblemFile::from_file(format!("{root}/problems/{file}")).unwrap();
    let model_dir = Some(format!("{root}/../shared/models/rh5v2").into());
    LiftProblem::from_file(&file, &ProblemOptions { model_dir, ..ProblemOptions::default() })
        .unwrap()
}

fn final_error(run: &Run) -> f64 {
    run.final_target_error[0]
}

#[test]
fn hybrid_arm_closed_loop_tracks_within_limits_and_beats_open_loop() {
    let problem = load("hybrid_arm_lift.toml");
    let options = SolveOptions { log: false, ..SolveOptions::default() };
    let plan = solve_problem(problem.clone(), options).unwrap();
    assert!(plan.success());
    let plan = plan.trajectory;
    // Effort noise: 0.5 % of each actuator's largest effort in the plan.
    let noise: Vec<f64> = (0..problem.model().active_joints().len())
        .map(|a| 0.005 * plan.u.iter().map(|r| r[a].abs()).fold(0.0, f64::max))
        .collect();
    let settings = MpcSettings { horizon: 10, hold: 0.2, ..MpcSettings::default() };
    let ticks = ((1.0 + settings.hold) * settings.rate).round() as usize;

    let mut mpc = Mpc::new(&problem, &plan, settings.clone()).unwrap();
    let mut closed = plant(&problem, "hand", 10.0, &noise);
    let run = run_closed_loop(&mut mpc, &mut closed, &problem, ticks).unwrap();
    let reference = Reference::new(&problem, &plan).unwrap();
    let mut open = plant(&problem, "hand", 10.0, &noise);
    let open_run = run_open_loop(&reference, &mut open, &problem, ticks, settings.tick()).unwrap();

    let (e_mpc, e_open) = (final_error(&run), final_error(&open_run));
    assert!(e_mpc < 2e-3, "closed loop ends {:.3} mm from the target", e_mpc * 1e3);
    assert!(
        e_open > 10.0 * e_mpc,
        "open loop {:.3} mm vs closed loop {:.3} mm",
        e_open * 1e3,
        e_mpc * 1e3
    );
    check_limits_and_loops(&problem, &run, 1e-9);
    // The push is felt and rejected: the hand leaves the plan during it and comes back.
    let during = run.ticks.iter().filter(|t| t.t > 0.5 && t.t < 0.7);
    let worst = during.map(|t| t.reference_error[0]).fold(0.0, f64::max);
    assert!(worst > 2.0 * e_mpc, "the push left no trace ({:.3} mm)", worst * 1e3);
    // The Riccati counters of the controller's pool (where the ticks run) saw every
    // factorization: one per interior-point iteration plus the start, per real-time iteration.
    let c = mpc.riccati_counters();
    let qp: u64 = run.ticks.iter().map(|t| u64::from(t.qp_iterations)).sum();
    let rti: u64 = run.ticks.iter().map(|t| t.iterations as u64).sum();
    assert_eq!(c.factorizations, qp + rti, "factorizations counted in the pool");
    assert!(c.solves >= 2 * qp && c.factorization_flops > 0.0 && c.flops_per_second() > 0.0);
}

/// A plant that applies each command one tick late (and the arm's other mismatch): the
/// controller that knows the delay (`[mpc] delay = 1`: it predicts through the command in
/// flight) still ends within 2 mm of the target with every command within the limits; the one
/// that does not know it ends at least 10x farther (it diverges: measured 0.8 mm against 692 mm
/// with `sqp-solve mpc problems/hybrid_arm_lift.toml --mismatch payload=+20%,delay=1 --delay D
/// --push hand:10:0.5:0.1 --horizon 10`).
#[test]
fn hybrid_arm_closed_loop_compensates_a_known_actuator_delay() {
    let problem = load("hybrid_arm_lift.toml");
    let options = SolveOptions { log: false, ..SolveOptions::default() };
    let plan = solve_problem(problem.clone(), options).unwrap().trajectory;
    let quiet = vec![0.0; problem.model().active_joints().len()];
    let settings = MpcSettings { horizon: 10, hold: 0.2, ..MpcSettings::default() };
    let ticks = ((1.0 + settings.hold) * settings.rate).round() as usize;
    let run = |delay: usize| {
        let s = MpcSettings { delay, ..settings.clone() };
        let mut mpc = Mpc::new(&problem, &plan, s).unwrap();
        let mut p = delayed_plant(&problem, "hand", 10.0, &quiet, 1);
        run_closed_loop(&mut mpc, &mut p, &problem, ticks).unwrap()
    };
    let known = run(1);
    let e_known = final_error(&known);
    assert!(e_known < 2e-3, "with the delay known: {:.3} mm from the target", e_known * 1e3);
    check_limits_and_loops(&problem, &known, 1e-9);
    assert!(known.ticks.iter().all(|t| !t.rejected), "a step was rejected");
    let unknown = final_error(&run(0));
    assert!(
        unknown > 10.0 * e_known,
        "delay unknown: {:.3} mm, known: {:.3} mm",
        unknown * 1e3,
        e_known * 1e3
    );
}

/// Issue 18's acceptance: the RH5 15 kg lift at 100 Hz (N = 4, the file's `[mpc]`), plant
/// payload +20 %, 30 N on the left hand for 0.1 s: hands within 5 mm at the end (the plan, 1.2 s, then 0.5 s of hold),
/// open loop at least 10x worse for each hand, every command within the limits, plant loop
/// residual <= 1e-6 m. `sqp-solve mpc problems/rh5_lift_15kg.toml --mismatch payload=+20%
/// --push GLBase_Link:30:0.5:0.1` runs the same case and writes its figures.
#[test]
fn rh5_lift_closed_loop_at_100_hz_with_heavier_payload_and_a_push() {
    let problem = load("rh5_lift_15kg.toml");
    let options = SolveOptions { log: false, ..SolveOptions::default() };
    let plan = solve_problem(problem.clone(), options).unwrap();
    assert!(plan.success());
    let plan = plan.trajectory;
    // The problem file's `[mpc]` table, as `sqp-solve mpc` reads it.
    let root = env!("CARGO_MANIFEST_DIR");
    let file = ProblemFile::from_file(format!("{root}/problems/rh5_lift_15kg.toml")).unwrap();
    let settings = file.mpc_settings().unwrap();
    assert_eq!((settings.horizon, settings.rate), (4, 100.0));
    let ticks = ((plan.t.last().unwrap() + settings.hold) * settings.rate).round() as usize;

    let quiet = vec![0.0; problem.model().active_joints().len()];
    let mut mpc = Mpc::new(&problem, &plan, settings.clone()).unwrap();
    let mut closed = plant(&problem, "GLBase_Link", 30.0, &quiet);
    let run = run_closed_loop(&mut mpc, &mut closed, &problem, ticks).unwrap();
    let reference = Reference::new(&problem, &plan).unwrap();
    let mut open = plant(&problem, "GLBase_Link", 30.0, &quiet);
    let open_run = run_open_loop(&reference, &mut open, &problem, ticks, settings.tick()).unwrap();

    for (hand, (&e_mpc, &e_open)) in
        run.final_target_error.iter().zip(&open_run.final_target_error).enumerate()
    {
        assert!(
            e_mpc < 5e-3,
            "hand {hand}: closed loop ends {:.3} mm from the target",
            e_mpc * 1e3
        );
        assert!(
            e_open > 10.0 * e_mpc,
            "hand {hand}: open loop {:.3} mm vs closed loop {:.3} mm",
            e_open * 1e3,
            e_mpc * 1e3
        );
    }
    check_limits_and_loops(&problem, &run, 1e-6);
    // The push is felt and rejected: the left hand leaves the plan during it and comes back.
    let during = run.ticks.iter().filter(|t| t.t > 0.5 && t.t < 0.7);
    let worst = during.map(|t| t.reference_error[0]).fold(0.0, f64::max);
    assert!(worst > 2.0 * run.final_target_error[0], "the push left no trace");
}
