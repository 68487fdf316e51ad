//! `multipliers.json`: the NLP multipliers of a converged solve, to start an interior-point solve
//! of the same transcription near it (`sqp-solve solve --solver ipm --warm-multipliers FILE`).
//!
//! The entry point here is [`MultipliersFile`]: [`MultipliersFile::read`] checks a file and gives
//! the [`WarmDuals`]; `capacity` writes one beside each plan it keeps ([`MultipliersFile::new`]).
//! The vectors follow the transcription's variable and constraint order, so they only fit a
//! problem with the same model, variant, horizon and limits (the interior point checks their
//! lengths).

use super::IoError;
use crate::ipm::WarmDuals;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The contents of `multipliers.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MultipliersFile {
    /// The solver whose multipliers these are (`ipm` or `sqp`).
    pub solver: String,
    /// Mass of every payload of the solve (kg), for the reader's information.
    pub payload_mass_kg: Option<f64>,
    /// Constraint multipliers, one per NLP constraint row (Lagrangian `f + λᵀg + zᵀx`).
    pub lambda: Vec<f64>,
    /// Net bound multipliers, one per NLP variable (positive at the upper bound, negative at
    /// the lower).
    pub z: Vec<f64>,
    /// Units of the fields.
    pub units: BTreeMap<String, String>,
}

impl MultipliersFile {
    /// The file for `duals` of a `solver` solve at `payload_mass_kg`.
    pub fn new(solver: &str, payload_mass_kg: Option<f64>, duals: &WarmDuals) -> Self {
        let units = [
            ("payload_mass_kg", "kg"),
            ("lambda", "objective units per constraint unit"),
            ("z", "objective units per variable unit"),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
        Self {
            solver: solver.into(),
            payload_mass_kg,
            lambda: duals.lambda.clone(),
            z: duals.z.clone(),
            units,
        }
    }

    /// Reads `path`: a `multipliers.json` with finite entries.
    pub fn read(path: &Path) -> Result<WarmDuals, IoError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| IoError::File { path: name.clone(), reason: e.to_string() })?;
        let f: Self = serde_json::from_str(&text)
            .map_err(|e| IoError::Format { path: name.clone(), reason: e.to_string() })?;
        let bad = |field: &str, i: usize| IoError::Format {
            path: name.clone(),
            reason: format!("{field}[{i}] is not a finite number"),
        };
        if let Some(i) = f.lambda.iter().position(|x| !x.is_finite()) {
            return Err(bad("lambda", i));
        }
        if let Some(i) = f.z.iter().position(|x| !x.is_finite()) {
            return Err(bad("z", i));
        }
        Ok(WarmDuals { lambda: f.lambda, z: f.z })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_bad_files() {
        let dir = std::env::temp_dir().join(format!("multipliers_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let d = WarmDuals { lambda: vec![1.5, -2.0], z: vec![0.0, 3.0, -1e-9] };
        let path = dir.join("multipliers.json");
        let f = MultipliersFile::new("ipm", Some(7.5), &d);
        std::fs::write(&path, serde_json::to_vec(&f).unwrap()).unwrap();
        assert_eq!(MultipliersFile::read(&path).unwrap(), d);
        std::fs::write(&path, r#"{"solver": "ipm", "lambda": [1.0], "z": "x"}"#).unwrap();
        let e = MultipliersFile::read(&path).unwrap_err().to_string();
        assert!(e.contains("multipliers.json"), "{e}");
        let nan = serde_json::to_string(&f).unwrap().replace("3.0", "1e999");
        std::fs::write(&path, nan).unwrap();
        let e = MultipliersFile::read(&path).unwrap_err().to_string();
        assert!(e.contains("z[1]") || e.contains("number"), "{e}");
        let e = MultipliersFile::read(&dir.join("none.json")).unwrap_err().to_string();
        assert!(e.contains("none.json"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
