//! Robot models: the immutable [`Model`] and its workspace [`Data`].
//!
//! The entry point here is [`Model::from_files`] (URDF + optional loop description), then
//! [`Model::create_data`]. Variants of a model are built from the same files with
//! [`Model::with_locked_joints`] and [`Model::with_payloads`], or from [`ModelOptions`].
//!
//! - [`urdf`]: the URDF reader and its limitations.
//! - [`loops`]: loop-closure descriptions (the makers' `submechanisms.yml` or our TOML) and the
//!   convention that turns them into constraints.
//! - [`tree`]: the raw kinematic tree, fixed joints included.

mod build;
mod core;
mod data;
pub mod limits;
pub mod loops;
mod names;
mod payload;
pub mod sample;
pub mod tree;
pub mod urdf;

pub use build::ModelOptions;
pub use core::{Frame, Joint, JointKind, Model};
pub use data::{Data, SubtreeTerms};
pub use limits::{
    check_joint_position_limits, read_joint_position_limits, ActuatorLimit, ActuatorLimits,
    LimitsFile, TreeJointLimit, TreeLimitSet,
};
pub use loops::{LoopConstraint, LoopDescription, Submechanism};
pub use names::glob_match;
pub use payload::Payload;
pub use tree::{JointLimits, KinematicTree};

use thiserror::Error;

/// `x` as written by `{}`, or in scientific notation when very large or small (`1e308`, not 309
/// digits): for numbers quoted in error messages.
pub fn short_number(x: f64) -> String {
    let a = x.abs();
    if a >= 1e6 || (a > 0.0 && a < 1e-4) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Errors while loading or building a model, or naming its parts.
#[derive(Debug, Error)]
pub enum ModelError {
    /// A file could not be read.
    #[error("cannot read `{path}`: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The URDF is not well-formed or not consistent.
    #[error("invalid URDF `{file}`: {reason}")]
    Urdf {
        /// The URDF file.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// The URDF uses a feature we do not support.
    #[error("unsupported URDF feature in `{file}`: {reason}")]
    Unsupported {
        /// The URDF file.
        file: String,
        /// What is not supported.
        reason: String,
    },
    /// A link has two parent joints.
    #[error("invalid URDF `{file}`: link `{link}` has two parents (joints `{first}` and `{second}`); a URDF must be a tree (use a loop description for closed loops)")]
    TwoParents {
        /// The URDF file.
        file: String,
        /// The link.
        link: String,
        /// First joint naming it as child.
        first: String,
        /// Second joint naming it as child.
        second: String,
    },
    /// The joints do not form a tree.
    #[error("invalid kinematic tree `{file}`: {reason}")]
    InvalidTree {
        /// The URDF file.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// A mass or inertia tensor is not physical.
    #[error("invalid inertia of {what}: {reason}")]
    InvalidInertia {
        /// The link or payload.
        what: String,
        /// What is wrong.
        reason: String,
    },
    /// The loop description is malformed or inconsistent with the URDF.
    #[error("invalid loop description `{file}`: {reason}")]
    LoopFile {
        /// The loop file.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// A joint name that is not a movable joint of the model.
    #[error("unknown joint `{name}` in model `{model}`{hint}")]
    UnknownJoint {
        /// The name given.
        name: String,
        /// The model.
        model: String,
        /// More context.
        hint: String,
    },
    /// A joint given as independent that is not.
    #[error("joint `{name}` is not an independent joint; independent joints: {independent}")]
    NotIndependent {
        /// The name given.
        name: String,
        /// The model's independent joints.
        independent: String,
    },
    /// A frame (link) name that the model does not have.
    #[error("unknown frame `{name}` in model `{model}` (frames are URDF link names)")]
    UnknownFrame {
        /// The name given.
        name: String,
        /// The model.
        model: String,
    },
    /// The limits file is malformed or inconsistent with the model.
    #[error("invalid limits file `{file}`: {reason}")]
    LimitsFile {
        /// The limits file.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// An option makes no sense for this model.
    #[error("invalid model option: {reason}")]
    InvalidOption {
        /// What is wrong.
        reason: String,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which value.
        what: String,
    },
    /// A joint value outside the joint's position limits.
    #[error(
        "{what}: `{joint}` = {} {unit} is outside its position limits [{lower}, {upper}] {unit} \
         (URDF){hint}",
        short_number(*.value)
    )]
    OutsideLimits {
        /// Where the value comes from.
        what: String,
        /// The joint.
        joint: String,
        /// The value given.
        value: f64,
        /// Lower position limit.
        lower: f64,
        /// Upper position limit.
        upper: f64,
        /// `rad` or `m`.
        unit: &'static str,
        /// More context (e.g. "in degrees?").
        hint: String,
    },
}
