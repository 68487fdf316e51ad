//! Building a [`Model`] from a [`KinematicTree`]: merging fixed and locked joints, attaching
//! payloads, resolving loop closures and submechanisms.

use super::core::{Frame, Joint, JointKind, Model};
use super::loops::{LoopConstraint, LoopDescription, Submechanism, SubmechanismSpec};
use super::tree::{KinematicTree, TreeJointKind};
use super::{ModelError, Payload};
use crate::spatial::{Inertia, Se3};
use nalgebra::Vector3;
use std::collections::{BTreeMap, HashSet};

/// How to build a model from its files: joints to lock, payloads to attach, gravity.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelOptions {
    /// Joints fixed at the given values (rad or m): they become rigid and leave the model.
    /// Default: none.
    pub locked: BTreeMap<String, f64>,
    /// Payloads rigidly attached to frames. Default: none.
    pub payloads: Vec<Payload>,
    /// Gravity in the base frame (m/s²). Default `[0, 0, -9.81]`.
    pub gravity: [f64; 3],
    /// Keep the loop constraints of the description (default `true`); `false` builds a pure tree.
    pub keep_loops: bool,
}

impl Default for ModelOptions {
    fn default() -> Self {
        Self {
            locked: BTreeMap::new(),
            payloads: Vec::new(),
            gravity: [0.0, 0.0, -9.81],
            keep_loops: true,
        }
    }
}

impl Model {
    /// Builds a model from a raw tree, an optional loop description and options.
    pub fn build(
        tree: KinematicTree,
        description: Option<LoopDescription>,
        options: ModelOptions,
    ) -> Result<Model, ModelError> {
        check_locks(&tree, &options.locked)?;
        let Bodies { joints, frames, link_body } = Bodies::of(&tree, &options.locked);
        let inertias = body_inertias(&tree, &frames, &link_body, joints.len(), &options.payloads)?;
        let gravity = Vector3::from(options.gravity);
        if gravity.iter().any(|g| !g.is_finite()) {
            return Err(ModelError::NonFinite { what: "gravity".into() });
        }
        let mut model = Model {
            name: tree.name.clone(),
            gravity,
            joints,
            inertias,
            frames,
            loops: Vec::new(),
            submechanisms: Vec::new(),
            active: Vec::new(),
            independent: Vec::new(),
            constraint_names: Vec::new(),
            tree,
            description: None,
            options,
        };
        model.resolve_loops(description)?;
        Ok(model)
    }

    /// Resolves names of a loop description into loop constraints and submechanisms. Joints in no
    /// submechanism become serial submechanisms (active and independent).
    fn resolve_loops(&mut self, description: Option<LoopDescription>) -> Result<(), ModelError> {
        let zero = self.tree.zero_configuration_placements();
        let mut in_sub = vec![false; self.nv()];
        let mut loop_names = HashSet::new();
        if let Some(desc) = &description {
            let mut sub_names = HashSet::new();
            for spec in &desc.submechanisms {
                if !sub_names.insert(spec.name.clone()) {
                    return Err(ModelError::LoopFile {
                        file: desc.source.clone(),
                        reason: format!("submechanism `{}` is listed twice", spec.name),
                    });
                }
                let s = self.submechanisms.len();
                let sub =
                    self.resolve_submechanism(spec, s, &desc.source, &zero, &mut loop_names)?;
                for &j in &sub.joints {
                    if in_sub[j] {
                        return Err(ModelError::LoopFile {
                            file: desc.source.clone(),
                            reason: format!(
                                "joint `{}` belongs to two submechanisms (second: `{}`)",
                                self.joints[j].name, spec.name
                            ),
                        });
                    }
                    in_sub[j] = true;
                }
                self.submechanisms.push(sub);
            }
        }
        for (j, &listed) in in_sub.iter().enumerate() {
            if !listed {
                self.submechanisms.push(Submechanism {
                    name: self.joints[j].name.clone(),
                    kind: "R".into(),
                    joints: vec![j],
                    active: vec![j],
                    independent: vec![j],
                    loops: Vec::new(),
                });
            }
        }
        let mut active: Vec<usize> =
            self.submechanisms.iter().flat_map(|s| s.active.iter().copied()).collect();
        let mut independent: Vec<usize> =
            self.submechanisms.iter().flat_map(|s| s.independent.iter().copied()).collect();
        active.sort_unstable();
        active.dedup();
        independent.sort_unstable();
        independent.dedup();
        self.active = active;
        self.independent = independent;
        self.constraint_names = self
            .loops
            .iter()
            .flat_map(|l| l.axis_names.iter().map(move |a| format!("{}/{a}", l.name)))
            .collect();
        self.description = description;
        Ok(())
    }

