//! The typed sections of a lift problem: what [`super::LiftProblemBuilder`] takes and what a TOML
//! problem file's tables deserialize into (one table per section, same names and defaults).
//!
//! The entry point here is [`HorizonSection`], [`StartSection`], [`CostSection`] (with
//! [`FrameCost`], [`ControlCost`], [`PostureCost`], [`VelocityCost`]), [`LimitsSection`] and
//! [`VariantSection`]. Each section has a documented [`Default`]; the checks that need no model
//! are the sections' `validate` methods, the ones that do run in
//! [`super::LiftProblemBuilder::build`].

use super::problem::ProblemError;
use super::validate;
use crate::model::TreeLimitSet;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Which model the problem is solved on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum VariantKind {
    /// The full closed-loop model with actuator limits.
    #[default]
    Full,
    /// The tree abstraction with joint-space limits.
    Tree,
}

/// `[variant]`: full model or tree abstraction, and the tree's limit set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSection {
    /// `full` or `tree`. Default `full`.
    #[serde(default)]
    pub kind: VariantKind,
    /// Tree limit set: `lower`, `middle` or `upper`. Default `upper`.
    #[serde(default = "default_tree_limits")]
    pub tree_limits: TreeLimitSet,
}

fn default_tree_limits() -> TreeLimitSet {
    TreeLimitSet::Upper
}

impl Default for VariantSection {
    fn default() -> Self {
        Self { kind: VariantKind::Full, tree_limits: default_tree_limits() }
    }
}

/// How the dynamics are discretised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum TranscriptionKind {
    /// Semi-implicit Euler multiple shooting: `v⁺ = v + dt a`, `q⁺ = q + dt v⁺`.
    #[default]
    Euler,
}

/// `[horizon]`: duration and number of intervals.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HorizonSection {
    /// Duration T (s). Default 1 (required in a problem file).
    pub duration: f64,
    /// Number of intervals N (dt = T / N). Default 50 (required in a problem file).
    pub intervals: usize,
    /// Discretisation. Default `euler`.
    #[serde(default)]
    pub transcription: TranscriptionKind,
}

impl Default for HorizonSection {
    fn default() -> Self {
        Self { duration: 1.0, intervals: 50, transcription: TranscriptionKind::Euler }
    }
}

impl HorizonSection {
    /// A horizon of `duration` seconds in `intervals` intervals.
    pub fn new(duration: f64, intervals: usize) -> Self {
        Self { duration, intervals, ..Self::default() }
    }

    /// A finite duration > 0 and at least one interval.
    pub fn validate(&self) -> Result<(), ProblemError> {
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(invalid(format!(
                "[horizon] duration must be > 0 s, found {}",
                self.duration
            )));
        }
        if self.intervals == 0 {
            return Err(invalid("[horizon] intervals must be >= 1".into()));
        }
        Ok(())
    }
}

/// `[start]`: the initial state, by independent joint name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StartSection {
    /// Independent joint values (rad or m); others 0. Default: all 0.
    #[serde(default)]
    pub independent: BTreeMap<String, f64>,
    /// Independent joint velocities (rad/s or m/s). Default: all 0.
    #[serde(default)]
    pub velocity: BTreeMap<String, f64>,
}

/// One `[[cost.frame]]` table: track a frame's position,
/// `running · dt · ½‖p_k − target‖²` per knot plus `terminal · ½‖p_N − target‖²`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameCost {
    /// Frame (URDF link) name.
    pub frame: String,
    /// Target position in the base frame (m).
    pub target: [f64; 3],
    /// Running weight (multiplied by dt). Default 0.
    #[serde(default)]
    pub running: f64,
    /// Terminal weight. Default 0.
    #[serde(default)]
    pub terminal: f64,
}

impl FrameCost {
    /// Track `frame` toward `target` (m, base frame) with the given running and terminal weights.
    pub fn new(frame: &str, target: [f64; 3], running: f64, terminal: f64) -> Self {
        Self { frame: frame.to_string(), target, running, terminal }
    }
}

/// `[cost.control]`: control regularisation `weight · dt · ½‖W u_k‖²`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlCost {
    /// Running weight (multiplied by dt). Default 0.
    #[serde(default)]
    pub weight: f64,
    /// Residual scale W of linear actuators (per N). Default 1.
    #[serde(default = "one")]
    pub linear_scale: f64,
    /// Residual scale W of motors (per N m). Default 1.
    #[serde(default = "one")]
    pub motor_scale: f64,
    /// Residual scale W of tree-variant torques. Default 1.
    #[serde(default = "one")]
    pub tree_scale: f64,
    /// Per-actuator overrides (names or patterns). Default: none.
    #[serde(default)]
    pub scales: BTreeMap<String, f64>,
}

fn one() -> f64 {
    1.0
}

