//! Implied joint capacities over a range of motion: sweep an independent joint (the others at 0)
//! through its submechanism's loop assembly, and report the actuator positions, lever arms and
//! the torque and speed the actuators give the joint (the paper's Table II).
//!
//! The entry point here is [`sweep_report`]; [`limits_table`] runs it for every independent joint
//! of a closed-loop submechanism, over the range the actuator strokes allow.

use super::{assemble, compute_actuation_map, implied_joint_limits, AssemblySettings};
use crate::model::{ActuatorLimits, Model};
use crate::Error;
use serde::Serialize;
use std::collections::BTreeMap;

/// One point of a sweep.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SweepPoint {
    /// Value of the swept joint (rad or m).
    pub value: f64,
    /// Actuator positions (joint values) of the swept joint's submechanism.
    pub actuators: BTreeMap<String, f64>,
    /// Actuator lengths (m) where the limits file gives an offset.
    pub actuator_lengths: BTreeMap<String, f64>,
    /// `∂q_a/∂q_joint` per actuator (m/rad: the lever arm of a linear actuator).
    pub lever_arms: BTreeMap<String, f64>,
    /// Torque the actuators can apply to the joint alone (N m), if limits were given.
    pub torque_limit: Option<f64>,
    /// Actuator that limits the torque.
    pub torque_actuator: Option<String>,
    /// Speed the joint alone can reach (rad/s), if limits were given.
    pub speed_limit: Option<f64>,
    /// Actuator that limits the speed.
    pub speed_actuator: Option<String>,
    /// Whether every actuator of the submechanism is within its stroke.
    pub within_stroke: Option<bool>,
}

/// A sweep of one independent joint, the others held at 0.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SweepReport {
    /// The swept joint.
    pub joint: String,
    /// Its submechanism.
    pub submechanism: String,
    /// The points.
    pub points: Vec<SweepPoint>,
    /// `[min, max]` of |lever arm| per actuator over the sweep.
    pub lever_arm_range: BTreeMap<String, [f64; 2]>,
    /// `[min, max]` of the torque limit (N m).
    pub torque_range: Option<[f64; 2]>,
    /// `[min, max]` of the speed limit (rad/s).
    pub speed_range: Option<[f64; 2]>,
}

/// Most intervals of a sweep ([`sweep_report`]): 100 000 points are about 30 MB of JSON.
pub const MAX_SWEEP_STEPS: usize = 100_000;

