//! The lift problem, resolved against its model: start state, cost terms and bounds.
//!
//! The entry point here is [`LiftProblem::from_file`]: it loads the model of the problem file
//! (full closed-loop model or its tree abstraction), assembles the start, and turns the cost and
//! limit sections into per-joint numbers.

use crate::algorithms::{assemble, compute_actuation_map, AssemblySettings};
use crate::io::problem_file::{glob_match, ProblemFile, VariantKind};
use crate::model::{
    check_joint_position_limits, read_joint_position_limits, ActuatorLimits, JointKind, LimitsFile,
    Model, ModelError, ModelOptions, TreeLimitSet,
};
use crate::Error;
use nalgebra::{DVector, Vector3};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Options that override or complete a problem file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProblemOptions {
    /// Solve this variant instead of the file's.
    pub variant: Option<VariantKind>,
    /// Use this tree limit set instead of the file's.
    pub tree_limits: Option<TreeLimitSet>,
    /// Directory that `${RH5V2_DIR}` stands for.
    pub model_dir: Option<PathBuf>,
    /// Override the number of intervals (same duration).
    pub intervals: Option<usize>,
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
    pub payloads: Vec<crate::model::Payload>,
    /// Gravity (m/s²).
    pub gravity: [f64; 3],
    /// Absolute path of the problem file (absent for a file without a path, e.g. parsed from a
    /// string), so that `sqp-solve view` can rebuild the problem of an output directory.
    pub problem_file: Option<String>,
    /// The `--model-dir` the problem was resolved with (absolute), if one was given.
    pub model_dir: Option<String>,
}

/// A lift problem resolved against its model.
#[derive(Clone, Debug)]
pub struct LiftProblem {
    /// Problem name.
    pub name: String,
    /// Full model or tree abstraction.
    pub variant: VariantKind,
    /// Tree limit set (tree variant).
    pub tree_limits: TreeLimitSet,
    /// The model the problem is solved on.
    pub model: Model,
    /// The full closed-loop model (equal to `model` for the full variant), for mapping tree
    /// solutions into actuator space.
    pub full_model: Model,
    /// Actuator limits resolved against the full model, if the file gives them.
    pub actuator_limits: Option<ActuatorLimits>,
    /// Number of intervals N.
    pub intervals: usize,
    /// Interval length (s).
    pub dt: f64,
    /// Start configuration (nq), assembled.
    pub q0: DVector<f64>,
    /// Start velocity (nv).
    pub v0: DVector<f64>,
    /// Frame tracking terms.
    pub frames: Vec<FrameTarget>,
    /// Control weight (running).
    pub control_weight: f64,
    /// Control residual scale per actuator ([`Model::active_joints`] order).
    pub control_scale: Vec<f64>,
    /// Posture running and terminal weights.
    pub posture_weights: (f64, f64),
    /// Posture reference per independent joint.
    pub posture_reference: Vec<f64>,
    /// Posture weight factor per independent joint.
    pub posture_factor: Vec<f64>,
    /// Velocity running and terminal weights.
    pub velocity_weights: (f64, f64),
    /// Simple bounds.
    pub bounds: Bounds,
    /// How the model was built.
    pub source: ModelSource,
    /// The problem file's `[solver]` table, if any.
    pub solver: Option<toml::Table>,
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

fn io_err(file: &ProblemFile, reason: String) -> Error {
    crate::io::IoError::Format { path: file.path.display().to_string(), reason }.into()
}

fn abs(p: &Path) -> String {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf()).display().to_string()
}

