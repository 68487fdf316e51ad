//! The immutable robot model.

use super::build::ModelOptions;
use super::loops::{LoopConstraint, LoopDescription, Submechanism};
use super::tree::{JointLimits, KinematicTree};
use super::{Data, ModelError};
use crate::spatial::{Inertia, Se3};
use nalgebra::{DVector, Vector3};
use std::collections::BTreeMap;
use std::path::Path;

/// The type of a movable joint (one coordinate each, so `nq = nv`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about `axis`; coordinate in rad.
    Revolute,
    /// Translation along `axis`; coordinate in m.
    Prismatic,
}

/// A movable joint of the model. Its frame coincides with its child link's frame; the body it moves
/// is that link plus every link attached to it by fixed (or locked) joints.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Joint name (from the URDF).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Parent joint, `None` when the parent body is the fixed base.
    pub parent: Option<usize>,
    /// Placement of the joint frame in the parent joint's frame (or the base frame) at q = 0.
    pub placement: Se3,
    /// Position, velocity and effort limits from the URDF.
    pub limits: JointLimits,
    /// Frame index of the child link.
    pub frame: usize,
}

/// A named frame rigidly attached to a body: one per URDF link.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Frame (link) name.
    pub name: String,
    /// Joint whose body carries the frame; `None` for frames fixed to the base.
    pub parent: Option<usize>,
    /// Placement of the frame in the parent joint's frame (or in the base frame).
    pub placement: Se3,
}

/// A robot model: an immutable kinematic tree of 1-dof joints with body inertias, named frames,
/// loop-closure constraints and submechanisms. Build one with [`Model::from_urdf`] or
/// [`Model::from_files`], create its workspace with [`Model::create_data`], and evaluate it with
/// the free functions of the algorithms layer (above this one).
///
/// The base frame is the URDF root link's frame (fixed base). Joint order is depth-first over the
/// URDF tree, children in the order their joints appear in the file; every vector indexed by joint
/// (q, v, a, tau) follows [`Model::joint_names`].
#[derive(Clone, Debug)]
pub struct Model {
    /// Robot name from the URDF.
    pub name: String,
    /// Gravity acceleration in the base frame (m/s²). Default `[0, 0, -9.81]`.
    pub gravity: Vector3<f64>,
    pub(crate) joints: Vec<Joint>,
    pub(crate) inertias: Vec<Inertia>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) loops: Vec<LoopConstraint>,
    pub(crate) submechanisms: Vec<Submechanism>,
    pub(crate) active: Vec<usize>,
    pub(crate) independent: Vec<usize>,
    pub(crate) constraint_names: Vec<String>,
    pub(crate) tree: KinematicTree,
    pub(crate) description: Option<LoopDescription>,
    pub(crate) options: ModelOptions,
}

impl Model {
    /// Loads a model from a URDF file without loop closures.
    pub fn from_urdf(urdf: impl AsRef<Path>) -> Result<Self, ModelError> {
        let tree = super::urdf::load_tree(urdf)?;
        Self::build(tree, None, ModelOptions::default())
    }

    /// Loads a model from a URDF file and an optional loop description (`submechanisms.yml` or
    /// our TOML format).
    pub fn from_files(
        urdf: impl AsRef<Path>,
        loops: Option<&Path>,
        options: ModelOptions,
    ) -> Result<Self, ModelError> {
        let tree = super::urdf::load_tree(urdf)?;
        let description = loops.map(LoopDescription::from_file).transpose()?;
        Self::build(tree, description, options)
    }

    /// A workspace for the algorithms, sized for this model.
    pub fn create_data(&self) -> Data {
        Data::new(self)
    }

    /// Number of configuration coordinates (equal to [`Model::nv`]: every joint has one).
    #[inline]
    pub fn nq(&self) -> usize {
        self.joints.len()
    }

    /// Number of velocity coordinates (movable joints).
    #[inline]
    pub fn nv(&self) -> usize {
        self.joints.len()
    }

    /// The movable joints, in model order.
    #[inline]
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Joint names in model order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Index of the movable joint named `name`.
    pub fn joint_index(&self, name: &str) -> Result<usize, ModelError> {
        self.joints.iter().position(|j| j.name == name).ok_or_else(|| self.unknown_joint(name))
    }

    /// The error for an unknown joint name, telling whether the name is a fixed or locked joint.
    pub(crate) fn unknown_joint(&self, name: &str) -> ModelError {
        let hint = if self.tree.joint_index(name).is_some() {
            " (it is a fixed or locked joint of the URDF, not a movable joint of this model)"
        } else {
            ""
        };
        ModelError::UnknownJoint { name: name.into(), model: self.name.clone(), hint: hint.into() }
    }