/// Sweeps independent joint `joint` from `from` to `to` in `steps` equal intervals (steps + 1
/// points, at most [`MAX_SWEEP_STEPS`] intervals), tracking the assembly branch by warm starts
/// from the previous point.
///
/// Long: one loop over the points fills every column of the report (assembly, map, limits).
pub fn sweep_report(
    model: &Model,
    joint: &str,
    from: f64,
    to: f64,
    steps: usize,
    limits: Option<&ActuatorLimits>,
) -> Result<SweepReport, Error> {
    let j = model.joint_index(joint)?;
    let mut one = BTreeMap::new();
    one.insert(joint.to_string(), 0.0);
    model.independent_from_map(&one)?; // rejects non-independent joints with a clear error
    if !(from.is_finite() && to.is_finite()) || steps == 0 {
        return Err(crate::model::ModelError::InvalidOption {
            reason: format!(
                "sweep {joint}:{from}:{to}:{steps}: expected finite bounds and STEPS >= 1"
            ),
        }
        .into());
    }
    if steps > MAX_SWEEP_STEPS {
        return Err(crate::model::ModelError::InvalidOption {
            reason: format!(
                "sweep {joint}:{from}:{to}:{steps}: STEPS = {steps} is more than the \
                 {MAX_SWEEP_STEPS} intervals a sweep may have"
            ),
        }
        .into());
    }
    let sub = model.submechanisms().iter().find(|s| s.joints.contains(&j)).ok_or_else(|| {
        crate::model::ModelError::InvalidOption {
            reason: format!("joint `{joint}` belongs to no submechanism"),
        }
    })?;
    let k = model.independent_joints().iter().position(|&i| i == j).unwrap_or(0);
    let acts: Vec<usize> = sub.active.clone();
    let mut data = model.create_data();
    let mut warm: Option<Vec<f64>> = None;
    let mut points = Vec::with_capacity(steps + 1);
    for s in 0..=steps {
        let x = from + (to - from) * s as f64 / steps as f64;
        let mut qi = vec![0.0; model.independent_joints().len()];
        qi[k] = x;
        let a = assemble(model, &mut data, &qi, warm.as_deref(), &AssemblySettings::default())?;
        let map = compute_actuation_map(model, &mut data, a.q.as_slice())?;
        let row = |aj: usize| model.active_joints().iter().position(|&i| i == aj);
        let mut point = SweepPoint {
            value: x,
            actuators: BTreeMap::new(),
            actuator_lengths: BTreeMap::new(),
            lever_arms: BTreeMap::new(),
            torque_limit: None,
            torque_actuator: None,
            speed_limit: None,
            speed_actuator: None,
            within_stroke: None,
        };
        let mut within = true;
        for &aj in &acts {
            let name = model.joints()[aj].name.clone();
            point.actuators.insert(name.clone(), a.q[aj]);
            if let Some(r) = row(aj) {
                point.lever_arms.insert(name.clone(), map.g_act[(r, k)]);
            }
            if let Some(l) = limits.and_then(|l| l.actuator(aj)) {
                let pos = a.q[aj] + l.offset;
                if l.linear {
                    point.actuator_lengths.insert(name.clone(), pos);
                }
                within &= pos >= l.position[0] - 1e-12 && pos <= l.position[1] + 1e-12;
            }
        }
        if let Some(l) = limits {
            let il = implied_joint_limits(model, &map, l)?;
            let lim = &il[k];
            let n = |o: Option<usize>| o.map(|i| model.joints()[i].name.clone());
            point.torque_limit = lim.torque.is_finite().then_some(lim.torque);
            point.torque_actuator = n(lim.torque_actuator);
            point.speed_limit = lim.speed.is_finite().then_some(lim.speed);
            point.speed_actuator = n(lim.speed_actuator);
            point.within_stroke = Some(within);
        }
        warm = Some(a.q.as_slice().to_vec());
        points.push(point);
    }
    let range = |vals: Vec<f64>| -> Option<[f64; 2]> {
        if vals.is_empty() {
            return None;
        }
        Some([
            vals.iter().copied().fold(f64::INFINITY, f64::min),
            vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ])
    };
    let mut lever_arm_range = BTreeMap::new();
    for &aj in &acts {
        let name = &model.joints()[aj].name;
        let vals: Vec<f64> =
            points.iter().filter_map(|p| p.lever_arms.get(name).map(|x| x.abs())).collect();
        if let Some(r) = range(vals) {
            lever_arm_range.insert(name.clone(), r);
        }
    }
    let torque_range = range(points.iter().filter_map(|p| p.torque_limit).collect());
    let speed_range = range(points.iter().filter_map(|p| p.speed_limit).collect());
    Ok(SweepReport {
        joint: joint.into(),
        submechanism: sub.name.clone(),
        points,
        lever_arm_range,
        torque_range,
        speed_range,
    })
}

/// One row of the Table II-style comparison.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LimitsTableRow {
    /// Independent joint.
    pub joint: String,
    /// Its submechanism.
    pub submechanism: String,
    /// Range of motion given in the limits file (rad), if any.
    pub given_range: Option<[f64; 2]>,
    /// Range of motion allowed by the actuator strokes, other joints at 0 (rad), within the URDF
    /// limits.
    pub stroke_range: Option<[f64; 2]>,
    /// The range the capacities below are taken over (rad).
    pub evaluated_range: [f64; 2],
    /// Torque capacity given in the file `[lower, upper]` (N m).
    pub given_torque: Option<[f64; 2]>,
    /// Implied torque capacity `[min, max]` over the evaluated range (N m).
    pub implied_torque: Option<[f64; 2]>,
    /// Speed capacity given in the file (rad/s).
    pub given_speed: Option<[f64; 2]>,
    /// Implied speed capacity `[min, max]` (rad/s).
    pub implied_speed: Option<[f64; 2]>,
}

