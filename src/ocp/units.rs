//! The `units` maps of `trajectory.json` and `summary.json`: the unit of every number, by field.
//!
//! The entry points here are [`trajectory_units`] and [`summary_units`]. Joint-space entries
//! depend on the joint: revolute joints in rad (rad/s, rad/s², N m), prismatic joints in m (m/s,
//! m/s², N); the joint kinds are in the URDF named by `model.urdf`.

use std::collections::BTreeMap;

fn map(entries: &[(&str, &str)]) -> BTreeMap<String, String> {
    entries.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

/// Units of the fields of [`super::Trajectory`].
pub fn trajectory_units() -> BTreeMap<String, String> {
    map(&[
        ("dt", "s"),
        ("t", "s"),
        ("q", "rad (revolute joint) or m (prismatic joint)"),
        ("v", "rad/s (revolute joint) or m/s (prismatic joint)"),
        ("a", "rad/s^2 (revolute joint) or m/s^2 (prismatic joint)"),
        ("u", "N m (revolute actuator, tree torque) or N (linear actuator)"),
        ("lambda", "N (loop-closure force along the constraint axis, in the reference frame)"),
        ("loop_residual", "m"),
        ("limits.position", "rad or m, as q"),
        ("limits.velocity", "rad/s or m/s, as v"),
        ("limits.effort", "N m or N, as u"),
        ("model.gravity", "m/s^2"),
        ("model.locked_joints", "rad or m"),
        ("model.payloads.mass", "kg"),
        ("model.payloads.offset", "m"),
        ("objective", "1 (cost, weights times squared residuals)"),
    ])
}

/// Units of the fields of [`super::Summary`].
pub fn summary_units() -> BTreeMap<String, String> {
    map(&[
        ("wall_time_s", "s"),
        ("objective", "1 (cost, weights times squared residuals)"),
        ("constraint_violation.dynamics", "N m or N"),
        ("constraint_violation.integration", "rad, m, rad/s or m/s"),
        ("constraint_violation.loop", "m"),
        ("tracking_error", "m"),
        ("target_tolerance", "m"),
        ("actuators.max_effort", "N m (motor, tree torque) or N (linear actuator)"),
        ("actuators.effort_ratio", "1 (fraction of the limit)"),
        ("actuators.max_speed", "rad/s (motor) or m/s (linear actuator)"),
        ("actuators.speed_ratio", "1 (fraction of the limit)"),
        ("actuators.position_range", "rad (motor) or m (actuator length of a linear actuator)"),
        ("actuators.position_limits", "as actuators.position_range"),
        ("loop_residual_max", "m"),
        ("solver.timing_s", "s"),
        ("solver.inf_pr", "largest constraint violation of the scaled NLP"),
        ("solver.inf_du", "dual infeasibility of the scaled NLP"),
        (
            "solver.infeasibility.unmet.max_residual",
            "as its unit field: N m or N (dynamics), rad, m, rad/s or m/s (integration), m (loop)",
        ),
        (
            "solver.infeasibility.saturated.bound",
            "N m or N (effort), rad/s or m/s (speed), rad or m (position)",
        ),
    ])
}
