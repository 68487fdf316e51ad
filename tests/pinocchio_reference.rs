//! τ, M, ∂τ/∂q, ∂τ/∂v and frame placements against Pinocchio 4.1 reference values
//! (`tests/data/ref/*.json`, written by `python_ref/gen_reference.py`; CI regenerates them before
//! the tests). Tolerance: 1e-9 relative (max entry error over max(1, max |entry|)).
//! The RH5v2 files need `../shared/models/rh5v2`; the tests fail without it.

use hybrid_trajopt::algorithms::{
    compute_rnea_derivatives, forward_kinematics, update_frame_placements,
};
use hybrid_trajopt::model::{Model, ModelOptions, Payload};
use nalgebra::{DMatrix, DVector};
use serde_json::Value;
use std::collections::BTreeMap;

const TOL: f64 = 1e-9;

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

fn map(v: &Value) -> BTreeMap<String, f64> {
    v.as_object().unwrap().iter().map(|(k, x)| (k.clone(), x.as_f64().unwrap())).collect()
}

fn check(name: &str) {
    let path = format!("tests/data/ref/{name}.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let r: Value = serde_json::from_str(&text).unwrap();
    let g = &r["generator"];
    let urdf = g["urdf"].as_str().unwrap();
    assert!(std::path::Path::new(urdf).exists(), "{urdf} is missing (needed by {path})");
    let mut options = ModelOptions::default();
    if let Some(l) = g.get("locked") {
        options.locked = map(l);
    }
    if let Some(ps) = g.get("payloads") {
        options.payloads = serde_json::from_value::<Vec<Payload>>(ps.clone()).unwrap();
    }
    let gravity: Vec<f64> = serde_json::from_value(r["gravity"].clone()).unwrap();
    options.gravity = [gravity[0], gravity[1], gravity[2]];
    let model = Model::from_files(urdf, None, options).unwrap();
    let names: Vec<String> = serde_json::from_value(r["joint_names"].clone()).unwrap();
    assert_eq!(names.len(), model.nv(), "{name}: joint count");
    let idx: Vec<usize> = names.iter().map(|n| model.joint_index(n).unwrap()).collect();
    let n = model.nv();
    let mut data = model.create_data();
    let cases = r["cases"].as_array().unwrap();
    assert!(cases.len() >= 10, "{name}: at least 10 states");
    let mut worst = [0.0f64; 5];
    for c in cases {
        let q = model.vector_from_map(&map(&c["q"]), 0.0).unwrap();
        let v = model.vector_from_map(&map(&c["v"]), 0.0).unwrap();
        let a = model.vector_from_map(&map(&c["a"]), 0.0).unwrap();
        compute_rnea_derivatives(&model, &mut data, q.as_slice(), v.as_slice(), a.as_slice())
            .unwrap();
        let tau_ref = model.vector_from_map(&map(&c["tau"]), 0.0).unwrap();
        let to_model = |key: &str| {
            let rows: Vec<Vec<f64>> = serde_json::from_value(c[key].clone()).unwrap();
            let mut m = DMatrix::zeros(n, n);
            for (i, row) in rows.iter().enumerate() {
                for (k, x) in row.iter().enumerate() {
                    m[(idx[i], idx[k])] = *x;
                }
            }
            m
        };
        let col = |x: &DVector<f64>| DMatrix::from_column_slice(n, 1, x.as_slice());
        let errs = [
            rel(&col(&data.tau), &col(&tau_ref)),
            rel(&data.mass_matrix, &to_model("mass_matrix")),
            rel(&data.dtau_dq, &to_model("dtau_dq")),
            rel(&data.dtau_dv, &to_model("dtau_dv")),
        ];
        forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
        update_frame_placements(&model, &mut data);
        let mut frame_err = 0.0f64;
        for (fname, f) in c["frames"].as_object().unwrap() {
            let id = model.frame_index(fname).unwrap();
            let m = &data.o_mf[id];
            let t: Vec<f64> = serde_json::from_value(f["translation"].clone()).unwrap();
            let rot: Vec<Vec<f64>> = serde_json::from_value(f["rotation"].clone()).unwrap();
            for (i, row) in rot.iter().enumerate() {
                frame_err = frame_err.max((m.translation[i] - t[i]).abs());
                for (k, x) in row.iter().enumerate() {
                    frame_err = frame_err.max((m.rotation[(i, k)] - x).abs());
                }
            }
        }
        for (w, e) in worst.iter_mut().zip(errs.iter().chain([frame_err].iter())) {
            *w = w.max(*e);
        }
    }
    println!(
        "{name}: tau {:.1e}, M {:.1e}, dtau/dq {:.1e}, dtau/dv {:.1e}, frames {:.1e}",
        worst[0], worst[1], worst[2], worst[3], worst[4]
    );
    for (what, e) in
        ["tau", "mass matrix", "dtau/dq", "dtau/dv", "frame placements"].iter().zip(worst)
    {
        assert!(e < TOL, "{name}: {what} differs from Pinocchio by {e:.3e}");
    }
}

#[test]
fn four_bar_matches_pinocchio() {
    check("four_bar");
}

#[test]
fn rrpr_arm_matches_pinocchio() {
    check("rrpr_arm");
}

#[test]
fn hybrid_arm_matches_pinocchio() {
    check("hybrid_arm");
}

#[test]
fn rh5v2_matches_pinocchio() {
    check("rh5v2");
}

#[test]
fn rh5v2_with_locked_head_and_payloads_matches_pinocchio() {
    check("rh5v2_payload");
}