    fn resolve_submechanism(
        &mut self,
        spec: &SubmechanismSpec,
        index: usize,
        source: &str,
        zero: &[Se3],
        loop_names: &mut HashSet<String>,
    ) -> Result<Submechanism, ModelError> {
        let unknown = |what: &str, name: &str| ModelError::LoopFile {
            file: source.into(),
            reason: format!(
                "submechanism `{}` names {what} `{name}`, which is not in the URDF `{}`",
                spec.name, self.tree.source
            ),
        };
        for name in &spec.all_joints {
            if self.tree.joint_index(name).is_none() {
                return Err(unknown("joint", name));
            }
        }
        // Movable joints by name; locked joints are dropped silently.
        let resolve = |names: &[String], what: &str| -> Result<Vec<usize>, ModelError> {
            let mut out = Vec::with_capacity(names.len());
            for name in names {
                match self.joints.iter().position(|j| &j.name == name) {
                    Some(i) => out.push(i),
                    None if self.options.locked.contains_key(name) => {}
                    None if self.tree.joint_index(name).is_some() => {
                        return Err(ModelError::LoopFile {
                            file: source.into(),
                            reason: format!(
                                "submechanism `{}` lists `{name}` as {what}, but it is a fixed \
                                 joint",
                                spec.name
                            ),
                        })
                    }
                    None => return Err(unknown(what, name)),
                }
            }
            out.sort_unstable();
            Ok(out)
        };
        let mut joints = resolve(&spec.joints, "a spanning-tree joint")?;
        let active = resolve(&spec.active, "an active joint")?;
        let independent = resolve(&spec.independent, "an independent joint")?;
        // Active and independent joints belong to the submechanism even if the file forgot them.
        joints.extend(active.iter().chain(&independent));
        joints.sort_unstable();
        joints.dedup();
        let mut loops = Vec::new();
        if self.options.keep_loops {
            for l in &spec.loops {
                if !loop_names.insert(l.name.clone()) {
                    return Err(ModelError::LoopFile {
                        file: source.into(),
                        reason: format!("loop `{}` is defined twice", l.name),
                    });
                }
                let frame = |name: &str| {
                    self.frames
                        .iter()
                        .position(|f| f.name == name)
                        .ok_or_else(|| unknown("link", name))
                };
                let point_frame = frame(&l.point_frame)?;
                let reference_frame = frame(&l.reference_frame)?;
                // Frames are in link order, so frame index = link index of the raw tree.
                let p = zero[point_frame].act_point(&l.point_offset);
                let reference_position = zero[reference_frame].act_inv_point(&p);
                let row_offset = self.loops.iter().map(|c| c.axes.len()).sum();
                loops.push(self.loops.len());
                self.loops.push(LoopConstraint {
                    name: l.name.clone(),
                    cut_joint: l.cut_joint.clone(),
                    submechanism: index,
                    point_frame,
                    point_offset: l.point_offset,
                    reference_frame,
                    reference_position,
                    axes: l.axes.iter().map(|a| a.1).collect(),
                    axis_names: l.axes.iter().map(|a| a.0.clone()).collect(),
                    row_offset,
                });
            }
        }
        Ok(Submechanism {
            name: spec.name.clone(),
            kind: spec.kind.clone(),
            joints,
            active,
            independent,
            loops,
        })
    }

    /// A copy of this model with more joints locked at the given values (rad or m), built from the
    /// same files. Locked joints leave every submechanism; loops stay.
    pub fn with_locked_joints(&self, locked: &BTreeMap<String, f64>) -> Result<Model, ModelError> {
        let mut options = self.options.clone();
        for (k, &v) in locked {
            options.locked.insert(k.clone(), v);
        }
        Model::build(self.tree.clone(), self.description.clone(), options)
    }

    /// The tree abstraction: a serial (tree) model with every non-independent joint locked at its
    /// reference value 0, and no loop closures. Payloads, gravity and other locks are kept; the
    /// independent joints keep their names, so tree and full solutions can be compared by name.
    pub fn tree_abstraction(&self) -> Result<Model, ModelError> {
        let mut options = self.options.clone();
        for j in self.dependent_joints() {
            options.locked.insert(self.joints[j].name.clone(), 0.0);
        }
        options.keep_loops = false;
        let mut tree = Model::build(self.tree.clone(), self.description.clone(), options)?;
        // Keep the full model's active/independent roles: in the tree, every joint is an
        // independent joint driven directly (u = τ).
        tree.active = (0..tree.nv()).collect();
        tree.independent = (0..tree.nv()).collect();
        for s in &mut tree.submechanisms {
            s.active = s.joints.clone();
            s.independent = s.joints.clone();
        }
        Ok(tree)
    }

    /// A copy of this model carrying exactly `payloads` (its own are dropped): the body inertias
    /// are rebuilt from the same files.
    pub fn with_payloads_replaced(&self, payloads: &[Payload]) -> Result<Model, ModelError> {
        let mut options = self.options.clone();
        options.payloads = payloads.to_vec();
        Model::build(self.tree.clone(), self.description.clone(), options)
    }

