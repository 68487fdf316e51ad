//! The simple bounds of a lift problem: actuator strokes, speeds and efforts for the full model;
//! joint-space position, speed and torque boxes for the tree abstraction.
//!
//! The entry point here is [`make_bounds`].

use super::problem::Bounds;
use super::sections::{LimitsSection, VariantKind};
use crate::model::{ActuatorLimits, Model, TreeJointLimit, TreeLimitSet};
use crate::Error;
use nalgebra::DVector;
use std::collections::BTreeMap;

/// The bounds of the variant's `model` (`full` is the closed-loop model it derives from) under
/// the switches of `sec`: actuator limits from `limits`, joint position ranges from `positions`
/// (else the URDF's), tree capacities from the limit set `set` (or implied by the actuators for
/// closed-loop joints the limits leave out).
pub fn make_bounds(
    sec: &LimitsSection,
    variant: VariantKind,
    set: TreeLimitSet,
    model: &Model,
    full: &Model,
    limits: Option<&ActuatorLimits>,
    positions: Option<&BTreeMap<String, [f64; 2]>>,
) -> Result<Bounds, Error> {
    let n = model.nv();
    let na = model.active_joints().len();
    let inf = f64::INFINITY;
    let mut b = Bounds {
        q_lower: DVector::from_element(n, -inf),
        q_upper: DVector::from_element(n, inf),
        v_lower: DVector::from_element(n, -inf),
        v_upper: DVector::from_element(n, inf),
        u_lower: DVector::from_element(na, -inf),
        u_upper: DVector::from_element(na, inf),
    };
    let position_range = |name: &str, j: usize| -> [f64; 2] {
        match positions.and_then(|p| p.get(name)) {
            Some(r) => *r,
            None => [model.joints()[j].limits.lower, model.joints()[j].limits.upper],
        }
    };
    match variant {
        VariantKind::Full => {
            actuator_bounds(sec, model, limits, &mut b);
            if sec.serial_positions {
                for &j in model.independent_joints() {
                    if model.active_joints().contains(&j) {
                        let r = position_range(&model.joints()[j].name, j);
                        b.q_lower[j] = r[0];
                        b.q_upper[j] = r[1];
                    }
                }
            }
        }
        VariantKind::Tree => {
            // Capacities computed from the actuators for closed-loop joints the file leaves out.
            let computed = match limits {
                Some(l) if !full.loops().is_empty() => {
                    crate::algorithms::limits_table(full, l, 60)?
                }
                _ => Vec::new(),
            };
            let motor = |fj: usize| limits.and_then(|l| l.actuator(fj)).filter(|m| !m.linear);
            for j in 0..n {
                let name = model.joints()[j].name.clone();
                let fj = full.joint_index(&name)?;
                let mut range = position_range(&name, j);
                let tree = limits.and_then(|l| l.tree_joint(fj));
                let (torque, speed) = match tree {
                    Some(t) => {
                        if let Some(r) = t.range {
                            range = [range[0].max(r[0]), range[1].min(r[1])];
                        }
                        t.capacity(set)
                    }
                    // A serial motor keeps its own effort limit (and its speed limit when motor
                    // speeds are limited): the tree abstraction only replaces closed loops.
                    None => match (motor(fj), computed.iter().find(|r| r.joint == name)) {
                        (Some(m), _) => (
                            if sec.motor_effort { m.effort } else { sec.tree_default_torque },
                            if sec.motor_speed { m.speed } else { sec.tree_default_speed },
                        ),
                        (None, Some(row)) => {
                            let t = row.implied_torque.unwrap_or([sec.tree_default_torque; 2]);
                            let s = row.implied_speed.unwrap_or([sec.tree_default_speed; 2]);
                            let tl = TreeJointLimit { joint: fj, range: None, torque: t, speed: s };
                            tl.capacity(set)
                        }
                        (None, None) => (sec.tree_default_torque, sec.tree_default_speed),
                    },
                };
                if sec.tree_positions {
                    b.q_lower[j] = range[0];
                    b.q_upper[j] = range[1];
                }
                b.u_lower[j] = -torque;
                b.u_upper[j] = torque;
                b.v_lower[j] = -speed;
                b.v_upper[j] = speed;
            }
        }
    }
    Ok(b)
}

/// Full model: strokes, speeds and forces of linear actuators, efforts (and speeds) of motors.
fn actuator_bounds(
    sec: &LimitsSection,
    model: &Model,
    limits: Option<&ActuatorLimits>,
    b: &mut Bounds,
) {
    for (a, &j) in model.active_joints().iter().enumerate() {
        let Some(l) = limits.and_then(|l| l.actuator(j)) else { continue };
        if l.linear {
            if sec.stroke {
                b.q_lower[j] = l.position[0] - l.offset;
                b.q_upper[j] = l.position[1] - l.offset;
            }
            if sec.actuator_speed {
                b.v_lower[j] = -l.speed;
                b.v_upper[j] = l.speed;
            }
            if sec.actuator_force {
                b.u_lower[a] = -l.effort;
                b.u_upper[a] = l.effort;
            }
        } else {
            if sec.motor_effort {
                b.u_lower[a] = -l.effort;
                b.u_upper[a] = l.effort;
            }
            if sec.motor_speed {
                b.v_lower[j] = -l.speed;
                b.v_upper[j] = l.speed;
            }
        }
    }
}
