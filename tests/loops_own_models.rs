//! Loop assembly of our own models against their closed forms (tests/common/closed_form.rs,
//! itself checked against an independent Pinocchio closure), to 1e-10; velocity maps against
//! finite differences of the assembly; inverse statics against the spanning-tree statics.

#[path = "common/closed_form.rs"]
mod closed_form;

use closed_form as cf;
use hybrid_trajopt::algorithms::{
    assemble, compute_actuation_map, compute_loop_jacobian, rnea, AssemblySettings,
};
use hybrid_trajopt::model::sample::SplitMix64;
use hybrid_trajopt::model::{Model, ModelOptions};
use nalgebra::{DMatrix, DVector};
use std::collections::BTreeMap;
use std::path::Path;

fn load(name: &str) -> Model {
    let urdf = format!("models/{name}.urdf");
    let loops = format!("models/{name}.loops.toml");
    Model::from_files(&urdf, Some(Path::new(&loops)), ModelOptions::default()).unwrap()
}

fn assemble_at(model: &Model, values: &[(&str, f64)]) -> DVector<f64> {
    let m: BTreeMap<String, f64> = values.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    let qi = model.independent_from_map(&m).unwrap();
    let mut data = model.create_data();
    let a = assemble(model, &mut data, &qi, None, &AssemblySettings::default()).unwrap();
    assert!(a.residual < 1e-12);
    a.q
}

#[test]
fn four_bar_rocker_and_coupler_angles_match_the_closed_form() {
    let model = load("four_bar");
    let (rocker, coupler) =
        (model.joint_index("rocker").unwrap(), model.joint_index("coupler").unwrap());
    for s in 0..=40 {
        // A full crank turn, one way: continuation from q = 0 tracks the branch.
        let crank = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * s as f64 / 40.0;
        let q = assemble_at(&model, &[("crank", crank)]);
        let want_r = cf::four_bar_rocker_angle(crank);
        let want_c = cf::four_bar_coupler_angle(crank);
        assert!(
            (q[rocker] - want_r).abs() < 1e-10,
            "crank {crank}: rocker {} vs {want_r}",
            q[rocker]
        );
        assert!(
            (q[coupler] - want_c).abs() < 1e-10,
            "crank {crank}: coupler {} vs {want_c}",
            q[coupler]
        );
    }
}

#[test]
fn rrpr_actuator_length_matches_the_closed_form() {
    for (name, len, lever, l0) in [
        (
            "rrpr_arm",
            cf::rrpr_arm_actuator_length as fn(f64) -> f64,
            cf::rrpr_arm_actuator_lever as fn(f64) -> f64,
            cf::RRPR_ARM.l0,
        ),
        (
            "hybrid_arm",
            cf::hybrid_arm_elbow_actuator_length,
            cf::hybrid_arm_elbow_actuator_lever,
            cf::HYBRID_ARM_ELBOW.l0,
        ),
    ] {
        let model = load(name);
        let act = model.joint_index("elbow_act").unwrap();
        let elbow = model.joint_index("elbow").unwrap();
        let k = model.independent_joints().iter().position(|&j| j == elbow).unwrap();
        let a = model.active_joints().iter().position(|&j| j == act).unwrap();
        let mut data = model.create_data();
        for s in 0..=36 {
            let th = -1.8 * s as f64 / 36.0;
            let q = assemble_at(&model, &[("elbow", th), ("shoulder_pitch", 0.3)]);
            let l = q[act] + l0;
            assert!((l - len(th)).abs() < 1e-10, "{name} elbow {th}: {l} vs {}", len(th));
            let map = compute_actuation_map(&model, &mut data, q.as_slice()).unwrap();
            assert!((map.g_act[(a, k)] - lever(th)).abs() < 1e-10, "{name}: lever arm at {th}");
        }
    }
}

