//! The hybrid arm's lift (`problems/hybrid_arm_lift.toml`), built entirely in code: the robot
//! from its URDF and loop file, then the payload, the actuator limits, the horizon, the start and
//! the costs through the builder, and the solve.
//!
//! ```sh
//! cargo run --release --example hybrid_arm_lift
//! ```
//!
//! `tests/examples.rs` checks that it reaches the objective of
//! `sqp-solve solve problems/hybrid_arm_lift.toml` (1e-9 relative).

use hybrid_trajopt::model::limits::{LinearGroup, MotorGroup};
use hybrid_trajopt::{
    solve_problem, ControlCost, CostSection, Error, FrameCost, HorizonSection, LiftProblem,
    LimitsFile, Model, ModelOptions, PostureCost, SolveOptions, VelocityCost,
};

/// The lift of `problems/hybrid_arm_lift.toml`: 3 kg at the hand, raised by 27 cm in 1 s.
pub fn hybrid_arm_lift() -> Result<LiftProblem, Error> {
    let root = env!("CARGO_MANIFEST_DIR");
    let model = Model::from_files(
        format!("{root}/models/hybrid_arm.urdf"),
        Some(format!("{root}/models/hybrid_arm.loops.toml").as_ref()),
        ModelOptions::default(),
    )?;
    // Linear actuators: length = joint value + offset (m); stroke (m), force (N), speed (m/s).
    let linear = |joints: &[&str], offset, stroke, force, speed| LinearGroup {
        joints: joints.iter().map(|j| j.to_string()).collect(),
        offset,
        stroke,
        force,
        speed,
    };
    // Serial motors: effort (N m), speed (rad/s).
    let motor = |joint: &str, effort, speed| MotorGroup {
        joints: vec![joint.to_string()],
        effort,
        speed: Some(speed),
    };
    let limits = LimitsFile {
        linear: vec![
            linear(&["torso_act_left", "torso_act_right"], 0.22, [0.19, 0.25], 750.0, 0.15),
            linear(&["elbow_act"], 0.305, [0.178, 0.307], 450.0, 0.25),
        ],
        motor: vec![
            motor("shoulder_pitch", 40.0, 3.0),
            motor("shoulder_roll", 30.0, 3.0),
            motor("shoulder_yaw", 15.0, 4.0),
        ],
        tree: Vec::new(),
    };
    LiftProblem::builder(model)
        .name("hybrid_arm_lift")
        .payload_mass("hand", 3.0)
        .actuator_limits(limits, "hybrid_arm_lift example")
        .horizon(HorizonSection::new(1.0, 50))
        // Hand at (0.360, 0.230, 0.179) m.
        .start_position("shoulder_pitch", -0.4)
        .start_position("elbow", -0.5)
        .cost(CostSection {
            frame: vec![FrameCost::new("hand", [0.50, 0.23, 0.45], 10.0, 1e5)],
            control: ControlCost { weight: 1e-4, linear_scale: 0.05, ..ControlCost::default() },
            posture: PostureCost {
                running: 1.0,
                terminal: 1.0,
                factors: [("torso_*".to_string(), 100.0)].into(),
            },
            velocity: VelocityCost { running: 1.0, terminal: 1.0 },
        })
        .build()
}

#[allow(dead_code)] // tests/examples.rs includes this file for `hybrid_arm_lift` alone
fn main() -> Result<(), Error> {
    let problem = hybrid_arm_lift()?;
    let r = solve_problem(problem, SolveOptions { log: true, ..SolveOptions::default() })?;
    let s = &r.summary;
    println!(
        "{}: {} after {} iterations, objective {:.9e}",
        s.problem, s.status, s.iterations, s.objective
    );
    for (frame, e) in &s.tracking_error {
        println!("  {frame} ends {:.3} mm from its target", e * 1e3);
    }
    for a in &s.actuators {
        if let Some(ratio) = a.effort_ratio {
            println!("  {:<16} max |u| / limit {ratio:.3}", a.name);
        }
    }
    Ok(())
}
