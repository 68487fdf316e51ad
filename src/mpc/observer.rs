//! Disturbance observer: the generalized effort the controller's model lacks, estimated from the
//! measured motion (offset-free tracking under model mismatch).
//!
//! The entry point here is [`DisturbanceObserver`]. Over a tick of length h from the measured
//! `(q, v)` to the next measured velocity `v⁺`, with command `u`, the model's dynamics row
//! `RNEA(q, v, a) − Sᵀu − J_cᵀλ − d = 0` at the observed acceleration `a = (v⁺ − v)/h` gives
//! `d` up to a loop force: its part `P (RNEA(q, v, a) − Sᵀu)`, with `P` the orthogonal projector
//! onto the null space of `J_c(q)`, is the part that moves the mechanism (the rest is taken up
//! by the loop forces λ). The estimate is low-pass filtered, `d̂ ← d̂ + β (d − d̂)`, and enters the
//! controller's model as a constant effort over the horizon
//! ([`crate::ocp::EulerTranscription::set_effort_offset`]). A payload heavier than modelled
//! shows up as its extra gravity, so the hands reach their targets without a steady offset.

use crate::algorithms::{compute_loop_jacobian, rnea};
use crate::model::{Data, Model};
use crate::Error;
use nalgebra::DVector;

/// The observer's state.
#[derive(Clone, Debug)]
pub struct DisturbanceObserver {
    gain: f64,
    estimate: DVector<f64>,
    data: Data,
}

impl DisturbanceObserver {
    /// An observer with gain `gain` in [0, 1] (0: the estimate stays zero), estimate zero.
    pub fn new(model: &Model, gain: f64) -> Self {
        Self { gain, estimate: DVector::zeros(model.nv()), data: model.create_data() }
    }

    /// The current estimate d̂ (nv; N m or N per joint).
    pub fn estimate(&self) -> &DVector<f64> {
        &self.estimate
    }

    /// Updates the estimate from one tick: state `(q, v)` at its start, velocity `v_next` at
    /// its end, its length `h` (s) and the actuator command `u` applied during it.
    pub fn update(
        &mut self,
        model: &Model,
        (q, v): (&DVector<f64>, &DVector<f64>),
        v_next: &DVector<f64>,
        h: f64,
        u: &DVector<f64>,
    ) -> Result<(), Error> {
        if self.gain == 0.0 {
            return Ok(());
        }
        let a = (v_next - v) / h;
        let mut d = rnea(model, &mut self.data, q.as_slice(), v.as_slice(), a.as_slice())?.clone();
        for (i, &j) in model.active_joints().iter().enumerate() {
            d[j] -= u[i];
        }
        if model.n_loop_rows() > 0 {
            // P d = d − Jᵀ (J Jᵀ)⁻¹ J d.
            compute_loop_jacobian(model, &mut self.data, q.as_slice())?;
            let j = &self.data.loop_jacobian;
            let jd = j * &d;
            if let Some(y) = (j * j.transpose()).cholesky().map(|c| c.solve(&jd)) {
                d -= j.tr_mul(&y);
            }
        }
        self.estimate += (d - &self.estimate) * self.gain;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::{compute_joint_jacobians, frame_jacobian, rnea, ReferenceFrame};
    use crate::model::ModelOptions;
    use crate::sim::{Plant, PlantSettings, Push};
    use nalgebra::{DMatrix, Vector3};

    /// A constant force on the hand of the plant (a model of the same robot otherwise): the
    /// one-tick estimate (gain 1) is that force's generalized effort `P J_pᵀ F`, P the projector
    /// onto the loop Jacobian's null space, to the O(h) error of the finite-difference
    /// acceleration.
    #[test]
    fn estimates_a_constant_push_as_its_generalized_effort() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/models/");
        let loops = std::path::PathBuf::from(format!("{dir}hybrid_arm.loops.toml"));
        let model = Model::from_files(
            format!("{dir}hybrid_arm.urdf"),
            Some(&loops),
            ModelOptions::default(),
        )
        .unwrap();
        let qi = vec![0.1, -0.1, -0.4, 0.2, 0.1, -0.6];
        let mut data = model.create_data();
        let q0 = crate::algorithms::assemble(&model, &mut data, &qi, None, &Default::default())
            .unwrap()
            .q;
        let zero = DVector::zeros(model.nv());
        let na = model.active_joints().len();
        let g = rnea(&model, &mut data, q0.as_slice(), zero.as_slice(), zero.as_slice())
            .unwrap()
            .clone();
        let u: DVector<f64> =
            DVector::from_iterator(na, model.active_joints().iter().map(|&j| g[j] * 0.5));
        let frame = model.frame_index("hand").unwrap();
        let force = Vector3::new(5.0, -3.0, 8.0);
        let mut plant =
            Plant::new(model.clone(), &q0, &zero, &u, PlantSettings::default()).unwrap();
        plant.add_push(Push { frame, force, start: 0.0, duration: 10.0 }).unwrap();
        let mut obs = DisturbanceObserver::new(&model, 1.0);
        let h = 1e-3;
        for _ in 0..5 {
            let (q, v) = (plant.q().clone(), plant.v().clone());
            plant.advance(&u, h).unwrap();
            obs.update(&model, (&q, &v), plant.v(), h, &u).unwrap();
            // Expected: P J_pᵀ F at the tick's start.
            compute_joint_jacobians(&model, &mut data, q.as_slice()).unwrap();
            let mut j = DMatrix::zeros(6, model.nv());
            frame_jacobian(&model, &data, frame, ReferenceFrame::LocalWorldAligned, &mut j)
                .unwrap();
            let mut expected = j.rows(0, 3).transpose() * force;
            compute_loop_jacobian(&model, &mut data, q.as_slice()).unwrap();
            let jc = &data.loop_jacobian;
            let y = (jc * jc.transpose()).cholesky().unwrap().solve(&(jc * &expected));
            expected -= jc.tr_mul(&y);
            let err = (obs.estimate() - &expected).amax() / expected.amax();
            assert!(err < 0.02, "relative error {err:.3e}");
        }
    }
}
