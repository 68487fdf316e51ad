//! Building a lift problem in code: [`LiftProblemBuilder`], one typed section at a time, then
//! [`LiftProblemBuilder::build`], which checks everything against the model and resolves names
//! into per-joint numbers. A TOML problem file is read into the same sections
//! (`io::problem_file`), so both paths run the same checks and give the same messages.
//!
//! The entry point here is [`super::LiftProblem::builder`].
//!
//! `build` runs, in order: [`LiftProblemBuilder::validate`] (the sections alone), the full model
//! with the payloads, its joint position limits (names of movable joints) and actuator limits, the variant's model, `start_state` (assembled),
//! `resolve_costs` (names and patterns against the model), the bounds (`bounds::make_bounds`)
//! and `check_start` (the fixed start within its bounds).

use super::bounds::make_bounds;
use super::problem::{FrameTarget, LiftProblem, ModelSource, ProblemError};
use super::sections::{
    invalid, CostSection, FrameCost, HorizonSection, LimitsSection, StartSection, VariantKind,
    VariantSection,
};
use crate::algorithms::{assemble, compute_actuation_map, AssemblySettings};
use crate::model::{
    check_joint_position_limits, glob_match, JointKind, LimitsFile, Model, ModelError, Payload,
    TreeLimitSet,
};
use crate::sqp::SqpSettings;
use crate::Error;
use nalgebra::{DVector, Vector3};
use std::collections::BTreeMap;
use std::path::Path;

/// A lift problem under construction: the full closed-loop model and typed sections, each with
/// its documented default. Setters chain; [`LiftProblemBuilder::build`] checks and resolves.
///
/// ```no_run
/// # fn main() -> Result<(), hybrid_trajopt::Error> {
/// use hybrid_trajopt::{FrameCost, HorizonSection, LiftProblem, Model, ModelOptions};
/// let model = Model::from_files(
///     "models/hybrid_arm.urdf",
///     Some("models/hybrid_arm.loops.toml".as_ref()),
///     ModelOptions::default(),
/// )?;
/// let problem = LiftProblem::builder(model)
///     .name("reach")
///     .horizon(HorizonSection::new(1.0, 40))
///     .start_position("elbow", -0.5)
///     .frame_cost(FrameCost::new("hand", [0.5, 0.2, 0.45], 0.0, 1e3))
///     .build()?;
/// # Ok(()) }
/// ```
#[derive(Clone, Debug)]
pub struct LiftProblemBuilder {
    /// The full closed-loop model (payloads of [`Self::payloads`] replace its own at build).
    model: Model,
    /// The payloads to attach (`None`: the model's own).
    payloads: Option<Vec<Payload>>,
    /// Problem name. Default: the model's name.
    pub name: String,
    /// Actuator limits and tree limit sets (names, resolved against the model at build), and the
    /// name of their source for messages. Default: none (no actuator bounds).
    limits_file: Option<(LimitsFile, String)>,
    /// Position limits of independent joints by name (rad), replacing the URDF's, and the name
    /// of their source for messages. Default: none.
    joint_position_limits: Option<(BTreeMap<String, [f64; 2]>, String)>,
    /// Full model or tree abstraction.
    pub variant: VariantSection,
    /// Duration and intervals.
    pub horizon: HorizonSection,
    /// Initial state.
    pub start: StartSection,
    /// Cost terms.
    pub cost: CostSection,
    /// Which hard bounds apply.
    pub limits: LimitsSection,
    /// SQP settings. Default [`SqpSettings::default`].
    pub settings: SqpSettings,
    /// Mistakes of chained setters, reported by [`Self::validate`].
    deferred: Vec<String>,
    /// Where the problem came from, recorded in [`ModelSource`]. Default: nothing.
    origin: Origin,
}

/// The problem file and model directory a problem was read with (absolute paths), recorded in
/// the outputs so that `sqp-solve view` can rebuild the problem.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Origin {
    /// The problem file, if the problem was read from one.
    pub problem_file: Option<String>,
    /// The model directory (`${RH5V2_DIR}`), if one was given.
    pub model_dir: Option<String>,
}