    /// Spatial inertia of each joint's body, in the joint frame (payloads included).
    #[inline]
    pub fn inertias(&self) -> &[Inertia] {
        &self.inertias
    }

    /// The named frames (one per URDF link).
    #[inline]
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Index of the frame named `name`.
    pub fn frame_index(&self, name: &str) -> Result<usize, ModelError> {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| ModelError::UnknownFrame { name: name.into(), model: self.name.clone() })
    }

    /// The loop-closure constraints.
    #[inline]
    pub fn loops(&self) -> &[LoopConstraint] {
        &self.loops
    }

    /// Number of scalar loop-closure constraints (rows of φ(q)).
    #[inline]
    pub fn n_loop_rows(&self) -> usize {
        self.constraint_names.len()
    }

    /// Names of the rows of φ(q): `"<loop>/<axis>"`.
    #[inline]
    pub fn constraint_names(&self) -> &[String] {
        &self.constraint_names
    }

    /// The submechanisms (every movable joint belongs to exactly one).
    #[inline]
    pub fn submechanisms(&self) -> &[Submechanism] {
        &self.submechanisms
    }

    /// Actuated joints, in model order.
    #[inline]
    pub fn active_joints(&self) -> &[usize] {
        &self.active
    }

    /// Independent joints, in model order.
    #[inline]
    pub fn independent_joints(&self) -> &[usize] {
        &self.independent
    }

    /// Dependent joints: movable joints that are not independent, in model order.
    pub fn dependent_joints(&self) -> Vec<usize> {
        (0..self.nv()).filter(|j| !self.independent.contains(j)).collect()
    }

    /// The raw kinematic tree the model was built from.
    #[inline]
    pub fn tree(&self) -> &KinematicTree {
        &self.tree
    }

    /// The loop description the model was built from, if any.
    #[inline]
    pub fn loop_description(&self) -> Option<&LoopDescription> {
        self.description.as_ref()
    }

    /// The options (locked joints, payloads) the model was built with.
    #[inline]
    pub fn options(&self) -> &ModelOptions {
        &self.options
    }

    /// True when joint `ancestor` is `joint` or one of its ancestors.
    pub fn supports(&self, ancestor: usize, joint: usize) -> bool {
        let mut j = Some(joint);
        while let Some(k) = j {
            if k == ancestor {
                return true;
            }
            if k < ancestor {
                return false;
            }
            j = self.joints[k].parent;
        }
        false
    }

    /// A joint-space vector from `{joint name: value}`; joints left out take `default`.
    /// `what` names the vector in errors (e.g. `"q"`).
    pub fn vector_from_map(
        &self,
        values: &BTreeMap<String, f64>,
        default: f64,
    ) -> Result<DVector<f64>, ModelError> {
        let mut x = DVector::from_element(self.nv(), default);
        for (name, &value) in values {
            let i = self.joint_index(name)?;
            if !value.is_finite() {
                return Err(ModelError::NonFinite { what: format!("value of joint `{name}`") });
            }
            x[i] = value;
        }
        Ok(x)
    }

    /// Values of the independent joints (in [`Model::independent_joints`] order) from
    /// `{joint name: value}`; independent joints left out are 0. A name that is not an independent
    /// joint is an error naming it.
    pub fn independent_from_map(
        &self,
        values: &BTreeMap<String, f64>,
    ) -> Result<Vec<f64>, ModelError> {
        let mut x = vec![0.0; self.independent.len()];
        for (name, &value) in values {
            let j = self.joint_index(name)?;
            let Some(k) = self.independent.iter().position(|&i| i == j) else {
                let indep: Vec<&str> =
                    self.independent.iter().map(|&i| self.joints[i].name.as_str()).collect();
                return Err(ModelError::NotIndependent {
                    name: name.clone(),
                    independent: indep.join(", "),
                });
            };
            if !value.is_finite() {
                return Err(ModelError::NonFinite { what: format!("value of joint `{name}`") });
            }
            x[k] = value;
        }
        Ok(x)
    }

    /// `{joint name: value}` from a joint-space vector.
    pub fn map_from_vector(&self, x: &DVector<f64>) -> BTreeMap<String, f64> {
        self.joints.iter().zip(x.iter()).map(|(j, &v)| (j.name.clone(), v)).collect()
    }

    /// Checks that a vector has `nv` entries; `what` names it in the error.
    pub fn check_size(&self, what: &'static str, len: usize) -> Result<(), crate::Error> {
        if len != self.nv() {
            return Err(crate::Error::Dimension { what, expected: self.nv(), got: len });
        }
        Ok(())
    }
}
