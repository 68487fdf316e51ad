//! Range checks of a lift problem's numbers that need no model: every number finite and in its
//! range, with a message naming the table and key. A problem file's reader calls them when the
//! file is read, and the Rust API's section validation can call the same functions, so both give
//! the same messages.
//!
//! The entry points here are [`control_scales`], [`tree_defaults`], [`gravity`], [`payloads`] and
//! [`joint_values`]; [`weight`] and [`positive`] are the single-number checks they share.

use crate::model::Payload;
use std::collections::BTreeMap;

/// `x` is a finite number ≥ 0 (a weight or a scale).
pub fn weight(what: &str, x: f64) -> Result<(), String> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(format!("{what} must be a finite number >= 0, found {x}"))
    }
}

/// `x` is a finite number > 0 (a limit).
pub fn positive(what: &str, x: f64) -> Result<(), String> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(format!("{what} must be a finite number > 0, found {x}"))
    }
}

/// `[cost.control]` `linear_scale`, `motor_scale`, `tree_scale` (per N or per N m): finite, ≥ 0.
pub fn control_scales(linear: f64, motor: f64, tree: f64) -> Result<(), String> {
    weight("[cost.control] linear_scale", linear)?;
    weight("[cost.control] motor_scale", motor)?;
    weight("[cost.control] tree_scale", tree)
}

/// `[limits]` `tree_default_torque` (N m) and `tree_default_speed` (rad/s): finite, > 0.
pub fn tree_defaults(torque: f64, speed: f64) -> Result<(), String> {
    positive("[limits] tree_default_torque (N m)", torque)?;
    positive("[limits] tree_default_speed (rad/s)", speed)
}

/// `[model] gravity` (m/s²): finite.
pub fn gravity(g: &[f64; 3]) -> Result<(), String> {
    if g.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(format!("[model] gravity {g:?} m/s² must be three finite numbers"))
    }
}

/// `[model] payloads`: mass finite and ≥ 0 (kg), offset and inertia finite.
pub fn payloads(payloads: &[Payload]) -> Result<(), String> {
    for p in payloads {
        weight(&format!("[model] payloads: mass (kg) on `{}`", p.frame), p.mass)?;
        let numbers = p.offset.iter().chain(p.inertia.iter().flatten());
        if numbers.into_iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "[model] payloads: the payload on `{}` has a non-finite offset or inertia",
                p.frame
            ));
        }
    }
    Ok(())
}

/// Joint values by name (`what` names the table: `[start] independent`, `[model] locked`):
/// finite.
pub fn joint_values(what: &str, values: &BTreeMap<String, f64>) -> Result<(), String> {
    match values.iter().find(|(_, x)| !x.is_finite()) {
        Some((name, x)) => Err(format!("{what}: `{name}` = {x} is not a finite number")),
        None => Ok(()),
    }
}
