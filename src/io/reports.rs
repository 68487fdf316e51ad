//! JSON reports of `sqp-solve model` and `sqp-solve dynamics`.

use super::states::StatesFile;
use crate::algorithms::{compute_rnea_derivatives, forward_kinematics, update_frame_placements};
use crate::model::Model;
use crate::Error;
use nalgebra::{DMatrix, Vector3};
use serde::Serialize;
use std::collections::BTreeMap;

/// How many of each thing a model has.
#[derive(Clone, Debug, Serialize, PartialEq, Eq)]
pub struct ModelCounts {
    /// Movable joints (nv).
    pub movable_joints: usize,
    /// Scalar loop-closure constraints (rows of φ).
    pub loop_constraints: usize,
    /// Loop closures (cut joints).
    pub loops: usize,
    /// Actuated joints.
    pub active: usize,
    /// Independent joints.
    pub independent: usize,
    /// Passive joints (neither active nor independent).
    pub passive: usize,
    /// Submechanisms.
    pub submechanisms: usize,
    /// Frames (URDF links).
    pub frames: usize,
}

/// One scalar loop-closure constraint.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ConstraintInfo {
    /// Row name `<loop>/<axis>`.
    pub name: String,
    /// The loop it belongs to.
    pub r#loop: String,
    /// Its submechanism.
    pub submechanism: String,
    /// Frame whose origin (+ offset) is the constrained point.
    pub point_frame: String,
    /// Offset of the point in the point frame (m).
    pub point_offset: [f64; 3],
    /// Frame in which the point is held.
    pub reference_frame: String,
    /// Constrained direction in the reference frame.
    pub axis: [f64; 3],
    /// The held position of the point in the reference frame (m).
    pub reference_position: [f64; 3],
}

/// One submechanism, by names.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SubmechanismInfo {
    /// Name.
    pub name: String,
    /// Type as written in the loop file.
    pub r#type: String,
    /// Its movable joints.
    pub joints: Vec<String>,
    /// Its actuated joints.
    pub active: Vec<String>,
    /// Its independent joints.
    pub independent: Vec<String>,
    /// Its loops.
    pub loops: Vec<String>,
}

/// The JSON printed by `sqp-solve model`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ModelReport {
    /// Robot name.
    pub name: String,
    /// Counts.
    pub counts: ModelCounts,
    /// Movable joints in model order.
    pub movable_joints: Vec<String>,
    /// Actuated joints.
    pub active_joints: Vec<String>,
    /// Independent joints.
    pub independent_joints: Vec<String>,
    /// Passive joints.
    pub passive_joints: Vec<String>,
    /// Joints locked when building the model.
    pub locked_joints: BTreeMap<String, f64>,
    /// Scalar loop constraints.
    pub constraints: Vec<ConstraintInfo>,
    /// Submechanisms.
    pub submechanisms: Vec<SubmechanismInfo>,
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The report of a model's structure.
pub fn model_report(model: &Model) -> ModelReport {
    let names = |idx: &[usize]| -> Vec<String> {
        idx.iter().map(|&i| model.joints()[i].name.clone()).collect()
    };
    let passive: Vec<usize> = (0..model.nv())
        .filter(|i| !model.active_joints().contains(i) && !model.independent_joints().contains(i))
        .collect();
    let mut constraints = Vec::new();
    for l in model.loops() {
        for (axis, axis_name) in l.axes.iter().zip(&l.axis_names) {
            constraints.push(ConstraintInfo {
                name: format!("{}/{axis_name}", l.name),
                r#loop: l.name.clone(),
                submechanism: model.submechanisms()[l.submechanism].name.clone(),
                point_frame: model.frames()[l.point_frame].name.clone(),
                point_offset: arr(&l.point_offset),
                reference_frame: model.frames()[l.reference_frame].name.clone(),
                axis: arr(axis),
                reference_position: arr(&l.reference_position),
            });
        }
    }
    let submechanisms = model
        .submechanisms()
        .iter()
        .map(|s| SubmechanismInfo {
            name: s.name.clone(),
            r#type: s.kind.clone(),
            joints: names(&s.joints),
            active: names(&s.active),
            independent: names(&s.independent),
            loops: s.loops.iter().map(|&l| model.loops()[l].name.clone()).collect(),
        })
        .collect();
    ModelReport {
        name: model.name.clone(),
        counts: ModelCounts {
            movable_joints: model.nv(),
            loop_constraints: model.n_loop_rows(),
            loops: model.loops().len(),
            active: model.active_joints().len(),
            independent: model.independent_joints().len(),
            passive: passive.len(),
            submechanisms: model.submechanisms().len(),
            frames: model.frames().len(),
        },
        movable_joints: model.joint_names(),
        active_joints: names(model.active_joints()),
        independent_joints: names(model.independent_joints()),
        passive_joints: names(&passive),
        locked_joints: model.options().locked.clone(),
        constraints,
        submechanisms,
    }
}

