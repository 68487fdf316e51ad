//! Loop closures and submechanisms.
//!
//! The entry point here is [`LoopDescription::from_file`], which reads either the robot makers'
//! `submechanisms.yml` (as shipped with RH5v2) or our own TOML format (see `models/*.loops.toml`),
//! chosen by the file extension, one reader per format (`loops_toml.rs`, `submechanisms_yml.rs`).
//! A description holds names only; [`crate::model::Model`] resolves them into
//! [`LoopConstraint`]s and [`Submechanism`]s.
//!
//! Convention (verified for RH5v2, see `../shared/models/rh5v2/NOTES.md`): the URDF spanning tree
//! is assembled at q = 0. A loop constraint holds the position of a point P (origin of
//! `point_frame` plus `point_offset`), expressed in the frame of `reference_frame`, equal to its
//! value at q = 0, along each listed axis (unit vectors in the reference frame):
//!
//! `phi_i(q) = a_i · (R_ref(q)ᵀ (p_P(q) − p_ref(q)) − r0)` (metres), with `r0` its q = 0 value.

mod loops_toml;
mod submechanisms_yml;

pub(crate) use loops_toml::parse as parse_toml;

use super::ModelError;
use nalgebra::Vector3;
use std::path::Path;

/// One loop constraint, by names, as read from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopSpec {
    /// Name, unique in the model (for RH5v2: the cut joint's name).
    pub name: String,
    /// The cut joint this loop replaces, when the file names one.
    pub cut_joint: Option<String>,
    /// Link whose origin (plus `point_offset`) is the constrained point.
    pub point_frame: String,
    /// Offset of the point in `point_frame` (m).
    pub point_offset: Vector3<f64>,
    /// Link in whose frame the point is held fixed.
    pub reference_frame: String,
    /// Constrained directions in the reference frame: (name, unit vector).
    pub axes: Vec<(String, Vector3<f64>)>,
}

/// One submechanism, by names, as read from a file.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SubmechanismSpec {
    /// Name (the makers' `contextual_name` for RH5v2, which is unique).
    pub name: String,
    /// Mechanism type as written in the file (`"R"`, `"RRPR"`, `"NUMERICAL"`, ...).
    pub kind: String,
    /// Movable spanning-tree joints of the submechanism.
    pub joints: Vec<String>,
    /// Every joint the file lists for the submechanism, fixed ones included (checked to exist).
    pub all_joints: Vec<String>,
    /// Actuated joints (motors, linear actuators).
    pub active: Vec<String>,
    /// Independent joints (the coordinates a user thinks in).
    pub independent: Vec<String>,
    /// Loop constraints.
    pub loops: Vec<LoopSpec>,
}

/// A robot's loop-closure description, by names.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LoopDescription {
    /// Where it was read from, for error messages.
    pub source: String,
    /// The submechanisms in file order.
    pub submechanisms: Vec<SubmechanismSpec>,
}

impl LoopDescription {
    /// Reads a loop description: `.yml`/`.yaml` as the makers' `submechanisms.yml`, `.toml` as our
    /// own format.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ModelError::Io { path: source.clone(), reason: e.to_string() })?;
        let description = match path.extension().and_then(|e| e.to_str()) {
            Some("yml") | Some("yaml") => submechanisms_yml::parse(&text, &source)?,
            Some("toml") => loops_toml::parse(&text, &source)?,
            other => {
                return Err(ModelError::LoopFile {
                    file: source,
                    reason: format!(
                        "unknown loop description format {:?}: expected a .yml \
                         (submechanisms.yml) or .toml file",
                        other.unwrap_or("")
                    ),
                })
            }
        };
        if description.submechanisms.is_empty() {
            return Err(ModelError::LoopFile {
                file: description.source,
                reason: "it defines no submechanism (empty or truncated file?); leave the loop \
                         file out for a robot without closed loops"
                    .into(),
            });
        }
        Ok(description)
    }

    /// Total number of loop constraints.
    pub fn num_loops(&self) -> usize {
        self.submechanisms.iter().map(|s| s.loops.len()).sum()
    }
}

/// A resolved loop constraint of a [`crate::model::Model`].
#[derive(Clone, Debug, PartialEq)]
pub struct LoopConstraint {
    /// Name, unique in the model.
    pub name: String,
    /// The cut joint it replaces, if named by the file.
    pub cut_joint: Option<String>,
    /// Index of the submechanism it belongs to.
    pub submechanism: usize,
    /// Frame index of the point's frame.
    pub point_frame: usize,
    /// Point offset in the point frame (m).
    pub point_offset: Vector3<f64>,
    /// Frame index of the reference frame.
    pub reference_frame: usize,
    /// Position of the point in the reference frame at the q = 0 assembly (m).
    pub reference_position: Vector3<f64>,
    /// Unit constraint directions in the reference frame.
    pub axes: Vec<Vector3<f64>>,
    /// Names of the axes; constraint row `i` is named `"{name}/{axis_names[i]}"`.
    pub axis_names: Vec<String>,
    /// First row of this loop in the stacked residual φ(q).
    pub row_offset: usize,
}

/// A resolved submechanism of a [`crate::model::Model`] (joint indices into the model).
#[derive(Clone, Debug, PartialEq)]
pub struct Submechanism {
    /// Name, unique in the model.
    pub name: String,
    /// Mechanism type as written in the file.
    pub kind: String,
    /// Movable joints of the submechanism (locked ones removed), in model order.
    pub joints: Vec<usize>,
    /// Actuated joints.
    pub active: Vec<usize>,
    /// Independent joints.
    pub independent: Vec<usize>,
    /// Indices of its loop constraints in [`crate::model::Model::loops`].
    pub loops: Vec<usize>,
}

/// Parses a constraint axis name `x`, `y`, `z`.
pub(crate) fn named_axis(name: &str) -> Option<Vector3<f64>> {
    match name {
        "x" => Some(Vector3::x()),
        "y" => Some(Vector3::y()),
        "z" => Some(Vector3::z()),
        _ => None,
    }
}
