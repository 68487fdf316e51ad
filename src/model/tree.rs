//! The raw kinematic tree: links and joints as a URDF describes them, fixed joints included.
//!
//! The entry point here is [`KinematicTree`]. A [`crate::model::Model`] is built from a tree by
//! merging every fixed (or locked) joint into its parent body. Keeping the tree lets us rebuild
//! variants of a model (locked joints, payloads, the tree abstraction) without re-reading files.

use super::ModelError;
use crate::spatial::{Inertia, Se3};
use nalgebra::Vector3;

/// What a joint of the raw tree does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TreeJointKind {
    /// Rigid connection.
    Fixed,
    /// Rotation (rad) about a unit axis given in the joint frame.
    Revolute {
        /// Unit rotation axis in the joint (= child link) frame.
        axis: Vector3<f64>,
    },
    /// Translation (m) along a unit axis given in the joint frame.
    Prismatic {
        /// Unit translation axis in the joint (= child link) frame.
        axis: Vector3<f64>,
    },
}

/// Position, velocity and effort limits of a movable joint (SI units; `±inf` when absent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Maximum |velocity| (rad/s or m/s).
    pub velocity: f64,
    /// Maximum |effort| (N m or N).
    pub effort: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        Self {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity: f64::INFINITY,
            effort: f64::INFINITY,
        }
    }
}

/// A link of the raw tree.
#[derive(Clone, Debug)]
pub struct TreeLink {
    /// Link name (also the name of its frame in the model).
    pub name: String,
    /// Spatial inertia in the link frame.
    pub inertia: Inertia,
}

/// A joint of the raw tree.
#[derive(Clone, Debug)]
pub struct TreeJoint {
    /// Joint name.
    pub name: String,
    /// Joint type and axis.
    pub kind: TreeJointKind,
    /// Index of the parent link in [`KinematicTree::links`].
    pub parent: usize,
    /// Index of the child link in [`KinematicTree::links`].
    pub child: usize,
    /// Placement of the child link frame in the parent link frame at joint value 0.
    pub origin: Se3,
    /// Limits (ignored for fixed joints).
    pub limits: JointLimits,
}

/// A tree of links joined by joints, rooted at one link (the fixed base).
#[derive(Clone, Debug)]
pub struct KinematicTree {
    /// Robot name.
    pub name: String,
    /// Where the tree was read from (file path or a short description), for error messages.
    pub source: String,
    /// All links.
    pub links: Vec<TreeLink>,
    /// All joints, in the order they were declared.
    pub joints: Vec<TreeJoint>,
    /// Index of the root link.
    pub root: usize,
}

impl KinematicTree {
    /// Builds a tree from links and joints, checking that they form a tree: every joint names
    /// existing links, every link has at most one parent, exactly one link has none, and every link
    /// is reachable from it.
    pub fn new(
        name: String,
        source: String,
        links: Vec<TreeLink>,
        joints: Vec<TreeJoint>,
    ) -> Result<Self, ModelError> {
        let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
        for (j, joint) in joints.iter().enumerate() {
            if joint.parent >= links.len() || joint.child >= links.len() {
                return Err(ModelError::InvalidTree {
                    file: source.clone(),
                    reason: format!("joint `{}` refers to a link that does not exist", joint.name),
                });
            }
            if let Some(other) = parent_joint[joint.child] {
                return Err(ModelError::TwoParents {
                    file: source.clone(),
                    link: links[joint.child].name.clone(),
                    first: joints[other].name.clone(),
                    second: joint.name.clone(),
                });
            }
            parent_joint[joint.child] = Some(j);
        }
        let roots: Vec<usize> = (0..links.len()).filter(|&l| parent_joint[l].is_none()).collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => {
                return Err(ModelError::InvalidTree {
                    file: source,
                    reason: "no root link (every link has a parent: the joints form a cycle)"
                        .into(),
                })
            }
            many => {
                let names: Vec<&str> = many.iter().map(|&l| links[l].name.as_str()).collect();
                return Err(ModelError::InvalidTree {
                    file: source,
                    reason: format!(
                        "{} links have no parent joint ({}); a model has exactly one root link",
                        many.len(),
                        names.join(", ")
                    ),
                });
            }
        };
        let tree = Self { name, source, links, joints, root };
        // Every link must be reachable from the root (rules out cycles hanging off the tree).
        let order = tree.depth_first_joints();
        if order.len() != tree.joints.len() {
            return Err(ModelError::InvalidTree {
                file: tree.source.clone(),
                reason: "some joints are not reachable from the root link (cycle in the joints)"
                    .into(),
            });
        }
        Ok(tree)
    }

    /// Index of the link named `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Joint indices in depth-first order from the root, children in declaration order.
    pub fn depth_first_joints(&self) -> Vec<usize> {
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); self.links.len()];
        for (j, joint) in self.joints.iter().enumerate() {
            children[joint.parent].push(j);
        }
        let mut order = Vec::with_capacity(self.joints.len());
        let mut stack: Vec<usize> = children[self.root].iter().rev().copied().collect();
        let mut visited = vec![false; self.joints.len()];
        while let Some(j) = stack.pop() {
            if visited[j] {
                continue;
            }
            visited[j] = true;
            order.push(j);
            stack.extend(children[self.joints[j].child].iter().rev().copied());
        }
        order
    }

    /// Placement of every link in the root link frame with all joints at 0 (the reference
    /// configuration in which loop closures are assembled).
    pub fn zero_configuration_placements(&self) -> Vec<Se3> {
        let mut placements = vec![Se3::identity(); self.links.len()];
        for j in self.depth_first_joints() {
            let joint = &self.joints[j];
            placements[joint.child] = placements[joint.parent] * joint.origin;
        }
        placements
    }
}