impl LiftProblemBuilder {
    /// A builder on the full closed-loop `model` (payloads, locked joints and gravity are the
    /// model's), every section at its default.
    pub fn new(model: Model) -> Self {
        Self {
            name: model.name.clone(),
            model,
            payloads: None,
            limits_file: None,
            joint_position_limits: None,
            variant: VariantSection::default(),
            horizon: HorizonSection::default(),
            start: StartSection::default(),
            cost: CostSection::default(),
            limits: LimitsSection::default(),
            settings: SqpSettings::default(),
            deferred: Vec::new(),
            origin: Origin::default(),
        }
    }

    /// The full model the builder started from.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Problem name (used in outputs).
    #[must_use]
    pub fn name(mut self, name: &str) -> Self {
        self.name = name.to_string();
        self
    }

    /// Actuator limits and tree limit sets (see [`LimitsFile`]); `source` names them in messages.
    #[must_use]
    pub fn actuator_limits(mut self, limits: LimitsFile, source: &str) -> Self {
        self.limits_file = Some((limits, source.to_string()));
        self
    }

    /// Position limits of independent joints by name (rad), replacing the URDF's; `source`
    /// names them in messages. [`Self::build`] checks that each names a movable joint of the
    /// model's URDF ([`check_joint_position_limits`]).
    #[must_use]
    pub fn joint_position_limits(
        mut self,
        limits: BTreeMap<String, [f64; 2]>,
        source: &str,
    ) -> Self {
        self.joint_position_limits = Some((limits, source.to_string()));
        self
    }

    /// The variant: `kind` and, for the tree abstraction, its limit set.
    #[must_use]
    pub fn variant(mut self, kind: VariantKind, tree_limits: TreeLimitSet) -> Self {
        self.variant = VariantSection { kind, tree_limits };
        self
    }

    /// Duration and number of intervals.
    #[must_use]
    pub fn horizon(mut self, horizon: HorizonSection) -> Self {
        self.horizon = horizon;
        self
    }

    /// The number of intervals (same duration).
    #[must_use]
    pub fn intervals(mut self, intervals: usize) -> Self {
        self.horizon.intervals = intervals;
        self
    }

    /// The whole initial state.
    #[must_use]
    pub fn start(mut self, start: StartSection) -> Self {
        self.start = start;
        self
    }

    /// The start value of independent joint `joint` (rad or m).
    #[must_use]
    pub fn start_position(mut self, joint: &str, value: f64) -> Self {
        self.start.independent.insert(joint.to_string(), value);
        self
    }

    /// The start velocity of independent joint `joint` (rad/s or m/s).
    #[must_use]
    pub fn start_velocity(mut self, joint: &str, value: f64) -> Self {
        self.start.velocity.insert(joint.to_string(), value);
        self
    }

    /// Every cost term.
    #[must_use]
    pub fn cost(mut self, cost: CostSection) -> Self {
        self.cost = cost;
        self
    }

    /// Adds a frame tracking term.
    #[must_use]
    pub fn frame_cost(mut self, term: FrameCost) -> Self {
        self.cost.frame.push(term);
        self
    }

    /// Moves the target of every tracking term of `frame` to `target` (m, base frame); a frame
    /// without a term is an error at build.
    #[must_use]
    pub fn target(mut self, frame: &str, target: [f64; 3]) -> Self {
        let mut found = false;
        for f in self.cost.frame.iter_mut().filter(|f| f.frame == frame) {
            f.target = target;
            found = true;
        }
        if !found {
            let tracked: Vec<&str> = self.cost.frame.iter().map(|f| f.frame.as_str()).collect();
            self.deferred.push(format!(
                "target of frame `{frame}`: no [[cost.frame]] term tracks it (tracked: {})",
                tracked.join(", ")
            ));
        }
        self
    }

