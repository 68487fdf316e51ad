//! The lift problem, resolved against its model: start state, cost terms and bounds.
//!
//! The entry point here is [`LiftProblem::builder`] (typed sections in code, checked by
//! [`super::LiftProblemBuilder::build`]); a TOML problem file goes through the same builder
//! (`LiftProblem::from_file` in the file layer, `io::problem_file`). A built problem is read through its
//! accessors, and study variants are cheap, checked copies: [`LiftProblem::with_payload`],
//! [`LiftProblem::with_target`], [`LiftProblem::with_intervals`], [`LiftProblem::with_variant`].

use super::builder::LiftProblemBuilder;
use super::sections::VariantKind;
use crate::model::{ActuatorLimits, Model, Payload, TreeLimitSet};
use crate::sqp::SqpSettings;
use crate::Error;
use nalgebra::{DVector, Vector3};
use serde::Serialize;
use std::collections::BTreeMap;
use thiserror::Error as ThisError;

/// A lift problem that is inconsistent in itself or with its model.
#[derive(Debug, ThisError)]
pub enum ProblemError {
    /// A value out of range, a name that matches nothing, a start outside its bounds, a target
    /// out of reach. `reason` names the section (`[horizon]`, `[[cost.frame]] \`hand\``, ...)
    /// and the culprit.
    #[error("invalid lift problem: {reason}")]
    Invalid {
        /// What is wrong.
        reason: String,
    },
}

/// A frame position tracking term.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTarget {
    /// Frame index in the model.
    pub frame: usize,
    /// Frame name.
    pub name: String,
    /// Target position in the base frame (m).
    pub target: Vector3<f64>,
    /// Running weight (multiplied by dt).
    pub running: f64,
    /// Terminal weight.
    pub terminal: f64,
}

/// Simple bounds of the decision variables, per joint or actuator (±inf when unbounded).
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    /// Joint positions (nv).
    pub q_lower: DVector<f64>,
    /// Joint positions (nv).
    pub q_upper: DVector<f64>,
    /// Joint velocities (nv).
    pub v_lower: DVector<f64>,
    /// Joint velocities (nv).
    pub v_upper: DVector<f64>,
    /// Actuator efforts (n_A).
    pub u_lower: DVector<f64>,
    /// Actuator efforts (n_A).
    pub u_upper: DVector<f64>,
}

/// How the model was built, so another tool can rebuild it from an output file alone.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelSource {
    /// Absolute path of the URDF.
    pub urdf: String,
    /// Absolute path of the loop description (null for the tree abstraction or a serial robot).
    pub loops: Option<String>,
    /// Every locked joint and its value.
    pub locked_joints: BTreeMap<String, f64>,
    /// Payloads.
    pub payloads: Vec<Payload>,
    /// Gravity (m/s²).
    pub gravity: [f64; 3],
    /// Absolute path of the problem file (absent for a file without a path, e.g. parsed from a
    /// string), so that `sqp-solve view` can rebuild the problem of an output directory.
    pub problem_file: Option<String>,
    /// The `--model-dir` the problem was resolved with (absolute), if one was given.
    pub model_dir: Option<String>,
}

/// A lift problem resolved against its model. Built by [`LiftProblem::builder`] (or from a
/// problem file), so every field is consistent with the model; read it through the accessors.
#[derive(Clone, Debug)]
pub struct LiftProblem {
    /// The sections it was built from (and the full closed-loop model, payloads included).
    pub(crate) spec: LiftProblemBuilder,
    pub(crate) name: String,
    pub(crate) variant: VariantKind,
    pub(crate) tree_limits: TreeLimitSet,
    /// The model the problem is solved on (the full model or its tree abstraction).
    pub(crate) model: Model,
    pub(crate) actuator_limits: Option<ActuatorLimits>,
    pub(crate) intervals: usize,
    pub(crate) dt: f64,
    pub(crate) q0: DVector<f64>,
    pub(crate) v0: DVector<f64>,
    pub(crate) frames: Vec<FrameTarget>,
    pub(crate) control_weight: f64,
    pub(crate) control_scale: Vec<f64>,
    pub(crate) posture_weights: (f64, f64),
    pub(crate) posture_reference: Vec<f64>,
    pub(crate) posture_factor: Vec<f64>,
    pub(crate) velocity_weights: (f64, f64),
    pub(crate) bounds: Bounds,
    pub(crate) source: ModelSource,
}

