//! Locked joints and payloads: each variant agrees with an independent construction.

use hybrid_trajopt::algorithms::{compute_rnea_derivatives, rnea};
use hybrid_trajopt::model::sample::{branched_tree_urdf, random_state};
use hybrid_trajopt::model::urdf::tree_from_str;
use hybrid_trajopt::model::{Model, ModelOptions, Payload};
use nalgebra::DVector;
use std::collections::BTreeMap;

fn tree_model(urdf: &str, options: ModelOptions) -> Model {
    let (tree, _) = tree_from_str(urdf, "test").unwrap();
    Model::build(tree, None, options).unwrap()
}

/// A model with joints locked at c behaves like the full model held at q_locked = c with zero
/// velocity and acceleration on those joints: τ, M, ∂τ/∂q, ∂τ/∂v restricted to the free joints.
#[test]
fn locked_model_equals_the_full_model_restricted_to_free_joints() {
    let full = tree_model(branched_tree_urdf(), ModelOptions::default());
    let mut locked = BTreeMap::new();
    locked.insert("j2".to_string(), 0.4);
    locked.insert("j6".to_string(), -1.1);
    let reduced = full.with_locked_joints(&locked).unwrap();
    assert_eq!(reduced.nv(), full.nv() - 2);
    let free: Vec<usize> =
        reduced.joint_names().iter().map(|n| full.joint_index(n).unwrap()).collect();
    let mut df = full.create_data();
    let mut dr = reduced.create_data();
    for seed in 0..10 {
        let (qr, vr, ar) = random_state(&reduced, seed);
        let mut q = DVector::zeros(full.nv());
        let mut v = DVector::zeros(full.nv());
        let mut a = DVector::zeros(full.nv());
        for (name, &value) in &locked {
            q[full.joint_index(name).unwrap()] = value;
        }
        for (i, &f) in free.iter().enumerate() {
            q[f] = qr[i];
            v[f] = vr[i];
            a[f] = ar[i];
        }
        compute_rnea_derivatives(&full, &mut df, q.as_slice(), v.as_slice(), a.as_slice()).unwrap();
        compute_rnea_derivatives(&reduced, &mut dr, qr.as_slice(), vr.as_slice(), ar.as_slice())
            .unwrap();
        for (i, &fi) in free.iter().enumerate() {
            assert!((dr.tau[i] - df.tau[fi]).abs() < 1e-12);
            for (k, &fk) in free.iter().enumerate() {
                assert!((dr.mass_matrix[(i, k)] - df.mass_matrix[(fi, fk)]).abs() < 1e-12);
                assert!((dr.dtau_dq[(i, k)] - df.dtau_dq[(fi, fk)]).abs() < 1e-11);
                assert!((dr.dtau_dv[(i, k)] - df.dtau_dv[(fi, fk)]).abs() < 1e-11);
            }
        }
    }
}

/// A payload attached to a frame has the same effect as an extra URDF link with that inertial,
/// fixed to the frame's link (the independent construction goes through the URDF reader).
#[test]
fn payload_equals_an_extra_fixed_link_in_the_urdf() {
    let payloads = vec![
        Payload::point_mass("tip", 2.5, [0.0, 0.0, 0.1]),
        Payload {
            frame: "l3".into(),
            mass: 1.5,
            offset: [0.05, -0.02, 0.03],
            inertia: Some([0.01, 0.001, 0.0, 0.02, 0.0, 0.015]),
        },
    ];
    let with_payload = tree_model(
        branched_tree_urdf(),
        ModelOptions { payloads: payloads.clone(), ..ModelOptions::default() },
    );
    let extra = r#"
  <link name="p_tip"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="2.5"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="p_tip_mount" type="fixed"><parent link="tip"/><child link="p_tip"/></joint>
  <link name="p_l3"><inertial><origin xyz="0.05 -0.02 0.03" rpy="0 0 0"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>
  <joint name="p_l3_mount" type="fixed"><parent link="l3"/><child link="p_l3"/></joint>
</robot>"#;
    let urdf = branched_tree_urdf().replace("</robot>", extra);
    let reference = tree_model(&urdf, ModelOptions::default());
    let mut d1 = with_payload.create_data();
    let mut d2 = reference.create_data();
    for seed in 0..10 {
        let (q, v, a) = random_state(&with_payload, seed);
        let t1 =
            rnea(&with_payload, &mut d1, q.as_slice(), v.as_slice(), a.as_slice()).unwrap().clone();
        let t2 = rnea(&reference, &mut d2, q.as_slice(), v.as_slice(), a.as_slice()).unwrap();
        assert!((&t1 - t2).amax() < 1e-12 * t2.amax().max(1.0));
    }
    // And the payload really changes the dynamics.
    let bare = tree_model(branched_tree_urdf(), ModelOptions::default());
    let (q, v, a) = random_state(&bare, 0);
    let mut d3 = bare.create_data();
    let t0 = rnea(&bare, &mut d3, q.as_slice(), v.as_slice(), a.as_slice()).unwrap().clone();
    let t1 = rnea(&with_payload, &mut d1, q.as_slice(), v.as_slice(), a.as_slice()).unwrap();
    assert!((t1 - t0).amax() > 1.0);
}

#[test]
fn a_payload_on_an_unknown_frame_or_with_negative_mass_is_rejected() {
    let (tree, _) = tree_from_str(branched_tree_urdf(), "test").unwrap();
    let options = ModelOptions {
        payloads: vec![Payload::point_mass("GLBase_Link", 7.5, [0.0; 3])],
        ..ModelOptions::default()
    };
    let e = Model::build(tree.clone(), None, options).unwrap_err().to_string();
    assert!(e.contains("`GLBase_Link`") && e.contains("frame"), "{e}");
    let options = ModelOptions {
        payloads: vec![Payload::point_mass("tip", -1.0, [0.0; 3])],
        ..ModelOptions::default()
    };
    let e = Model::build(tree, None, options).unwrap_err().to_string();
    assert!(e.contains("`tip`") && e.contains("mass"), "{e}");
}