/// q̇ = G q̇_I against central differences of the assembly (warm-started, same branch).
#[test]
fn velocity_map_matches_finite_differences_of_assembly() {
    let mut rng = SplitMix64::new(5);
    for name in ["four_bar", "rrpr_arm", "hybrid_arm"] {
        let model = load(name);
        let mut data = model.create_data();
        let ni = model.independent_joints().len();
        for _ in 0..5 {
            let qi: Vec<f64> = model
                .independent_joints()
                .iter()
                .map(|&j| {
                    let l = model.joints()[j].limits;
                    let (lo, hi) = (l.lower.max(-1.0), l.upper.min(1.0));
                    rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
                })
                .collect();
            let base =
                assemble(&model, &mut data, &qi, None, &AssemblySettings::default()).unwrap();
            let map = compute_actuation_map(&model, &mut data, base.q.as_slice()).unwrap();
            let h = 1e-6;
            let mut fd = DMatrix::zeros(model.nv(), ni);
            for k in 0..ni {
                let mut p = qi.clone();
                let mut m = qi.clone();
                p[k] += h;
                m[k] -= h;
                let s = AssemblySettings::default();
                let qp = assemble(&model, &mut data, &p, Some(base.q.as_slice()), &s).unwrap().q;
                let qm = assemble(&model, &mut data, &m, Some(base.q.as_slice()), &s).unwrap().q;
                fd.set_column(k, &((qp - qm) / (2.0 * h)));
            }
            let err = (&map.g - &fd).amax() / fd.amax().max(1.0);
            assert!(err < 1e-7, "{name}: velocity map vs FD {err:e}");
        }
    }
}

/// Inverse statics: the actuator efforts u = G_A⁻ᵀ τ_I that hold gravity (τ_I = Gᵀ g(q)) balance
/// the spanning-tree statics g(q) = Sᵀ u + J_cᵀ λ for some loop forces λ (virtual work), and the
/// actuator power equals the independent-joint power for velocities from finite differences.
#[test]
fn inverse_statics_balances_the_spanning_tree_statics() {
    let mut rng = SplitMix64::new(9);
    for name in ["four_bar", "rrpr_arm", "hybrid_arm"] {
        let model = load(name);
        let mut data = model.create_data();
        for _ in 0..5 {
            let qi: Vec<f64> = model
                .independent_joints()
                .iter()
                .map(|&j| {
                    let l = model.joints()[j].limits;
                    let (lo, hi) = (l.lower.max(-1.0), l.upper.min(1.0));
                    rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
                })
                .collect();
            let q = assemble(&model, &mut data, &qi, None, &AssemblySettings::default()).unwrap().q;
            let zero = vec![0.0; model.nv()];
            let g = rnea(&model, &mut data, q.as_slice(), &zero, &zero).unwrap().clone();
            let map = compute_actuation_map(&model, &mut data, q.as_slice()).unwrap();
            let tau_i = map.g.transpose() * &g;
            let u = map.actuator_efforts(&model, &tau_i).unwrap();
            let mut su = DVector::zeros(model.nv());
            for (a, &j) in model.active_joints().iter().enumerate() {
                su[j] = u[a];
            }
            compute_loop_jacobian(&model, &mut data, q.as_slice()).unwrap();
            let jt = data.loop_jacobian.transpose();
            let r = &g - &su;
            // Least-squares λ; the residual must vanish if u balances the closed-loop statics.
            let lambda = jt.clone().svd(true, true).solve(&r, 1e-12).unwrap();
            let res = (&r - &jt * &lambda).amax();
            assert!(res < 1e-9 * g.amax().max(1.0), "{name}: statics residual {res:e}");
            // Power: uᵀ q̇_A = τ_Iᵀ q̇_I with q̇_A from finite differences of the assembly.
            let vi: Vec<f64> = (0..qi.len()).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let h = 1e-6;
            let p: Vec<f64> = qi.iter().zip(&vi).map(|(a, b)| a + h * b).collect();
            let m: Vec<f64> = qi.iter().zip(&vi).map(|(a, b)| a - h * b).collect();
            let s = AssemblySettings::default();
            let qp = assemble(&model, &mut data, &p, Some(q.as_slice()), &s).unwrap().q;
            let qm = assemble(&model, &mut data, &m, Some(q.as_slice()), &s).unwrap().q;
            let qd = (qp - qm) / (2.0 * h);
            let p_act: f64 =
                model.active_joints().iter().enumerate().map(|(a, &j)| u[a] * qd[j]).sum();
            let p_ind: f64 = tau_i.iter().zip(&vi).map(|(t, v)| t * v).sum();
            assert!(
                (p_act - p_ind).abs() < 1e-6 * p_ind.abs().max(1.0),
                "{name}: power {p_act} vs {p_ind}"
            );
        }
    }
}
