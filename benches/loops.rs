//! Loop-closure benchmark on RH5v2 (head locked): one assembly from a nearby warm start, one
//! φ(q) evaluation, φ + J_c(q), and the actuation map. `cargo bench --bench loops`.
//!
//! Environment: `RH5V2_DIR` (default `../shared/models/rh5v2`).

use hybrid_trajopt::algorithms::{
    assemble, compute_actuation_map, compute_loop_jacobian, loop_residual, AssemblySettings,
};
use hybrid_trajopt::model::sample::SplitMix64;
use hybrid_trajopt::model::{Model, ModelOptions};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn time_us(iters: usize, mut f: impl FnMut()) -> f64 {
    for _ in 0..iters / 10 + 1 {
        f();
    }
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..iters {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64() * 1e6 / iters as f64);
    }
    best
}

fn main() {
    let dir = std::env::var("RH5V2_DIR").unwrap_or_else(|_| "../shared/models/rh5v2".into());
    let dir = Path::new(&dir);
    let mut options = ModelOptions::default();
    for j in ["HeadActC", "HeadActL", "HeadActR", "HeadPitch", "HeadRoll", "HeadYaw"] {
        options.locked.insert(j.into(), 0.0);
    }
    let model =
        Model::from_files(dir.join("RH5v2.urdf"), Some(&dir.join("submechanisms.yml")), options)
            .expect("load RH5v2");
    let mut data = model.create_data();
    let s = AssemblySettings::default();
    let ni = model.independent_joints().len();
    let mut rng = SplitMix64::new(1);
    let qi: Vec<f64> = (0..ni).map(|_| rng.uniform(-0.3, 0.3)).collect();
    let base = assemble(&model, &mut data, &qi, None, &s).expect("assemble");
    let near: Vec<f64> = qi.iter().map(|x| x + rng.uniform(-0.01, 0.01)).collect();
    let warm = base.q.as_slice().to_vec();
    let cold = time_us(20, || {
        black_box(assemble(&model, &mut data, &qi, None, &s).map(|a| a.residual).ok());
    });
    let warm_t = time_us(500, || {
        black_box(assemble(&model, &mut data, &near, Some(&warm), &s).map(|a| a.residual).ok());
    });
    let it = assemble(&model, &mut data, &near, Some(&warm), &s).expect("warm assembly");
    let q = it.q.as_slice().to_vec();
    let phi = time_us(20_000, || {
        black_box(loop_residual(&model, &mut data, &q).map(|r| r[0]).ok());
    });
    let jac = time_us(20_000, || {
        black_box(compute_loop_jacobian(&model, &mut data, &q).ok());
    });
    let map = time_us(2_000, || {
        black_box(compute_actuation_map(&model, &mut data, &q).map(|m| m.g[(0, 0)]).ok());
    });
    println!(
        "RH5v2, head locked: {} joints, {} loop rows, {} independent",
        model.nv(),
        model.n_loop_rows(),
        ni
    );
    println!("{:<44} {:>12}", "operation", "time (us)");
    println!("{:<44} {:>12.2}", "assembly from q = 0 (continuation)", cold);
    println!(
        "{:<44} {:>12.2}  ({} Newton iterations)",
        "assembly from a warm start 0.01 rad away", warm_t, it.newton_iterations
    );
    println!("{:<44} {:>12.3}", "phi(q)", phi);
    println!("{:<44} {:>12.3}", "phi(q) + J_c(q)", jac);
    println!("{:<44} {:>12.2}", "actuation map G, G_A", map);
    let rows = serde_json::json!({"assembly_cold_us": cold, "assembly_warm_us": warm_t,
        "warm_newton_iterations": it.newton_iterations, "phi_us": phi, "phi_jacobian_us": jac,
        "actuation_map_us": map});
    let _ = std::fs::create_dir_all("target");
    let _ = std::fs::write("target/loops_bench.json", rows.to_string());
}