/// # Construction and study variants
impl LiftProblem {
    /// A builder on the full closed-loop `model`, every section at its default.
    pub fn builder(model: Model) -> LiftProblemBuilder {
        LiftProblemBuilder::new(model)
    }

    /// The builder this problem was built from, to change any section and build again.
    pub fn to_builder(&self) -> LiftProblemBuilder {
        self.spec.clone()
    }

    /// The same problem with the payload on `frame` at `mass` (kg; offset and inertia kept, a
    /// point mass at the frame origin if the problem had none there): the model's inertias are
    /// rebuilt, start, costs and bounds checked again.
    pub fn with_payload(&self, frame: &str, mass: f64) -> Result<Self, Error> {
        self.to_builder().payload_mass(frame, mass).build()
    }

    /// The same problem with these payloads instead of its own.
    pub fn with_payloads(&self, payloads: Vec<Payload>) -> Result<Self, Error> {
        self.to_builder().payloads(payloads).build()
    }

    /// The same problem with the frame tracking target of `frame` at `target` (m, base frame);
    /// an untracked frame or a terminal target out of reach is an error.
    pub fn with_target(&self, frame: &str, target: [f64; 3]) -> Result<Self, Error> {
        self.to_builder().target(frame, target).build()
    }

    /// The same problem over `intervals` intervals (same duration).
    pub fn with_intervals(&self, intervals: usize) -> Result<Self, Error> {
        self.to_builder().intervals(intervals).build()
    }

    /// The same problem on another variant (full model, or the tree abstraction with limit set
    /// `tree_limits`).
    pub fn with_variant(
        &self,
        kind: VariantKind,
        tree_limits: TreeLimitSet,
    ) -> Result<Self, Error> {
        self.to_builder().variant(kind, tree_limits).build()
    }
}

/// # Accessors
impl LiftProblem {
    /// Problem name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Full model or tree abstraction.
    pub fn variant(&self) -> VariantKind {
        self.variant
    }

    /// Tree limit set (used by the tree variant).
    pub fn tree_limits(&self) -> TreeLimitSet {
        self.tree_limits
    }

    /// The model the problem is solved on.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The full closed-loop model (the same as [`Self::model`] for the full variant), for
    /// mapping tree solutions into actuator space.
    pub fn full_model(&self) -> &Model {
        self.spec.model()
    }

    /// Actuator limits resolved against the full model, if given.
    pub fn actuator_limits(&self) -> Option<&ActuatorLimits> {
        self.actuator_limits.as_ref()
    }

    /// Number of intervals N.
    pub fn intervals(&self) -> usize {
        self.intervals
    }

    /// Interval length (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Start configuration (nq), assembled.
    pub fn q0(&self) -> &DVector<f64> {
        &self.q0
    }

    /// Start velocity (nv).
    pub fn v0(&self) -> &DVector<f64> {
        &self.v0
    }

    /// Frame tracking terms.
    pub fn frames(&self) -> &[FrameTarget] {
        &self.frames
    }

    /// Control weight (running).
    pub fn control_weight(&self) -> f64 {
        self.control_weight
    }

    /// Control residual scale per actuator ([`Model::active_joints`] order).
    pub fn control_scale(&self) -> &[f64] {
        &self.control_scale
    }

    /// Posture running and terminal weights.
    pub fn posture_weights(&self) -> (f64, f64) {
        self.posture_weights
    }

    /// Posture reference per independent joint (its start value).
    pub fn posture_reference(&self) -> &[f64] {
        &self.posture_reference
    }

    /// Posture weight factor per independent joint.
    pub fn posture_factor(&self) -> &[f64] {
        &self.posture_factor
    }

    /// Velocity running and terminal weights.
    pub fn velocity_weights(&self) -> (f64, f64) {
        self.velocity_weights
    }

    /// Simple bounds.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// How the model was built.
    pub fn source(&self) -> &ModelSource {
        &self.source
    }

    /// The SQP settings of the problem (a problem file's `[solver]` table over the defaults).
    pub fn settings(&self) -> &SqpSettings {
        &self.spec.settings
    }
}
