use hybrid_trajopt::algorithms::*;
use hybrid_trajopt::model::{Model, ModelOptions};
use std::path::Path;
fn main() {
    let dir = Path::new("../shared/models/rh5v2");
    let model = Model::from_files(
        dir.join("RH5v2.urdf"),
        Some(&dir.join("submechanisms.yml")),
        ModelOptions::default(),
    )
    .unwrap();
    let mut data = model.create_data();
    let ind = model.independent_joints().to_vec();
    let j = model.joint_index("ALElbow").unwrap();
    let k = ind.iter().position(|&i| i == j).unwrap();
    let act = model.joint_index("ALElbowAct").unwrap();
    let a = model.active_joints().iter().position(|&i| i == act).unwrap();
    for s in 0..=18 {
        let x = -1.8 * s as f64 / 18.0;
        let mut qi = vec![0.0; ind.len()];
        qi[k] = x;
        let asm = assemble(&model, &mut data, &qi, None, &AssemblySettings::default()).unwrap();
        let map = compute_actuation_map(&model, &mut data, asm.q.as_slice()).unwrap();
        // FD check of lever arm
        let h = 1e-6;
        let mut qp = qi.clone();
        qp[k] += h;
        let ap =
            assemble(&model, &mut data, &qp, Some(asm.q.as_slice()), &AssemblySettings::default())
                .unwrap();
        let fd = (ap.q[act] - asm.q[act]) / h;
        println!(
            "{x:.2} L={:.2}mm lever={:.3}mm fd={:.3}",
            (asm.q[act] + 0.29542) * 1000.0,
            map.g_act[(a, k)] * 1000.0,
            fd * 1000.0
        );
    }
}
