//! The IPOPT reference results written by `python_ref/hs_ipopt.py`.

#![allow(dead_code)]

use serde::Deserialize;
use std::collections::BTreeMap;

/// IPOPT's result for one problem.
#[derive(Debug, Clone, Deserialize)]
pub struct IpoptResult {
    pub class: String,
    pub n: usize,
    pub m: usize,
    pub x0: Vec<f64>,
    pub f0: f64,
    pub g0: Vec<f64>,
    pub status: String,
    pub success: bool,
    pub objective: f64,
    pub x: Vec<f64>,
    pub lam_g: Vec<f64>,
    pub iterations: usize,
}

/// The whole reference file.
#[derive(Debug, Clone, Deserialize)]
pub struct Reference {
    pub casadi_version: String,
    pub ipopt_version: String,
    pub problems: BTreeMap<String, IpoptResult>,
}

/// Reads `tests/data/hs_ipopt.json`.
pub fn load() -> Reference {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/hs_ipopt.json");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}