    /// Which hard bounds apply.
    #[must_use]
    pub fn limits(mut self, limits: LimitsSection) -> Self {
        self.limits = limits;
        self
    }

    /// Where the problem came from (recorded in the outputs' `model` entry).
    #[must_use]
    pub fn origin(mut self, origin: Origin) -> Self {
        self.origin = origin;
        self
    }

    /// SQP settings.
    #[must_use]
    pub fn settings(mut self, settings: SqpSettings) -> Self {
        self.settings = settings;
        self
    }

    /// The payloads, replacing the model's own.
    #[must_use]
    pub fn payloads(mut self, payloads: Vec<Payload>) -> Self {
        self.payloads = Some(payloads);
        self
    }

    /// Sets the mass (kg) of the payload on `frame`, keeping its offset and inertia; adds a point
    /// mass at the frame's origin if there is none.
    #[must_use]
    pub fn payload_mass(mut self, frame: &str, mass: f64) -> Self {
        let mut payloads = self.current_payloads().to_vec();
        match payloads.iter_mut().find(|p| p.frame == frame) {
            Some(p) => p.mass = mass,
            None => payloads.push(Payload::point_mass(frame, mass, [0.0; 3])),
        }
        self.payloads = Some(payloads);
        self
    }

    /// The payloads the problem will carry.
    pub fn current_payloads(&self) -> &[Payload] {
        self.payloads.as_deref().unwrap_or(&self.model.options().payloads)
    }

    /// The checks that need no model: horizon, cost weights and targets, settings, and the
    /// setters' own (a target for an untracked frame).
    pub fn validate(&self) -> Result<(), Error> {
        if let Some(reason) = self.deferred.first() {
            return Err(invalid(reason.clone()).into());
        }
        self.horizon.validate()?;
        self.start.validate()?;
        self.cost.validate()?;
        self.limits.validate()?;
        super::validate::payloads(self.current_payloads()).map_err(invalid)?;
        self.settings.validate().map_err(crate::sqp::SqpError::from)?;
        Ok(())
    }

    /// Checks the sections against the model and resolves them into a [`LiftProblem`].
    pub fn build(mut self) -> Result<LiftProblem, Error> {
        self.validate()?;
        if let Some(payloads) = self.payloads.take() {
            if payloads != self.model.options().payloads {
                self.model = self.model.with_payloads_replaced(&payloads)?;
            }
        }
        let full = &self.model;
        if let Some((limits, source)) = &self.joint_position_limits {
            check_joint_position_limits(limits, full, source)?;
        }
        let actuator_limits = match &self.limits_file {
            Some((file, source)) => Some(file.resolve(full, source)?),
            None => None,
        };
        let kind = self.variant.kind;
        let model = match kind {
            VariantKind::Full => full.clone(),
            VariantKind::Tree => full.tree_abstraction()?,
        };
        let (q0, v0) = start_state(full, &model, kind, &self.start)?;
        let costs = resolve_costs(&model, kind, &self.cost, &q0)?;
        let bounds = make_bounds(
            &self.limits,
            kind,
            self.variant.tree_limits,
            &model,
            full,
            actuator_limits.as_ref(),
            self.joint_position_limits.as_ref().map(|(limits, _)| limits),
        )?;
        let limits_source = self.limits_file.as_ref().map(|(_, source)| source.as_str());
        check_start(&model, &q0, &v0, &bounds, limits_source)?;
        let source = ModelSource::of(&model, full, kind, &self.origin);
        let intervals = self.horizon.intervals;
        Ok(LiftProblem {
            name: self.name.clone(),
            variant: kind,
            tree_limits: self.variant.tree_limits,
            model,
            actuator_limits,
            intervals,
            dt: self.horizon.duration / intervals as f64,
            q0,
            v0,
            frames: costs.frames,
            control_weight: self.cost.control.weight,
            control_scale: costs.control_scale,
            posture_weights: (self.cost.posture.running, self.cost.posture.terminal),
            posture_reference: costs.posture_reference,
            posture_factor: costs.posture_factor,
            velocity_weights: (self.cost.velocity.running, self.cost.velocity.terminal),
            bounds,
            source,
            spec: self,
        })
    }
}