/// Placement of a frame in the base frame.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FrameOut {
    /// Origin (m).
    pub translation: [f64; 3],
    /// Rotation matrix, row-major.
    pub rotation: [[f64; 3]; 3],
}

/// Dynamics at one state.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DynamicsCase {
    /// Joint efforts by joint name.
    pub tau: BTreeMap<String, f64>,
    /// Mass matrix, rows and columns in `joint_names` order.
    pub mass_matrix: Vec<Vec<f64>>,
    /// ∂τ/∂q, row i = τ_i.
    pub dtau_dq: Vec<Vec<f64>>,
    /// ∂τ/∂v, row i = τ_i.
    pub dtau_dv: Vec<Vec<f64>>,
    /// Frame placements by name.
    pub frames: BTreeMap<String, FrameOut>,
}

/// The JSON printed by `sqp-solve dynamics`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DynamicsReport {
    /// Joint order of the matrices.
    pub joint_names: Vec<String>,
    /// One entry per state.
    pub cases: Vec<DynamicsCase>,
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect()
}

/// Evaluates τ, M, ∂τ/∂q, ∂τ/∂v and frame placements at every state of `states`. `frames` names
/// the frames to report (all frames when `None`). Unknown joint or frame names are errors that
/// name them.
pub fn dynamics_report(
    model: &Model,
    states: &StatesFile,
    frames: Option<&[String]>,
) -> Result<DynamicsReport, Error> {
    let mut model = model.clone();
    if let Some(g) = states.gravity {
        model.gravity = Vector3::from(g);
    }
    let frame_ids: Vec<usize> = match frames {
        Some(names) => names.iter().map(|n| model.frame_index(n)).collect::<Result<_, _>>()?,
        None => (0..model.frames().len()).collect(),
    };
    let mut data = model.create_data();
    let mut cases = Vec::with_capacity(states.cases.len());
    for c in &states.cases {
        let q = model.vector_from_map(&c.q, 0.0)?;
        let v = model.vector_from_map(&c.v, 0.0)?;
        let a = model.vector_from_map(&c.a, 0.0)?;
        compute_rnea_derivatives(&model, &mut data, q.as_slice(), v.as_slice(), a.as_slice())?;
        forward_kinematics(&model, &mut data, q.as_slice())?;
        update_frame_placements(&model, &mut data);
        let frames = frame_ids
            .iter()
            .map(|&f| {
                let m = &data.o_mf[f];
                let r = &m.rotation;
                let rotation = [
                    [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
                    [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
                    [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
                ];
                let name = model.frames()[f].name.clone();
                (name, FrameOut { translation: arr(&m.translation), rotation })
            })
            .collect();
        cases.push(DynamicsCase {
            tau: model.map_from_vector(&data.tau),
            mass_matrix: rows(&data.mass_matrix),
            dtau_dq: rows(&data.dtau_dq),
            dtau_dv: rows(&data.dtau_dv),
            frames,
        });
    }
    Ok(DynamicsReport { joint_names: model.joint_names(), cases })
}
