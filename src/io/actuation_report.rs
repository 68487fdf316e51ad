//! Reports on loop assembly and actuator space: `sqp-solve model --assemble / --sweep / --table`
//! (the sweep and the limits table are computed by [`crate::algorithms::sweep_report`] and
//! [`crate::algorithms::limits_table`]).

use crate::algorithms::{
    assemble, compute_actuation_map, Assembly, AssemblySettings, LimitsTableRow,
};
use crate::model::{ActuatorLimits, Data, Model};
use crate::Error;
use serde::Serialize;
use std::collections::BTreeMap;

/// Named matrix: rows and columns labelled by joint names.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct NamedMatrix {
    /// Row labels.
    pub rows: Vec<String>,
    /// Column labels.
    pub cols: Vec<String>,
    /// Entries, row-major.
    pub matrix: Vec<Vec<f64>>,
}

/// The `--assemble` part of `sqp-solve model`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct AssemblyReport {
    /// Every movable joint's value (rad or m).
    pub q: BTreeMap<String, f64>,
    /// Loop residual per constraint row (m).
    pub loop_residual: BTreeMap<String, f64>,
    /// Largest |loop residual| (m).
    pub max_loop_residual: f64,
    /// Actuator positions: joint value (rad or m) per active joint.
    pub actuators: BTreeMap<String, f64>,
    /// Actuator lengths (m) for linear actuators with a known offset (limits file).
    pub actuator_lengths: BTreeMap<String, f64>,
    /// `∂q_A/∂q_I`: rows active joints, columns independent joints.
    pub actuator_jacobian: NamedMatrix,
    /// Continuation steps taken.
    pub continuation_steps: usize,
    /// Newton iterations taken.
    pub newton_iterations: usize,
}

fn names(model: &Model, idx: &[usize]) -> Vec<String> {
    idx.iter().map(|&i| model.joints()[i].name.clone()).collect()
}

/// Assembles at the given independent-joint values and reports the configuration, residual,
/// actuator positions and the actuator Jacobian.
pub fn assembly_report(
    model: &Model,
    independent: &BTreeMap<String, f64>,
    limits: Option<&ActuatorLimits>,
) -> Result<AssemblyReport, Error> {
    let qi = model.independent_from_map(independent)?;
    let mut data = model.create_data();
    let settings = AssemblySettings { check_limits: true, ..Default::default() };
    let a = assemble(model, &mut data, &qi, None, &settings)?;
    report_at(model, &mut data, &a, limits)
}

fn report_at(
    model: &Model,
    data: &mut Data,
    a: &Assembly,
    limits: Option<&ActuatorLimits>,
) -> Result<AssemblyReport, Error> {
    let map = compute_actuation_map(model, data, a.q.as_slice())?;
    let loop_residual =
        model.constraint_names().iter().cloned().zip(data.loop_residual.iter().copied()).collect();
    let act = model.active_joints();
    let actuators = act.iter().map(|&j| (model.joints()[j].name.clone(), a.q[j])).collect();
    let actuator_lengths = act
        .iter()
        .filter_map(|&j| {
            let l = limits?.actuator(j)?;
            l.linear.then(|| (model.joints()[j].name.clone(), a.q[j] + l.offset))
        })
        .collect();
    let matrix =
        (0..map.g_act.nrows()).map(|r| map.g_act.row(r).iter().copied().collect()).collect();
    Ok(AssemblyReport {
        q: model.map_from_vector(&a.q),
        loop_residual,
        max_loop_residual: a.residual,
        actuators,
        actuator_lengths,
        actuator_jacobian: NamedMatrix {
            rows: names(model, act),
            cols: names(model, model.independent_joints()),
            matrix,
        },
        continuation_steps: a.continuation_steps,
        newton_iterations: a.newton_iterations,
    })
}

/// The table as Markdown (degrees, N m, deg/s).
pub fn limits_table_markdown(rows: &[LimitsTableRow]) -> String {
    let d = |r: Option<[f64; 2]>| {
        r.map_or("-".into(), |r| format!("[{:.1}, {:.1}]", r[0].to_degrees(), r[1].to_degrees()))
    };
    let t = |r: Option<[f64; 2]>| r.map_or("-".into(), |r| format!("{:.2} to {:.2}", r[0], r[1]));
    let s = |r: Option<[f64; 2]>| {
        r.map_or("-".into(), |r| format!("{:.0} to {:.0}", r[0].to_degrees(), r[1].to_degrees()))
    };
    let mut out = String::from(
        "| joint | ROM given (deg) | ROM by stroke, within URDF limits (deg) | torque given (Nm) | torque implied (Nm) | speed given (deg/s) | speed implied (deg/s) |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        out += &format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            r.joint,
            d(r.given_range),
            d(r.stroke_range),
            t(r.given_torque),
            t(r.implied_torque),
            s(r.given_speed),
            s(r.implied_speed)
        );
    }
    out
}
