//! A short closed loop on our hybrid arm (`problems/hybrid_arm_lift.toml`): the offline plan,
//! then the receding-horizon controller (N = 10, 100 Hz) against the plant simulator with 20 %
//! more payload than the controller assumes, a 10 N push on the hand and effort noise. Checks the
//! tracking (hand within 2 mm of the target at the end, at least 10x closer than the plan played
//! open loop on the same plant), that every command lies within the actuator limits, and that
//! the plant's loops stay closed.

use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::mpc::{run_closed_loop, run_open_loop, Mpc, MpcSettings, Reference, Run};
use hybrid_trajopt::ocp::guess::static_efforts;
use hybrid_trajopt::ocp::{solve_problem, LiftProblem, ProblemOptions, SolveOptions};
use hybrid_trajopt::sim::{payload_scaled_model, Plant, PlantSettings, Push};
use nalgebra::Vector3;

fn plant(problem: &LiftProblem, noise: &[f64]) -> Plant {
    let model = payload_scaled_model(&problem.model, 1.2).unwrap();
    let (u0, _) = static_efforts(problem).unwrap();
    let settings = PlantSettings { noise_seed: 3, ..PlantSettings::default() };
    let frame = model.frame_index("hand").unwrap();
    let mut p = Plant::new(model, &problem.q0, &problem.v0, &u0, settings).unwrap();
    let push = Push { frame, force: Vector3::new(0.0, 0.0, -10.0), start: 0.5, duration: 0.1 };
    p.add_push(push).unwrap();
    p.set_effort_noise(noise).unwrap();
    p
}

fn final_error(run: &Run) -> f64 {
    run.final_target_error[0]
}

#[test]
fn hybrid_arm_closed_loop_tracks_within_limits_and_beats_open_loop() {
    let root = env!("CARGO_MANIFEST_DIR");
    let file = ProblemFile::from_file(format!("{root}/problems/hybrid_arm_lift.toml")).unwrap();
    let problem = LiftProblem::from_file(&file, &ProblemOptions::default()).unwrap();
    let options = SolveOptions { log: false, ..SolveOptions::default() };
    let plan = solve_problem(problem.clone(), options).unwrap();
    assert!(plan.sqp.status.is_success());
    let plan = plan.trajectory;
    // Effort noise: 0.5 % of each actuator's largest effort in the plan.
    let noise: Vec<f64> = (0..problem.model.active_joints().len())
        .map(|a| 0.005 * plan.u.iter().map(|r| r[a].abs()).fold(0.0, f64::max))
        .collect();
    let settings = MpcSettings { horizon: 10, hold: 0.2, ..MpcSettings::default() };
    let ticks = ((1.0 + settings.hold) * settings.rate).round() as usize;

    let mut mpc = Mpc::new(&problem, &plan, settings.clone()).unwrap();
    let mut closed = plant(&problem, &noise);
    let run = run_closed_loop(&mut mpc, &mut closed, &problem, ticks).unwrap();
    let reference = Reference::new(&problem, &plan).unwrap();
    let mut open = plant(&problem, &noise);
    let open_run = run_open_loop(&reference, &mut open, &problem, ticks, settings.tick()).unwrap();

    let (e_mpc, e_open) = (final_error(&run), final_error(&open_run));
    assert!(e_mpc < 2e-3, "closed loop ends {:.3} mm from the target", e_mpc * 1e3);
    assert!(
        e_open > 10.0 * e_mpc,
        "open loop {:.3} mm vs closed loop {:.3} mm",
        e_open * 1e3,
        e_mpc * 1e3
    );
    let (lo, hi) = (&problem.bounds.u_lower, &problem.bounds.u_upper);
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
            t.loop_residual <= 1e-9,
            "t = {:.2}: plant loop residual {:e}",
            t.t,
            t.loop_residual
        );
        assert_ne!(t.qp_status, "NumericalError", "t = {:.2}", t.t);
    }
    // The push is felt and rejected: the hand leaves the plan during it and comes back.
    let during = run.ticks.iter().filter(|t| t.t > 0.5 && t.t < 0.7);
    let worst = during.map(|t| t.reference_error[0]).fold(0.0, f64::max);
    assert!(worst > 2.0 * e_mpc, "the push left no trace ({:.3} mm)", worst * 1e3);
}
