//! Constrained forward dynamics of RH5v2 (head locked, 7.5 kg per hand; 55 joints, 30 loop rows)
//! against Pinocchio 4.1's `constraintDynamics` (proximal algorithm), from
//! `tests/data/ref/rh5v2_constrained.json` (written by `python_ref/gen_constrained_reference.py`;
//! CI regenerates it before the tests). States on the loop manifold, random actuator efforts,
//! every other case with a force on a hand frame. Tolerance 1e-8 relative (max entry error over
//! max(1, max |entry|)) on q̈ and on the generalized loop force J_cᵀ λ.

use hybrid_trajopt::algorithms::{constrained_forward_dynamics, forward_kinematics, loop_residual};
use hybrid_trajopt::model::{Model, ModelOptions, Payload};
use hybrid_trajopt::sim::add_frame_force;
use hybrid_trajopt::spatial::Force;
use nalgebra::{DVector, Vector3};
use serde_json::Value;
use std::collections::BTreeMap;

const TOL: f64 = 1e-8;

fn map(v: &Value) -> BTreeMap<String, f64> {
    v.as_object().unwrap().iter().map(|(k, x)| (k.clone(), x.as_f64().unwrap())).collect()
}

fn rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

#[test]
fn rh5v2_constrained_dynamics_matches_pinocchio() {
    let path = "tests/data/ref/rh5v2_constrained.json";
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let r: Value = serde_json::from_str(&text).unwrap();
    let g = &r["generator"];
    let urdf = g["urdf"].as_str().unwrap();
    let loops = std::path::PathBuf::from(g["loops"].as_str().unwrap());
    assert!(std::path::Path::new(urdf).exists(), "{urdf} is missing (needed by {path})");
    let options = ModelOptions {
        locked: map(&g["locked"]),
        payloads: serde_json::from_value::<Vec<Payload>>(g["payloads"].clone()).unwrap(),
        ..ModelOptions::default()
    };
    let model = Model::from_files(urdf, Some(&loops), options).unwrap();
    let names: Vec<String> = serde_json::from_value(r["joint_names"].clone()).unwrap();
    assert_eq!(names.len(), model.nv());
    assert_eq!(model.n_loop_rows(), r["loop_rows"].as_u64().unwrap() as usize);
    let mut data = model.create_data();
    let cases = r["cases"].as_array().unwrap();
    assert!(cases.len() >= 10);
    let (mut worst_a, mut worst_l, mut with_force) = (0.0f64, 0.0f64, 0);
    for (k, c) in cases.iter().enumerate() {
        let q = model.vector_from_map(&map(&c["q"]), f64::NAN).unwrap();
        let v = model.vector_from_map(&map(&c["v"]), f64::NAN).unwrap();
        let tau = model.vector_from_map(&map(&c["tau"]), f64::NAN).unwrap();
        assert!(q.iter().chain(v.iter()).chain(tau.iter()).all(|x| x.is_finite()));
        assert!(loop_residual(&model, &mut data, q.as_slice()).unwrap().amax() < 1e-11);
        let mut f_ext = vec![Force::zero(); model.nv()];
        let pushed = c.get("external_force").is_some();
        if let Some(f) = c.get("external_force") {
            let frame = model.frame_index(f["frame"].as_str().unwrap()).unwrap();
            let force: Vec<f64> = serde_json::from_value(f["force"].clone()).unwrap();
            forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
            add_frame_force(&model, &data, frame, &Vector3::from_column_slice(&force), &mut f_ext);
            with_force += 1;
        }
        let ddq = constrained_forward_dynamics(
            &model,
            &mut data,
            q.as_slice(),
            v.as_slice(),
            tau.as_slice(),
            pushed.then_some(f_ext.as_slice()),
        )
        .unwrap()
        .clone();
        let jt_lambda = data.loop_jacobian.tr_mul(&data.lambda_c);
        let ddq_ref = model.vector_from_map(&map(&c["ddq"]), f64::NAN).unwrap();
        let jtl_ref = model.vector_from_map(&map(&c["jt_lambda"]), f64::NAN).unwrap();
        let (ea, el) = (rel(&ddq, &ddq_ref), rel(&jt_lambda, &jtl_ref));
        assert!(ea < TOL && el < TOL, "case {k}: q̈ {ea:.2e}, J_cᵀλ {el:.2e}");
        worst_a = worst_a.max(ea);
        worst_l = worst_l.max(el);
    }
    assert!(with_force >= 5, "the reference must exercise external forces");
    println!("worst relative error: q̈ {worst_a:.2e}, J_cᵀλ {worst_l:.2e}");
}
