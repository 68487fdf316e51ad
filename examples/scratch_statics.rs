use hybrid_trajopt::algorithms::*;
use hybrid_trajopt::model::{Model, ModelOptions};
use nalgebra::DVector;
use std::path::Path;
fn main() {
    let dir = Path::new("../shared/models/rh5v2");
    let model = Model::from_files(
        dir.join("RH5v2.urdf"),
        Some(&dir.join("submechanisms.yml")),
        ModelOptions {
            locked: ["HeadActC", "HeadActL", "HeadActR", "HeadPitch", "HeadRoll", "HeadYaw"]
                .iter()
                .map(|s| (s.to_string(), 0.0))
                .collect(),
            ..Default::default()
        },
    )
    .unwrap();
    let mut data = model.create_data();
    let mut qi = vec![0.0; model.independent_joints().len()];
    let k = model
        .independent_joints()
        .iter()
        .position(|&j| model.joints()[j].name == "ALWristPitch")
        .unwrap();
    qi[k] = -0.8;
    let base = assemble(&model, &mut data, &qi, None, &AssemblySettings::default()).unwrap();
    let zero = vec![0.0; model.nv()];
    let g = rnea(&model, &mut data, base.q.as_slice(), &zero, &zero).unwrap().clone();
    let map = compute_actuation_map(&model, &mut data, base.q.as_slice()).unwrap();
    let tau_i = map.g.transpose() * &g;
    let u = map.actuator_efforts(&model, &tau_i).unwrap();
    let mut su = DVector::zeros(model.nv());
    for (a, &j) in model.active_joints().iter().enumerate() {
        su[j] = u[a];
    }
    compute_loop_jacobian(&model, &mut data, base.q.as_slice()).unwrap();
    let jt = data.loop_jacobian.transpose();
    let r = &g - &su;
    let svd = jt.clone().svd(true, true);
    println!("sing values jt: {:?}", svd.singular_values.iter().rev().take(3).collect::<Vec<_>>());
    let lambda = svd.solve(&r, 1e-12).unwrap();
    let res = &r - &jt * &lambda;
    println!("g.amax {} res.amax {}", g.amax(), res.amax());
    for i in 0..model.nv() {
        if res[i].abs() > 1e-6 {
            println!("{} {:.3e}", model.joints()[i].name, res[i]);
        }
    }
}
