//! RH5v2 loop assembly against the verified actuator-length table of
//! `../shared/models/rh5v2/NOTES.md` (these tests need the shared model and fail without it).

use hybrid_trajopt::algorithms::{assemble, AssemblySettings};
use hybrid_trajopt::model::{Model, ModelOptions};
use std::collections::BTreeMap;
use std::path::Path;

fn rh5() -> Model {
    let dir = Path::new("../shared/models/rh5v2");
    assert!(dir.exists(), "../shared/models/rh5v2 is missing: these tests need the RH5v2 model");
    Model::from_files(
        dir.join("RH5v2.urdf"),
        Some(&dir.join("submechanisms.yml")),
        ModelOptions::default(),
    )
    .unwrap()
}

/// Actuator length = prismatic joint value + URDF origin offset (NOTES.md).
fn offset(name: &str) -> f64 {
    if name.contains("ElbowAct") {
        0.29542
    } else if name.starts_with("BodyAct") {
        0.23999
    } else {
        0.13346
    }
}

/// (independent joint, value, [(actuator, length mm)]).
type TableRow = (&'static str, f64, &'static [(&'static str, f64)]);

#[test]
#[allow(clippy::approx_constant)] // 0.5236 is the NOTES.md value, not π/6
fn actuator_lengths_match_the_notes_table() {
    let model = rh5();
    let mut data = model.create_data();
    // (independent joint, value, [(actuator, length mm)]) from NOTES.md.
    let table: &[TableRow] = &[
        ("ALElbow", 0.0, &[("ALElbowAct", 295.42)]),
        ("ALElbow", -1.0, &[("ALElbowAct", 244.28)]),
        ("ALElbow", -1.8, &[("ALElbowAct", 178.00)]),
        ("ALElbow", -1.8326, &[("ALElbowAct", 175.27)]),
        ("BodyPitch", 0.5236, &[("BodyActL", 282.80), ("BodyActR", 282.80)]),
        ("BodyPitch", -0.349, &[("BodyActL", 208.19), ("BodyActR", 208.19)]),
        ("BodyRoll", 0.445, &[("BodyActL", 267.12), ("BodyActR", 206.29)]),
        ("ALWristPitch", 0.741, &[("ALWristActL", 113.18), ("ALWristActR", 113.18)]),
        ("ALWristYaw", 0.593, &[("ALWristActL", 118.16), ("ALWristActR", 148.99)]),
    ];
    for (joint, value, expected) in table {
        let mut m = BTreeMap::new();
        m.insert(joint.to_string(), *value);
        let qi = model.independent_from_map(&m).unwrap();
        let a = assemble(&model, &mut data, &qi, None, &AssemblySettings::default()).unwrap();
        assert!(a.residual < 1e-12, "{joint}: residual {}", a.residual);
        for (act, mm) in *expected {
            let q = a.q[model.joint_index(act).unwrap()];
            let length = (q + offset(act)) * 1000.0;
            // The table is given to 0.01 mm; the acceptance tolerance is 0.05 mm.
            assert!((length - mm).abs() < 0.05, "{joint} = {value}: {act} {length:.3} vs {mm}");
        }
    }
}

#[test]
fn a_name_that_is_not_independent_is_rejected() {
    let model = rh5();
    let mut m = BTreeMap::new();
    m.insert("ALElbowAct".to_string(), 0.0);
    let e = model.independent_from_map(&m).unwrap_err().to_string();
    assert!(e.contains("`ALElbowAct`") && e.contains("not an independent joint"), "{e}");
}

fn rh5_head_locked() -> Model {
    let locked: BTreeMap<String, f64> =
        ["HeadActC", "HeadActL", "HeadActR", "HeadPitch", "HeadRoll", "HeadYaw"]
            .iter()
            .map(|s| (s.to_string(), 0.0))
            .collect();
    rh5().with_locked_joints(&locked).unwrap()
}

/// Over the URDF range of every independent joint of a closed-loop submechanism, continuation
/// from q = 0 assembles every point, tracking the sweep point by point gives the same
/// configuration as a fresh continuation, and consecutive points differ by no more than the local
/// velocity map allows (|Δq| <= 2 max|G_k| Δθ): no jump to another assembly branch.
#[test]
fn continuation_stays_on_one_branch_over_the_urdf_ranges() {
    use hybrid_trajopt::algorithms::compute_actuation_map;
    let model = rh5();
    let mut data = model.create_data();
    let settings = AssemblySettings::default();
    for name in [
        "BodyPitch",
        "BodyRoll",
        "ALElbow",
        "ARElbow",
        "ALWristPitch",
        "ALWristYaw",
        "ARWristPitch",
        "ARWristYaw",
    ] {
        let j = model.joint_index(name).unwrap();
        let k = model.independent_joints().iter().position(|&i| i == j).unwrap();
        let lim = model.joints()[j].limits;
        for end in [lim.lower, lim.upper] {
            let n = 40;
            let step = (end / n as f64).abs();
            let mut prev: Option<(Vec<f64>, f64)> = None;
            for s in 0..=n {
                let mut qi = vec![0.0; model.independent_joints().len()];
                qi[k] = end * s as f64 / n as f64;
                let warm = prev.as_ref().map(|p| p.0.as_slice());
                let tracked = assemble(&model, &mut data, &qi, warm, &settings).unwrap();
                let fresh = assemble(&model, &mut data, &qi, None, &settings).unwrap();
                let d = (&fresh.q - &tracked.q).amax();
                assert!(d < 1e-8, "{name} = {}: tracked and fresh differ by {d:e}", qi[k]);
                let map = compute_actuation_map(&model, &mut data, tracked.q.as_slice()).unwrap();
                let speed = map.g.column(k).amax();
                if let Some((w, prev_speed)) = &prev {
                    let jump = w
                        .iter()
                        .zip(tracked.q.iter())
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                    let bound = 2.0 * speed.max(*prev_speed) * step + 1e-9;
                    assert!(jump <= bound, "{name} = {}: jump {jump} > {bound}", qi[k]);
                }
                prev = Some((tracked.q.as_slice().to_vec(), speed));
            }
        }
    }
}

/// Where the wrist cannot be assembled (a URDF box corner beyond its workspace), the error names
/// the submechanism, the residual reached and the joint values.
#[test]
fn an_unreachable_wrist_corner_is_reported_naming_the_mechanism() {
    let model = rh5();
    let mut data = model.create_data();
    let mut m = BTreeMap::new();
    m.insert("ALWristPitch".to_string(), 1.37);
    m.insert("ALWristYaw".to_string(), -1.35);
    let qi = model.independent_from_map(&m).unwrap();
    let e = assemble(&model, &mut data, &qi, None, &AssemblySettings::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("left_wrist_joint")
            && e.contains("residual")
            && e.contains("ALWristPitch = 1.37"),
        "{e}"
    );
}

/// The RH5v2 elbow is planar: the rod end P rotates rigidly with the forearm about the elbow axis,
/// so the actuator length is |E + R(θ)(P0 − E) − C| from the q = 0 geometry (C the actuator base
/// pivot). The assembly reproduces it and its derivative (the lever arm), and the sweep figures.
#[test]
fn elbow_lever_arm_matches_the_planar_closed_form_and_the_figures() {
    use hybrid_trajopt::algorithms::{
        compute_actuation_map, forward_kinematics, update_frame_placements,
    };
    use hybrid_trajopt::spatial::axis_angle;
    let model = rh5();
    let mut data = model.create_data();
    let zero = vec![0.0; model.nv()];
    forward_kinematics(&model, &mut data, &zero).unwrap();
    update_frame_placements(&model, &mut data);
    let elbow = model.joint_index("ALElbow").unwrap();
    let b11 = model.joint_index("ALElbowB11").unwrap();
    let act = model.joint_index("ALElbowAct").unwrap();
    let e = data.o_mi[elbow].translation;
    let axis = data.o_mi[elbow].rotation * model.joints()[elbow].axis;
    let c = data.o_mi[b11].translation;
    let p0 = data.o_mi[act].translation;
    let closed = |th: f64| {
        let r = axis_angle(&axis, th) * (p0 - e);
        let d = e + r - c;
        (d.norm(), d.dot(&axis.cross(&r)) / d.norm())
    };
    let k = model.independent_joints().iter().position(|&i| i == elbow).unwrap();
    let a = model.active_joints().iter().position(|&i| i == act).unwrap();
    let (mut lmin, mut lmax) = (f64::INFINITY, 0.0f64);
    for s in 0..=180 {
        let th = -1.8 * s as f64 / 180.0;
        let mut qi = vec![0.0; model.independent_joints().len()];
        qi[k] = th;
        let asm = assemble(&model, &mut data, &qi, None, &AssemblySettings::default()).unwrap();
        let map = compute_actuation_map(&model, &mut data, asm.q.as_slice()).unwrap();
        let (len, lever) = closed(th);
        assert!((asm.q[act] + 0.29542 - len).abs() < 1e-10, "length at {th}");
        assert!((map.g_act[(a, k)] - lever).abs() < 1e-10, "lever arm at {th}");
        lmin = lmin.min(lever.abs());
        lmax = lmax.max(lever.abs());
    }
    let close = |x: f64, want: f64| (x - want).abs() <= 0.005 * want;
    // Maximum lever arm 86.1 mm: 921 N x 86.1 mm = 79.3 Nm, 266 mm/s / 86.1 mm = 177 deg/s.
    assert!(close(lmax * 1000.0, 86.1), "max lever arm {} mm", lmax * 1000.0);
    assert!(close(921.0 * lmax, 79.3), "max torque {}", 921.0 * lmax);
    assert!(close((0.266 / lmax).to_degrees(), 177.0), "min speed {}", (0.266 / lmax).to_degrees());
    // The straight arm (θ = 0) has the smallest lever arm, 24.06 mm: 22.2 Nm (the task file's
    // "22 Nm with the arm straight") and 633 deg/s (Table II's upper speed). NOTES.md's 25.5 mm
    // (23.5 Nm, 597 deg/s) is the lever arm at θ ≈ −0.024 rad, not at θ = 0.
    assert!(close((0.266 / lmin).to_degrees(), 633.0), "max speed {}", (0.266 / lmin).to_degrees());
    assert!((921.0 * lmin - 22.0).abs() < 0.25, "min torque {}", 921.0 * lmin);
}

/// Velocity map and inverse statics at random configurations of RH5v2 (head locked: no loop
/// couples its actuators). The references are finite differences through the assembly: q̇ of
/// assembled neighbours for the velocity map, and the gradient of the potential energy on the
/// assembled manifold for the gravity efforts τ_I; the actuator efforts u = G_A⁻ᵀ τ_I must then
/// deliver the independent-joint power (uᵀ q̇_A = τ_Iᵀ q̇_I, virtual work).
#[test]
fn rh5v2_velocity_map_and_inverse_statics_at_random_configurations() {
    use hybrid_trajopt::algorithms::{compute_actuation_map, forward_kinematics, rnea};
    use hybrid_trajopt::model::sample::SplitMix64;
    use nalgebra::{DMatrix, DVector};
    let model = rh5_head_locked();
    let mut data = model.create_data();
    let mut rng = SplitMix64::new(3);
    let s = AssemblySettings::default();
    let potential = |model: &Model, data: &mut hybrid_trajopt::model::Data, q: &DVector<f64>| {
        forward_kinematics(model, data, q.as_slice()).unwrap();
        model
            .inertias()
            .iter()
            .enumerate()
            .map(|(i, y)| -y.mass * model.gravity.dot(&data.o_mi[i].act_point(&y.lever)))
            .sum::<f64>()
    };
    for _ in 0..4 {
        // Within the makers' joint_limits.yml ranges for the closed-loop joints (shrunk a little).
        let qi: Vec<f64> = model
            .independent_joints()
            .iter()
            .map(|&j| {
                let name = model.joints()[j].name.as_str();
                let (lo, hi) = match name {
                    n if n.ends_with("WristPitch") => (-1.5, 0.6),
                    n if n.ends_with("WristYaw") => (-0.45, 0.5),
                    n if n.ends_with("Elbow") => (-1.7, -0.1),
                    "BodyPitch" => (-0.3, 0.45),
                    "BodyRoll" => (-0.35, 0.35),
                    _ => (-1.0, 1.0),
                };
                rng.uniform(lo, hi)
            })
            .collect();
        let base = assemble(&model, &mut data, &qi, None, &s).unwrap();
        let map = compute_actuation_map(&model, &mut data, base.q.as_slice()).unwrap();
        let h = 1e-6;
        let mut fd = DMatrix::zeros(model.nv(), qi.len());
        let mut grad_v = DVector::zeros(qi.len());
        for k in 0..qi.len() {
            let (mut p, mut m) = (qi.clone(), qi.clone());
            p[k] += h;
            m[k] -= h;
            let qp = assemble(&model, &mut data, &p, Some(base.q.as_slice()), &s).unwrap().q;
            let qm = assemble(&model, &mut data, &m, Some(base.q.as_slice()), &s).unwrap().q;
            grad_v[k] =
                (potential(&model, &mut data, &qp) - potential(&model, &mut data, &qm)) / (2.0 * h);
            fd.set_column(k, &((qp - qm) / (2.0 * h)));
        }
        let err = (&map.g - &fd).amax() / fd.amax().max(1.0);
        assert!(err < 1e-6, "velocity map vs FD of assembly: {err:e}");
        // Gravity efforts on the independent joints: Gᵀ g(q) vs the potential-energy gradient.
        let zero = vec![0.0; model.nv()];
        let g = rnea(&model, &mut data, base.q.as_slice(), &zero, &zero).unwrap().clone();
        let tau_i = map.g.transpose() * &g;
        assert!(
            (&tau_i - &grad_v).amax() < 1e-6 * grad_v.amax().max(1.0),
            "gravity efforts vs dV/dq_I"
        );
        // Inverse statics: power of the actuators along FD velocities equals the joint power.
        let u = map.actuator_efforts(&model, &grad_v).unwrap();
        for _ in 0..3 {
            let vi = DVector::from_fn(qi.len(), |_, _| rng.uniform(-1.0, 1.0));
            let qd = &fd * &vi;
            let p_act: f64 =
                model.active_joints().iter().enumerate().map(|(a, &j)| u[a] * qd[j]).sum();
            let p_ind = grad_v.dot(&vi);
            assert!(
                (p_act - p_ind).abs() < 1e-6 * p_ind.abs().max(1.0),
                "power {p_act} vs {p_ind}"
            );
        }
    }
}