impl Default for ControlCost {
    fn default() -> Self {
        Self {
            weight: 0.0,
            linear_scale: 1.0,
            motor_scale: 1.0,
            tree_scale: 1.0,
            scales: BTreeMap::new(),
        }
    }
}

/// `[cost.posture]`: independent joints toward their start values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PostureCost {
    /// Running weight (multiplied by dt). Default 0.
    #[serde(default)]
    pub running: f64,
    /// Terminal weight. Default 0.
    #[serde(default)]
    pub terminal: f64,
    /// Per-joint weight factors on the squared residual (names or patterns). Default: 1 each.
    #[serde(default)]
    pub factors: BTreeMap<String, f64>,
}

/// `[cost.velocity]`: independent joint velocities toward zero.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct VelocityCost {
    /// Running weight (multiplied by dt). Default 0.
    #[serde(default)]
    pub running: f64,
    /// Terminal weight. Default 0.
    #[serde(default)]
    pub terminal: f64,
}

/// `[cost]`: every cost term. Default: no term.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CostSection {
    /// Frame tracking terms.
    #[serde(default)]
    pub frame: Vec<FrameCost>,
    /// Control regularisation.
    #[serde(default)]
    pub control: ControlCost,
    /// Posture regularisation.
    #[serde(default)]
    pub posture: PostureCost,
    /// Velocity regularisation.
    #[serde(default)]
    pub velocity: VelocityCost,
}

impl CostSection {
    /// Every weight a finite number >= 0 and every target finite (the pattern maps are checked
    /// against the model in [`super::LiftProblemBuilder::build`]).
    pub fn validate(&self) -> Result<(), ProblemError> {
        for f in &self.frame {
            weight(&format!("[[cost.frame]] `{}` running", f.frame), f.running)?;
            weight(&format!("[[cost.frame]] `{}` terminal", f.frame), f.terminal)?;
            if f.target.iter().any(|x| !x.is_finite()) {
                return Err(invalid(format!(
                    "[[cost.frame]] `{}` target {:?} is not finite",
                    f.frame, f.target
                )));
            }
        }
        weight("[cost.control] weight", self.control.weight)?;
        weight("[cost.posture] running", self.posture.running)?;
        weight("[cost.posture] terminal", self.posture.terminal)?;
        weight("[cost.velocity] running", self.velocity.running)?;
        weight("[cost.velocity] terminal", self.velocity.terminal)?;
        let c = &self.control;
        validate::control_scales(c.linear_scale, c.motor_scale, c.tree_scale).map_err(invalid)?;
        Ok(())
    }
}

/// `[limits]`: which hard bounds apply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsSection {
    /// Full: linear actuator length within its stroke. Default true.
    pub stroke: bool,
    /// Full: |speed| of linear actuators. Default true.
    pub actuator_speed: bool,
    /// Full: |force| of linear actuators. Default true.
    pub actuator_force: bool,
    /// Full: |torque| of motors. Default true.
    pub motor_effort: bool,
    /// Full: |speed| of motors. Default false.
    pub motor_speed: bool,
    /// Full: serial independent joints within their position limits. Default true.
    pub serial_positions: bool,
    /// Tree: independent joints within position limits ∩ the limits file's ranges. Default true.
    pub tree_positions: bool,
    /// Tree: |torque| bound of joints without tree limits that are not serial motors with an
    /// effort limit (N m). Default 400.
    pub tree_default_torque: f64,
    /// Tree: |speed| bound of joints without tree limits that are not serial motors with a speed
    /// limit (rad/s). Default 3.14.
    pub tree_default_speed: f64,
}

impl LimitsSection {
    /// The tree abstraction's default torque and speed limits are positive and finite.
    pub fn validate(&self) -> Result<(), ProblemError> {
        validate::tree_defaults(self.tree_default_torque, self.tree_default_speed).map_err(invalid)
    }
}

impl StartSection {
    /// Every start value and velocity is finite.
    pub fn validate(&self) -> Result<(), ProblemError> {
        validate::joint_values("[start] independent", &self.independent).map_err(invalid)?;
        validate::joint_values("[start] velocity", &self.velocity).map_err(invalid)
    }
}

impl Default for LimitsSection {
    #[allow(clippy::approx_constant)] // 3.14 rad/s is the task's figure, not π
    fn default() -> Self {
        Self {
            stroke: true,
            actuator_speed: true,
            actuator_force: true,
            motor_effort: true,
            motor_speed: false,
            serial_positions: true,
            tree_positions: true,
            tree_default_torque: 400.0,
            tree_default_speed: 3.14,
        }
    }
}

pub(crate) fn invalid(reason: String) -> ProblemError {
    ProblemError::Invalid { reason }
}

/// `what` must be a finite number >= 0.
fn weight(what: &str, x: f64) -> Result<(), ProblemError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(invalid(format!("{what} must be a finite number >= 0, found {x}")))
    }
}