/// The start state `(q0, v0)` of the variant's `model`: for the full model the loops are
/// assembled at the independent joints' values and the velocity is mapped through the
/// actuation map `G`; for the tree abstraction the values are taken as they are.
pub(crate) fn start_state(
    full: &Model,
    model: &Model,
    kind: VariantKind,
    start: &StartSection,
) -> Result<(DVector<f64>, DVector<f64>), Error> {
    let qi = full.independent_from_map(&start.independent)?;
    crate::algorithms::check_within_limits(full, &qi, "[start] independent")?;
    let vi = full.independent_from_map(&start.velocity)?;
    match kind {
        VariantKind::Full => {
            let mut data = full.create_data();
            let a = assemble(full, &mut data, &qi, None, &AssemblySettings::default())?;
            let map = compute_actuation_map(full, &mut data, a.q.as_slice())?;
            let v0 = &map.g * DVector::from_column_slice(&vi);
            Ok((a.q, v0))
        }
        VariantKind::Tree => {
            let names = |x: &[f64]| -> BTreeMap<String, f64> {
                full.independent_joints()
                    .iter()
                    .zip(x)
                    .map(|(&j, &v)| (full.joints()[j].name.clone(), v))
                    .collect()
            };
            Ok((model.vector_from_map(&names(&qi), 0.0)?, model.vector_from_map(&names(&vi), 0.0)?))
        }
    }
}

/// The cost terms resolved against the model.
pub(crate) struct ResolvedCosts {
    /// Frame tracking terms by frame index.
    pub frames: Vec<FrameTarget>,
    /// Control residual scale per actuator ([`Model::active_joints`] order).
    pub control_scale: Vec<f64>,
    /// Posture reference per independent joint (its start value).
    pub posture_reference: Vec<f64>,
    /// Posture weight factor per independent joint.
    pub posture_factor: Vec<f64>,
}

/// Resolves frame names, control scales and posture factors (names or patterns) against `model`;
/// a terminal target beyond the chain's reach is rejected (`check_reach`).
pub(crate) fn resolve_costs(
    model: &Model,
    kind: VariantKind,
    cost: &CostSection,
    q0: &DVector<f64>,
) -> Result<ResolvedCosts, Error> {
    let mut frames = Vec::new();
    for f in &cost.frame {
        let frame = model.frame_index(&f.frame)?;
        if f.terminal > 0.0 {
            check_reach(model, frame, &f.frame, Vector3::from(f.target))?;
        }
        frames.push(FrameTarget {
            frame,
            name: f.frame.clone(),
            target: Vector3::from(f.target),
            running: f.running,
            terminal: f.terminal,
        });
    }
    let ctl = &cost.control;
    let mut control_scale = Vec::new();
    for &j in model.active_joints() {
        let joint = &model.joints()[j];
        let default = match (kind, joint.kind) {
            (VariantKind::Tree, _) => ctl.tree_scale,
            (VariantKind::Full, JointKind::Prismatic) => ctl.linear_scale,
            (VariantKind::Full, JointKind::Revolute) => ctl.motor_scale,
        };
        control_scale.push(
            pattern_value(&ctl.scales, &joint.name, "[cost.control] scales")?.unwrap_or(default),
        );
    }
    check_patterns(&ctl.scales, model, model.active_joints(), "[cost.control] scales")?;
    let ind = model.independent_joints();
    let posture = &cost.posture;
    check_patterns(&posture.factors, model, ind, "[cost.posture] factors")?;
    let mut posture_factor = Vec::with_capacity(ind.len());
    for &j in ind {
        let name = &model.joints()[j].name;
        posture_factor
            .push(pattern_value(&posture.factors, name, "[cost.posture] factors")?.unwrap_or(1.0));
    }
    let posture_reference = ind.iter().map(|&j| q0[j]).collect();
    Ok(ResolvedCosts { frames, control_scale, posture_reference, posture_factor })
}

