//! The states file of `sqp-solve dynamics`.

use super::IoError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// `{"gravity": [0, 0, -9.81], "cases": [{"q": {joint: value}, "v": {...}, "a": {...}}]}`.
/// Joints left out are 0; gravity defaults to the model's.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatesFile {
    /// Gravity in the base frame (m/s²).
    #[serde(default)]
    pub gravity: Option<[f64; 3]>,
    /// The states to evaluate.
    pub cases: Vec<StateCase>,
}

/// One state: joint positions, velocities and accelerations by joint name.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateCase {
    /// Positions (rad or m).
    #[serde(default)]
    pub q: BTreeMap<String, f64>,
    /// Velocities (rad/s or m/s).
    #[serde(default)]
    pub v: BTreeMap<String, f64>,
    /// Accelerations (rad/s² or m/s²).
    #[serde(default)]
    pub a: BTreeMap<String, f64>,
}

impl StatesFile {
    /// Reads a states file (JSON).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, IoError> {
        let path = path.as_ref();
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| IoError::File { path: p.clone(), reason: e.to_string() })?;
        serde_json::from_str(&text).map_err(|e| IoError::Format { path: p, reason: e.to_string() })
    }
}
