//! Payloads rigidly attached to a frame.

use super::ModelError;
use crate::spatial::Inertia;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// A payload rigidly attached to a named frame: a point mass, or a full rigid body when
/// `inertia` is given.
///
/// The centre of mass sits at `offset` (m) in the frame's coordinates; `inertia` is the rotational
/// inertia about that centre of mass in the frame's axes, as URDF's six numbers
/// `[ixx, ixy, ixz, iyy, iyz, izz]` (kg m²).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// Name of the frame (URDF link) it is attached to.
    pub frame: String,
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the frame (m). Default: the frame origin.
    #[serde(default)]
    pub offset: [f64; 3],
    /// Rotational inertia about the centre of mass `[ixx, ixy, ixz, iyy, iyz, izz]`; absent for a
    /// point mass.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<[f64; 6]>,
}

impl Payload {
    /// A point mass `mass` (kg) at `offset` (m) in `frame`.
    pub fn point_mass(frame: &str, mass: f64, offset: [f64; 3]) -> Self {
        Self { frame: frame.to_string(), mass, offset, inertia: None }
    }

    /// The payload's spatial inertia in its frame, after checking that it is physical.
    pub fn spatial_inertia(&self) -> Result<Inertia, ModelError> {
        let i = self.inertia.unwrap_or([0.0; 6]);
        let tensor = Matrix3::new(i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5]);
        let what = format!("payload on frame `{}`", self.frame);
        super::urdf::check_inertia(&what, self.mass, &tensor)?;
        if self.offset.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::InvalidInertia {
                what,
                reason: format!("offset {:?} is not finite", self.offset),
            });
        }
        Ok(Inertia::new(self.mass, Vector3::from(self.offset), tensor))
    }
}