/// For every independent joint of a closed-loop submechanism: the range allowed by the actuator
/// strokes and the range of torque and speed capacities implied by the actuator limits, next to
/// the values given in the limits file (the paper's Table II).
pub fn limits_table(
    model: &Model,
    limits: &ActuatorLimits,
    steps: usize,
) -> Result<Vec<LimitsTableRow>, Error> {
    let mut rows = Vec::new();
    for sub in model.submechanisms().iter().filter(|s| !s.loops.is_empty()) {
        for &j in &sub.independent {
            let name = model.joints()[j].name.clone();
            let lim = model.joints()[j].limits;
            let (lo, hi) =
                (lim.lower.max(-std::f64::consts::PI), lim.upper.min(std::f64::consts::PI));
            let full = sweep_report(model, &name, lo, hi, steps, Some(limits))?;
            let stroke_range = stroke_interval(&full)
                .map(|r| refine_stroke_interval(model, limits, j, &full, r))
                .transpose()?;
            let given = limits.tree_joint(j);
            let given_range = given.and_then(|g| g.range);
            let evaluated_range = match (given_range, stroke_range) {
                (Some(r), _) => [r[0].max(lo), r[1].min(hi)],
                (None, Some(r)) => r,
                (None, None) => [lo, hi],
            };
            let part = sweep_report(
                model,
                &name,
                evaluated_range[0],
                evaluated_range[1],
                steps,
                Some(limits),
            )?;
            rows.push(LimitsTableRow {
                joint: name,
                submechanism: sub.name.clone(),
                given_range,
                stroke_range,
                evaluated_range,
                given_torque: given.map(|g| g.torque),
                implied_torque: part.torque_range,
                given_speed: given.map(|g| g.speed),
                implied_speed: part.speed_range,
            });
        }
    }
    Ok(rows)
}

/// The contiguous run of in-stroke sweep points containing the point nearest 0 (grid accuracy).
fn stroke_interval(s: &SweepReport) -> Option<[f64; 2]> {
    let ok: Vec<bool> = s.points.iter().map(|p| p.within_stroke.unwrap_or(true)).collect();
    let centre = s
        .points
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.value.abs().total_cmp(&b.1.value.abs()))
        .map(|(i, _)| i)?;
    if !ok[centre] {
        return None;
    }
    let (mut a, mut b) = (centre, centre);
    while a > 0 && ok[a - 1] {
        a -= 1;
    }
    while b + 1 < ok.len() && ok[b + 1] {
        b += 1;
    }
    let (x, y) = (s.points[a].value, s.points[b].value);
    Some([x.min(y), x.max(y)])
}

/// Whether every actuator of joint `j`'s submechanism is within its stroke with `j` at `x` (the
/// other independent joints at 0), assembled from the warm start `warm`.
fn within_stroke_at(
    model: &Model,
    limits: &ActuatorLimits,
    j: usize,
    x: f64,
    warm: &[f64],
) -> Result<bool, Error> {
    let k = model.independent_joints().iter().position(|&i| i == j).unwrap_or(0);
    let mut qi = vec![0.0; model.independent_joints().len()];
    qi[k] = x;
    let mut data = model.create_data();
    let a = assemble(model, &mut data, &qi, Some(warm), &AssemblySettings::default())?;
    let sub = model.submechanisms().iter().find(|s| s.joints.contains(&j));
    Ok(sub.is_none_or(|s| {
        s.active.iter().all(|&aj| {
            limits.actuator(aj).is_none_or(|l| {
                let p = a.q[aj] + l.offset;
                p >= l.position[0] && p <= l.position[1]
            })
        })
    }))
}

/// Refines the ends of a grid stroke interval by bisection to 1e-6 rad (an end at the sweep's
/// bound stays there).
fn refine_stroke_interval(
    model: &Model,
    limits: &ActuatorLimits,
    j: usize,
    s: &SweepReport,
    r: [f64; 2],
) -> Result<[f64; 2], Error> {
    let warm = |x: f64| -> Result<Vec<f64>, Error> {
        let k = model.independent_joints().iter().position(|&i| i == j).unwrap_or(0);
        let mut qi = vec![0.0; model.independent_joints().len()];
        qi[k] = x;
        let mut data = model.create_data();
        Ok(assemble(model, &mut data, &qi, None, &AssemblySettings::default())?
            .q
            .as_slice()
            .to_vec())
    };
    let step = s.points.get(1).map_or(0.0, |p| (p.value - s.points[0].value).abs());
    let (lo_bound, hi_bound) = (
        s.points.iter().map(|p| p.value).fold(f64::INFINITY, f64::min),
        s.points.iter().map(|p| p.value).fold(f64::NEG_INFINITY, f64::max),
    );
    let mut out = r;
    for (end, outward) in [(0usize, -1.0), (1usize, 1.0)] {
        let inside = r[end];
        let bound = if end == 0 { lo_bound } else { hi_bound };
        if (inside - bound).abs() < 1e-12 {
            continue;
        }
        let (mut a, mut b) = (inside, inside + outward * step);
        let w = warm(a)?;
        while (b - a).abs() > 1e-6 {
            let m = 0.5 * (a + b);
            if within_stroke_at(model, limits, j, m, &w)? {
                a = m;
            } else {
                b = m;
            }
        }
        out[end] = a;
    }
    Ok(out)
}