/// The start is fixed (the NLP cannot move it), so it must respect the bounds it is held to.
/// `limits_source` names the actuator limits (strokes, speeds) in the message, if they were given.
pub(crate) fn check_start(
    model: &Model,
    q0: &DVector<f64>,
    v0: &DVector<f64>,
    bounds: &super::Bounds,
    limits_source: Option<&str>,
) -> Result<(), ProblemError> {
    let from = match limits_source {
        Some(source) => format!(" of `{source}`"),
        None => String::new(),
    };
    let violations = outside(model, q0, &bounds.q_lower, &bounds.q_upper);
    if !violations.is_empty() {
        return Err(invalid(format!(
            "the start configuration violates position limits (actuator strokes{from} or joint \
             limits): {}",
            violations.join("; ")
        )));
    }
    let violations = outside(model, v0, &bounds.v_lower, &bounds.v_upper);
    if !violations.is_empty() {
        return Err(invalid(format!(
            "the start velocity violates speed limits (actuator speeds{from} or joint speeds, \
             mapped from [start] velocity): {}",
            violations.join("; ")
        )));
    }
    Ok(())
}

/// `"JOINT = value outside [lo, hi]"` for every joint whose `value` lies outside its bounds (by
/// more than 1e-9 relative).
fn outside(
    model: &Model,
    value: &DVector<f64>,
    lo: &DVector<f64>,
    hi: &DVector<f64>,
) -> Vec<String> {
    model
        .joints()
        .iter()
        .enumerate()
        .filter(|&(j, _)| {
            let tol = 1e-9 * (1.0 + value[j].abs());
            value[j] < lo[j] - tol || value[j] > hi[j] + tol
        })
        .map(|(j, joint)| {
            format!("{} = {:.6} outside [{:.6}, {:.6}]", joint.name, value[j], lo[j], hi[j])
        })
        .collect()
}

/// The value for `name` in a `{name or pattern: value}` map: an exact key first, then the only
/// matching pattern (two patterns with different values is an error).
fn pattern_value(
    map: &BTreeMap<String, f64>,
    name: &str,
    what: &str,
) -> Result<Option<f64>, Error> {
    if let Some(v) = map.get(name) {
        return Ok(Some(*v));
    }
    let hits: Vec<(&String, &f64)> = map.iter().filter(|(p, _)| glob_match(p, name)).collect();
    match hits.as_slice() {
        [] => Ok(None),
        [(_, v)] => Ok(Some(**v)),
        many if many.iter().all(|(_, v)| *v == many[0].1) => Ok(Some(*many[0].1)),
        many => Err(ModelError::InvalidOption {
            reason: format!(
                "{what}: joint `{name}` matches several patterns with different values ({})",
                many.iter().map(|(p, _)| p.as_str()).collect::<Vec<_>>().join(", ")
            ),
        }
        .into()),
    }
}

/// Rejects a terminal target that no configuration can reach: farther from the origin of the
/// frame's first movable ancestor (fixed in the base) than the sum of the link offsets along the
/// chain plus the prismatic joints' largest travel. The bound is conservative (it ignores joint
/// limits of revolute joints), so a target it accepts may still be out of reach.
fn check_reach(
    model: &Model,
    frame: usize,
    name: &str,
    target: Vector3<f64>,
) -> Result<(), ProblemError> {
    let joints = model.joints();
    let f = &model.frames()[frame];
    let mut reach = f.placement.translation.norm();
    let mut j = f.parent;
    let mut root = None;
    while let Some(i) = j {
        let joint = &joints[i];
        if joint.kind == JointKind::Prismatic {
            reach += joint.limits.lower.abs().max(joint.limits.upper.abs());
        }
        match joint.parent {
            Some(_) => reach += joint.placement.translation.norm(),
            None => root = Some(i),
        }
        j = joint.parent;
    }
    let Some(root) = root else { return Ok(()) };
    // The root joint's origin is fixed in the base frame.
    let origin = joints[root].placement.translation;
    let dist = (target - origin).norm();
    if dist > reach * (1.0 + 1e-9) {
        return Err(invalid(format!(
            "[[cost.frame]] `{name}`: target [{:.4}, {:.4}, {:.4}] m is {dist:.3} m from the \
             chain's first joint `{}`, but the chain reaches at most {reach:.3} m",
            target.x, target.y, target.z, joints[root].name
        )));
    }
    Ok(())
}

