//! The 15 kg lift on RH5 Manus (`problems/rh5_lift_15kg.toml`) through the Rust API: the model
//! from the makers' files (read at run time from `$RH5V2_DIR`, default `../shared/models/rh5v2`),
//! the head locked, 7.5 kg in each hand, the actuator limits of the paper's Table I; then the
//! solve and each actuator's usage against its limits.
//!
//! ```sh
//! cargo run --release --example rh5_lift
//! ```

use hybrid_trajopt::model::read_joint_position_limits;
use hybrid_trajopt::{
    solve_problem, ControlCost, CostSection, Error, FrameCost, HorizonSection, LiftProblem,
    LimitsFile, Model, ModelOptions, Payload, PostureCost, SolveOptions, VelocityCost,
};
use std::path::PathBuf;

#[allow(clippy::approx_constant)] // -1.5708 rad as in problems/rh5_lift_15kg.toml, not π/2
fn main() -> Result<(), Error> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let rh5 = std::env::var_os("RH5V2_DIR")
        .map_or_else(|| root.join("../shared/models/rh5v2"), PathBuf::from);
    // The head's six joints are locked at 0: 55 movable joints, 30 loop-closure rows.
    let full = Model::from_files(
        rh5.join("RH5v2.urdf"),
        Some(rh5.join("submechanisms.yml").as_ref()),
        ModelOptions::default(),
    )?;
    let head = full.joint_names().into_iter().filter(|n| n.starts_with("Head"));
    let model = full.with_locked_joints(&head.map(|n| (n, 0.0)).collect())?;
    let limits_path = root.join("problems/rh5v2_limits.toml");
    let limits = LimitsFile::from_file(&limits_path)?;
    let joint_limits = rh5.join("joint_limits.yml");
    let start = [
        ("ALShoulder1", -0.5),
        ("ARShoulder1", -0.5),
        ("ALShoulder3", -1.5708),
        ("ARShoulder3", -1.5708),
        ("ALElbow", -0.35),
        ("ARElbow", -0.35),
    ];
    let mut builder = LiftProblem::builder(model)
        .name("rh5_lift_15kg")
        .payloads(vec![
            Payload::point_mass("GLBase_Link", 7.5, [0.0, 0.0, 0.10]),
            Payload::point_mass("GRBase_Link", 7.5, [0.0, 0.0, 0.10]),
        ])
        .actuator_limits(limits, &limits_path.display().to_string())
        .joint_position_limits(
            read_joint_position_limits(&joint_limits)?,
            &joint_limits.display().to_string(),
        )
        .horizon(HorizonSection::new(1.2, 120))
        .cost(CostSection {
            frame: vec![
                FrameCost::new("GLBase_Link", [0.3710, 0.1943, 0.1269], 10.0, 1e5),
                FrameCost::new("GRBase_Link", [0.3710, -0.1943, 0.1269], 10.0, 1e5),
            ],
            control: ControlCost { weight: 1e-4, linear_scale: 0.05, ..ControlCost::default() },
            posture: PostureCost {
                running: 1.0,
                terminal: 1.0,
                factors: [("Body*".to_string(), 100.0)].into(),
            },
            velocity: VelocityCost { running: 1.0, terminal: 1.0 },
        });
    for (joint, value) in start {
        builder = builder.start_position(joint, value);
    }
    let problem = builder.build()?;
    let r = solve_problem(problem, SolveOptions::default())?;
    let s = &r.summary;
    println!(
        "{}: {} after {} iterations in {:.2} s, objective {:.6e}",
        s.problem, s.status, s.iterations, s.wall_time_s, s.objective
    );
    for (frame, e) in &s.tracking_error {
        println!("  {frame} ends {:.3} mm from its target", e * 1e3);
    }
    println!("  {:<14} {:>12} {:>14} {:>12}", "actuator", "max |u|", "|u| / limit", "|v| / limit");
    let ratio = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{x:.3}"));
    for a in &s.actuators {
        println!(
            "  {:<14} {:>12.2} {:>14} {:>12}",
            a.name,
            a.max_effort,
            ratio(a.effort_ratio),
            ratio(a.speed_ratio)
        );
    }
    Ok(())
}