    /// A copy of this model with payloads added.
    pub fn with_payloads(&self, payloads: &[Payload]) -> Result<Model, ModelError> {
        let mut options = self.options.clone();
        options.payloads.extend_from_slice(payloads);
        Model::build(self.tree.clone(), self.description.clone(), options)
    }
}

/// Each locked joint (name → value, rad or m) must be a movable joint of the tree, with a
/// finite value.
fn check_locks(tree: &KinematicTree, locked: &BTreeMap<String, f64>) -> Result<(), ModelError> {
    for (name, &value) in locked {
        match tree.joint_index(name) {
            None => {
                return Err(ModelError::UnknownJoint {
                    name: name.clone(),
                    model: tree.name.clone(),
                    hint: " (asked to lock it)".into(),
                })
            }
            Some(j) if tree.joints[j].kind == TreeJointKind::Fixed => {
                return Err(ModelError::InvalidOption {
                    reason: format!("cannot lock joint `{name}`: it is a fixed joint"),
                })
            }
            Some(_) if !value.is_finite() => {
                return Err(ModelError::NonFinite { what: format!("locked value of `{name}`") })
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Where each link sits: the tree walked depth-first, movable unlocked joints become the
/// model's joints (bodies), fixed and locked ones are folded into placements.
struct Bodies {
    joints: Vec<Joint>,
    /// One frame per link.
    frames: Vec<Frame>,
    /// Per link: the joint of the body carrying it (`None`: the base) and its placement in
    /// that body's frame.
    link_body: Vec<(Option<usize>, Se3)>,
}

impl Bodies {
    fn of(tree: &KinematicTree, locked: &BTreeMap<String, f64>) -> Self {
        // Walk the tree depth-first; each link gets (body joint, placement in the body frame).
        let mut link_body: Vec<(Option<usize>, Se3)> =
            vec![(None, Se3::identity()); tree.links.len()];
        let mut joints: Vec<Joint> = Vec::new();
        for tj in tree.depth_first_joints() {
            let t = &tree.joints[tj];
            let (body, x_parent) = link_body[t.parent];
            let locked = locked.get(&t.name).copied();
            let movable = match (t.kind, locked) {
                (TreeJointKind::Fixed, _) | (_, Some(_)) => None,
                (TreeJointKind::Revolute { axis }, None) => Some((JointKind::Revolute, axis)),
                (TreeJointKind::Prismatic { axis }, None) => Some((JointKind::Prismatic, axis)),
            };
            match movable {
                Some((kind, axis)) => {
                    joints.push(Joint {
                        name: t.name.clone(),
                        kind,
                        axis,
                        parent: body,
                        placement: x_parent * t.origin,
                        limits: t.limits,
                        frame: t.child, // frames are created in link order below
                    });
                    link_body[t.child] = (Some(joints.len() - 1), Se3::identity());
                }
                None => {
                    let value = locked.unwrap_or(0.0);
                    let motion = match t.kind {
                        TreeJointKind::Fixed => Se3::identity(),
                        TreeJointKind::Revolute { axis } => Se3::from_axis_angle(&axis, value),
                        TreeJointKind::Prismatic { axis } => Se3::from_translation(axis * value),
                    };
                    link_body[t.child] = (body, x_parent * t.origin * motion);
                }
            }
        }
        let frames: Vec<Frame> = tree
            .links
            .iter()
            .zip(&link_body)
            .map(|(l, &(parent, placement))| Frame { name: l.name.clone(), parent, placement })
            .collect();
        Self { joints, frames, link_body }
    }
}

/// The spatial inertia of each of the `n_bodies` bodies: its links' and the payloads' (each at
/// its frame), in the body frame.
fn body_inertias(
    tree: &KinematicTree,
    frames: &[Frame],
    link_body: &[(Option<usize>, Se3)],
    n_bodies: usize,
    payloads: &[Payload],
) -> Result<Vec<Inertia>, ModelError> {
    // Body inertias: every link adds its inertia to the body carrying it.
    let mut inertias = vec![Inertia::zero(); n_bodies];
    for (l, &(body, x)) in tree.links.iter().zip(link_body) {
        if let Some(b) = body {
            inertias[b] += l.inertia.transformed(&x);
        }
    }
    for p in payloads {
        let f = frames.iter().position(|f| f.name == p.frame).ok_or_else(|| {
            ModelError::UnknownFrame { name: p.frame.clone(), model: tree.name.clone() }
        })?;
        let y = p.spatial_inertia()?;
        if let Some(b) = frames[f].parent {
            inertias[b] += y.transformed(&frames[f].placement);
        }
    }
    Ok(inertias)
}
