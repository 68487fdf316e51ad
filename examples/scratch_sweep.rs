use hybrid_trajopt::algorithms::*;
use hybrid_trajopt::model::{LimitsFile, Model, ModelOptions};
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
    let lim =
        LimitsFile::from_file("problems/rh5v2_limits.toml").unwrap().resolve(&model, "x").unwrap();
    let mut data = model.create_data();
    let ind = model.independent_joints().to_vec();
    for name in ["ALElbow", "BodyPitch", "BodyRoll", "ALWristPitch", "ALWristYaw"] {
        let j = model.joint_index(name).unwrap();
        let k = ind.iter().position(|&i| i == j).unwrap();
        let (lo, hi) = match name {
            "ALElbow" => (-1.8, 0.0),
            "BodyPitch" => (-20f64.to_radians(), 30f64.to_radians()),
            "BodyRoll" => (-25.5f64.to_radians(), 25.5f64.to_radians()),
            "ALWristPitch" => (-100f64.to_radians(), 42.5f64.to_radians()),
            _ => (-32f64.to_radians(), 34f64.to_radians()),
        };
        let (mut tmin, mut tmax, mut smin, mut smax) = (1e9f64, 0.0f64, 1e9f64, 0.0f64);
        let mut q = None::<Vec<f64>>;
        for s in 0..=180 {
            let x = lo + (hi - lo) * s as f64 / 180.0;
            let mut qi = vec![0.0; ind.len()];
            qi[k] = x;
            let a = assemble(&model, &mut data, &qi, q.as_deref(), &AssemblySettings::default())
                .unwrap();
            q = Some(a.q.as_slice().to_vec());
            let map = compute_actuation_map(&model, &mut data, a.q.as_slice()).unwrap();
            let il = implied_joint_limits(&model, &map, &lim).unwrap();
            let l = &il[k];
            tmin = tmin.min(l.torque);
            tmax = tmax.max(l.torque);
            smin = smin.min(l.speed);
            smax = smax.max(l.speed);
        }
        println!(
            "{name}: torque {tmin:.2}..{tmax:.2} Nm, speed {:.0}..{:.0} deg/s",
            smin.to_degrees(),
            smax.to_degrees()
        );
    }
}