impl LiftProblem {
    /// Resolves a problem file.
    pub fn from_file(file: &ProblemFile, options: &ProblemOptions) -> Result<Self, Error> {
        let md = options.model_dir.as_deref();
        let urdf = file.resolve_path(&file.model.urdf, md)?;
        let loops = file.model.loops.as_ref().map(|l| file.resolve_path(l, md)).transpose()?;
        let tree = crate::model::urdf::load_tree(&urdf)?;
        let mut locked = file.model.locked.clone();
        for pattern in &file.model.lock {
            let hits: Vec<&str> = tree
                .joints
                .iter()
                .filter(|j| j.kind != crate::model::tree::TreeJointKind::Fixed)
                .map(|j| j.name.as_str())
                .filter(|n| glob_match(pattern, n))
                .collect();
            if hits.is_empty() {
                return Err(io_err(
                    file,
                    format!("[model] lock: `{pattern}` matches no movable joint"),
                ));
            }
            for h in hits {
                locked.entry(h.to_string()).or_insert(0.0);
            }
        }
        let description =
            loops.as_ref().map(crate::model::LoopDescription::from_file).transpose()?;
        let model_options = ModelOptions {
            locked,
            payloads: file.model.payloads.clone(),
            gravity: file.model.gravity,
            keep_loops: true,
        };
        let full = Model::build(tree, description, model_options)?;
        let limits_path =
            file.model.limits.as_ref().map(|l| file.resolve_path(l, md)).transpose()?;
        let actuator_limits = match &limits_path {
            Some(p) => Some(LimitsFile::from_file(p)?.resolve(&full, &p.display().to_string())?),
            None => None,
        };
        let position_limits = match &file.model.joint_position_limits {
            Some(l) => {
                let path = file.resolve_path(l, md)?;
                let limits = read_joint_position_limits(&path)?;
                check_joint_position_limits(&limits, &full, &path.display().to_string())?;
                Some(limits)
            }
            None => None,
        };
        let variant = options.variant.unwrap_or(file.variant.kind);
        let tree_limits = options.tree_limits.unwrap_or(file.variant.tree_limits);
        let model = match variant {
            VariantKind::Full => full.clone(),
            VariantKind::Tree => full.tree_abstraction()?,
        };
        let intervals = options.intervals.unwrap_or(file.horizon.intervals);
        if intervals == 0 {
            return Err(io_err(file, "intervals must be >= 1".into()));
        }
        let dt = file.horizon.duration / intervals as f64;

        // Start state.
        let qi = full.independent_from_map(&file.start.independent)?;
        crate::algorithms::check_within_limits(&full, &qi, "[start] independent")?;
        let vi = full.independent_from_map(&file.start.velocity)?;
        let (q0, v0) = match variant {
            VariantKind::Full => {
                let mut data = full.create_data();
                let a = assemble(&full, &mut data, &qi, None, &AssemblySettings::default())?;
                let map = compute_actuation_map(&full, &mut data, a.q.as_slice())?;
                let v0 = &map.g * DVector::from_column_slice(&vi);
                (a.q, v0)
            }
            VariantKind::Tree => {
                let names = |x: &[f64]| -> BTreeMap<String, f64> {
                    full.independent_joints()
                        .iter()
                        .zip(x)
                        .map(|(&j, &v)| (full.joints()[j].name.clone(), v))
                        .collect()
                };
                (model.vector_from_map(&names(&qi), 0.0)?, model.vector_from_map(&names(&vi), 0.0)?)
            }
        };

        // Costs.
        let mut frames = Vec::new();
        for f in &file.cost.frame {
            let frame = model.frame_index(&f.frame)?;
            if f.terminal > 0.0 {
                check_reach(file, &model, frame, &f.frame, Vector3::from(f.target))?;
            }
            frames.push(FrameTarget {
                frame,
                name: f.frame.clone(),
                target: Vector3::from(f.target),
                running: f.running,
                terminal: f.terminal,
            });
        }
        let ctl = &file.cost.control;
        let mut control_scale = Vec::new();
        for &j in model.active_joints() {
            let joint = &model.joints()[j];
            let default = match (variant, joint.kind) {
                (VariantKind::Tree, _) => ctl.tree_scale,
                (VariantKind::Full, JointKind::Prismatic) => ctl.linear_scale,
                (VariantKind::Full, JointKind::Revolute) => ctl.motor_scale,
            };
            control_scale.push(
                pattern_value(&ctl.scales, &joint.name, "[cost.control] scales")?
                    .unwrap_or(default),
            );
        }
        check_patterns(file, &ctl.scales, &model, model.active_joints(), "[cost.control] scales")?;
        let ind = model.independent_joints();
        let posture = &file.cost.posture;
        check_patterns(file, &posture.factors, &model, ind, "[cost.posture] factors")?;
        let mut posture_factor = Vec::with_capacity(ind.len());
        for &j in ind {
            let name = &model.joints()[j].name;
            posture_factor.push(
                pattern_value(&posture.factors, name, "[cost.posture] factors")?.unwrap_or(1.0),
            );
        }
        let posture_reference = ind.iter().map(|&j| q0[j]).collect();

        let bounds = make_bounds(
            file,
            variant,
            tree_limits,
            &model,
            &full,
            actuator_limits.as_ref(),
            position_limits.as_ref(),
        )?;
        // The start must respect the bounds it will be held to (it is fixed: the NLP cannot move it).
        let violations = outside(&model, &q0, &bounds.q_lower, &bounds.q_upper);
        if !violations.is_empty() {
            return Err(io_err(
                file,
                format!(
                    "the start configuration violates position limits (actuator strokes or joint \
                     limits): {}",
                    violations.join("; ")
                ),
            ));
        }
        let violations = outside(&model, &v0, &bounds.v_lower, &bounds.v_upper);
        if !violations.is_empty() {
            return Err(io_err(
                file,
                format!(
                    "the start velocity violates speed limits (actuator or joint speeds, \
                     mapped from [start] velocity): {}",
                    violations.join("; ")
                ),
            ));
        }
        let locked_joints = model.options().locked.clone();
        let source = ModelSource {
            urdf: abs(&urdf),
            loops: match variant {
                VariantKind::Full => loops.as_deref().map(abs),
                VariantKind::Tree => None,
            },
            locked_joints,
            payloads: file.model.payloads.clone(),
            gravity: file.model.gravity,
            problem_file: (!file.path.as_os_str().is_empty()).then(|| abs(&file.path)),
            model_dir: md.map(abs),
        };
        Ok(LiftProblem {
            name: file.name.clone(),
            variant,
            tree_limits,
            model,
            full_model: full,
            actuator_limits,
            intervals,
            dt,
            q0,
            v0,
            frames,
            control_weight: ctl.weight,
            control_scale,
            posture_weights: (posture.running, posture.terminal),
            posture_reference,
            posture_factor,
            velocity_weights: (file.cost.velocity.running, file.cost.velocity.terminal),
            bounds,
            source,
            solver: file.solver.clone(),
        })
    }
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

/// Every key of a pattern map must match one of `joints`.
/// Rejects a terminal target that no configuration can reach: farther from the origin of the
/// frame's first movable ancestor (fixed in the base) than the sum of the link offsets along the
/// chain plus the prismatic joints' largest travel. The bound is conservative (it ignores joint
/// limits of revolute joints), so a target it accepts may still be out of reach.
fn check_reach(
    file: &ProblemFile,
    model: &Model,
    frame: usize,
    name: &str,
    target: Vector3<f64>,
) -> Result<(), Error> {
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
        return Err(io_err(
            file,
            format!(
                "[[cost.frame]] `{name}`: target [{:.4}, {:.4}, {:.4}] m is {dist:.3} m from the \
                 chain's first joint `{}`, but the chain reaches at most {reach:.3} m",
                target.x, target.y, target.z, joints[root].name
            ),
        ));
    }
    Ok(())
}

