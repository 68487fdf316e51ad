//! Test fixtures shared by the algorithms' and the simulator's unit tests.

use crate::algorithms::{assemble, AssemblySettings};
use crate::model::sample::SplitMix64;
use crate::model::{Model, ModelOptions};
use nalgebra::DVector;

/// `models/hybrid_arm` (14 joints, 8 loop rows).
pub(crate) fn hybrid_arm() -> Model {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/models/");
    let loops = std::path::PathBuf::from(format!("{dir}hybrid_arm.loops.toml"));
    Model::from_files(format!("{dir}hybrid_arm.urdf"), Some(&loops), ModelOptions::default())
        .unwrap()
}

/// A seeded state on the loop manifold of `model` (independent joints within ±0.4), with a
/// random velocity (not tangent) and random efforts.
pub(crate) fn assembled_state(
    model: &Model,
    rng: &mut SplitMix64,
) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let mut data = model.create_data();
    let qi: Vec<f64> =
        (0..model.independent_joints().len()).map(|_| rng.uniform(-0.4, 0.4)).collect();
    let a = assemble(model, &mut data, &qi, None, &AssemblySettings::default()).unwrap();
    let n = model.nv();
    let v = DVector::from_fn(n, |_, _| rng.uniform(-1.0, 1.0));
    let tau = DVector::from_fn(n, |_, _| rng.uniform(-20.0, 20.0));
    (a.q, v, tau)
}