/// Every key of a pattern map must be a finite number >= 0 and match one of `joints`.
fn check_patterns(
    map: &BTreeMap<String, f64>,
    model: &Model,
    joints: &[usize],
    what: &str,
) -> Result<(), ProblemError> {
    for (p, v) in map {
        if !v.is_finite() || *v < 0.0 {
            return Err(invalid(format!("{what}: `{p}` = {v} must be a finite number >= 0")));
        }
        if !joints.iter().any(|&j| glob_match(p, &model.joints()[j].name)) {
            let names: Vec<&str> =
                joints.iter().map(|&j| model.joints()[j].name.as_str()).collect();
            return Err(invalid(format!(
                "{what}: `{p}` matches none of the joints it applies to ({})",
                names.join(", ")
            )));
        }
    }
    Ok(())
}

impl ModelSource {
    /// How `model` (the variant's) was built from `full`'s files: absolute paths where they
    /// exist, the variant's locked joints, the payloads and gravity, and where the problem came
    /// from.
    pub fn of(model: &Model, full: &Model, kind: VariantKind, origin: &Origin) -> Self {
        let abs = |p: &str| {
            std::fs::canonicalize(Path::new(p))
                .map_or_else(|_| p.to_string(), |a| a.display().to_string())
        };
        ModelSource {
            urdf: abs(&full.tree().source),
            loops: match kind {
                VariantKind::Full => full.loop_description().map(|d| abs(&d.source)),
                VariantKind::Tree => None,
            },
            locked_joints: model.options().locked.clone(),
            payloads: full.options().payloads.clone(),
            gravity: full.options().gravity,
            problem_file: origin.problem_file.clone(),
            model_dir: origin.model_dir.clone(),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::ModelOptions;
    use crate::ocp::{ControlCost, PostureCost, VelocityCost};

    const ROOT: &str = env!("CARGO_MANIFEST_DIR");

    fn arm_model() -> Model {
        Model::from_files(
            format!("{ROOT}/models/hybrid_arm.urdf"),
            Some(format!("{ROOT}/models/hybrid_arm.loops.toml").as_ref()),
            ModelOptions::default(),
        )
        .unwrap()
    }

    /// `problems/hybrid_arm_lift.toml`, written in code (the file layer's tests compare the
    /// two).
    pub(crate) fn arm_builder() -> LiftProblemBuilder {
        let limits_path = format!("{ROOT}/problems/hybrid_arm_limits.toml");
        LiftProblem::builder(arm_model())
            .name("hybrid_arm_lift")
            .payload_mass("hand", 3.0)
            .actuator_limits(LimitsFile::from_file(&limits_path).unwrap(), &limits_path)
            .horizon(HorizonSection::new(1.0, 50))
            .start_position("shoulder_pitch", -0.4)
            .start_position("elbow", -0.5)
            .cost(CostSection {
                control: ControlCost { weight: 1e-4, linear_scale: 0.05, ..Default::default() },
                posture: PostureCost {
                    running: 1.0,
                    terminal: 1.0,
                    factors: [("torso_*".to_string(), 100.0)].into(),
                },
                velocity: VelocityCost { running: 1.0, terminal: 1.0 },
                ..CostSection::default()
            })
            .frame_cost(FrameCost::new("hand", [0.50, 0.23, 0.45], 10.0, 1e5))
    }

    fn arm_problem() -> LiftProblem {
        arm_builder().build().unwrap()
    }

    /// A payload change rebuilds the inertias: the model's total mass grows by exactly the added
    /// mass, on the full model and on the tree abstraction; start and bounds do not move.
    #[test]
    fn with_payload_updates_the_inertias_of_both_models() {
        let p = arm_problem();
        let total = |m: &Model| m.inertias().iter().map(|i| i.mass).sum::<f64>();
        let heavier = p.with_payload("hand", 5.0).unwrap();
        assert!((total(heavier.model()) - total(p.model()) - 2.0).abs() < 1e-12);
        assert_eq!(heavier.q0(), p.q0());
        assert_eq!(heavier.bounds(), p.bounds());
        assert_eq!(heavier.source().payloads[0].mass, 5.0);
        let tree = p.with_variant(VariantKind::Tree, TreeLimitSet::Upper).unwrap();
        let tree_heavier = tree.with_payload("hand", 5.0).unwrap();
        assert!((total(tree_heavier.model()) - total(tree.model()) - 2.0).abs() < 1e-12);
        assert!((total(tree_heavier.full_model()) - total(heavier.model())).abs() < 1e-12);
        // A payload on a new frame is a point mass at its origin; a bad mass is rejected.
        let more = p.with_payload("forearm", 1.0).unwrap();
        assert_eq!(more.source().payloads.len(), 2);
        let e = p.with_payload("hand", -1.0).unwrap_err().to_string();
        assert!(e.contains("hand") && e.contains("mass"), "{e}");
        let e = p.with_payload("hnd", 1.0).unwrap_err().to_string();
        assert!(e.contains("`hnd`"), "{e}");
    }

    /// The file path's check of joint position limits runs on a built problem too: a name that
    /// is not a movable joint of the URDF is an error naming the source and the joint.
    #[test]
    fn joint_position_limits_must_name_movable_joints() {
        let limits = |name: &str| [(name.to_string(), [-1.0, 1.0])].into();
        let e = arm_builder()
            .joint_position_limits(limits("elbw"), "my_limits.toml")
            .build()
            .unwrap_err()
            .to_string();
        assert!(e.contains("my_limits.toml") && e.contains("`elbw`"), "{e}");
        assert!(e.contains("not a movable joint"), "{e}");
        let built = arm_builder().joint_position_limits(limits("elbow"), "my_limits.toml").build();
        assert!(built.is_ok(), "{:?}", built.err());
    }

    #[test]
    fn variants_are_checked_like_the_file() {
        let p = arm_problem();
        assert_eq!(p.with_intervals(20).unwrap().dt(), 0.05);
        let e = p.with_intervals(0).unwrap_err().to_string();
        assert!(e.contains("[horizon] intervals must be >= 1"), "{e}");
        let moved = p.with_target("hand", [0.45, 0.2, 0.4]).unwrap();
        assert_eq!(moved.frames()[0].target, Vector3::new(0.45, 0.2, 0.4));
        let e = p.with_target("hand", [2.5, 0.23, 0.45]).unwrap_err().to_string();
        assert!(e.contains("`hand`") && e.contains("reaches at most"), "{e}");
        let e = p.with_target("forearm", [0.4, 0.2, 0.4]).unwrap_err().to_string();
        assert!(e.contains("`forearm`") && e.contains("no [[cost.frame]] term"), "{e}");
        let e = arm_builder().horizon(HorizonSection::new(-1.0, 50)).build().unwrap_err();
        assert!(e.to_string().contains("[horizon] duration must be > 0 s"), "{e}");
        let e = arm_builder().start_position("torso_roll", 0.9).build().unwrap_err();
        assert!(e.to_string().contains("`torso_roll` = 0.9 rad is outside its position"), "{e}");
        let bad = SqpSettings { max_iter: 0, tol_primal: -1.0, ..SqpSettings::default() };
        assert!(arm_builder().settings(bad).build().is_err());
    }
}