fn check_patterns(
    file: &ProblemFile,
    map: &BTreeMap<String, f64>,
    model: &Model,
    joints: &[usize],
    what: &str,
) -> Result<(), Error> {
    for (p, v) in map {
        if !v.is_finite() || *v < 0.0 {
            return Err(io_err(file, format!("{what}: `{p}` = {v} must be a finite number >= 0")));
        }
        if !joints.iter().any(|&j| glob_match(p, &model.joints()[j].name)) {
            let names: Vec<&str> =
                joints.iter().map(|&j| model.joints()[j].name.as_str()).collect();
            return Err(io_err(
                file,
                format!(
                    "{what}: `{p}` matches none of the joints it applies to ({})",
                    names.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

fn make_bounds(
    file: &ProblemFile,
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
    let sec = &file.limits;
    let position_range = |name: &str, j: usize| -> [f64; 2] {
        match positions.and_then(|p| p.get(name)) {
            Some(r) => *r,
            None => [model.joints()[j].limits.lower, model.joints()[j].limits.upper],
        }
    };
    match variant {
        VariantKind::Full => {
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
                Some(l) if full.loops().iter().count() > 0 => {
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
                            let tl = crate::model::TreeJointLimit {
                                joint: fj,
                                range: None,
                                torque: t,
                                speed: s,
                            };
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
