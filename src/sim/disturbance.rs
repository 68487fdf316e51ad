//! Disturbances and mismatch of the plant: force pulses on frames, effort noise, other payloads.

use crate::model::{Data, Model, ModelError};
use crate::spatial::Force;
use nalgebra::Vector3;

/// A force pulse at the origin of a frame: `force` (N, world axes) for `start ≤ t < start +
/// duration` (s).
#[derive(Clone, Debug, PartialEq)]
pub struct Push {
    /// Frame index in the plant's model.
    pub frame: usize,
    /// Force in world axes (N), applied at the frame origin.
    pub force: Vector3<f64>,
    /// Start time (s).
    pub start: f64,
    /// Duration (s).
    pub duration: f64,
}

impl Push {
    /// Whether the pulse acts at time `t` (s).
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.start + self.duration
    }
}

/// Adds to `f_ext` (one force per joint, each in its joint's frame, as
/// [`crate::algorithms::rnea_with_external_forces`] takes them) a force `force` (N, world axes)
/// applied at the origin of `frame`, using the joint placements of the last forward kinematics
/// in `data`. A frame fixed to the base receives it without effect on the joints.
pub fn add_frame_force(
    model: &Model,
    data: &Data,
    frame: usize,
    force: &Vector3<f64>,
    f_ext: &mut [Force],
) {
    let Some(j) = model.frames()[frame].parent else { return };
    let p = crate::algorithms::frame_placement(model, data, frame).translation;
    // The spatial force about the world origin, then in the joint frame.
    let world = Force::new(*force, p.cross(force));
    f_ext[j] += data.o_mi[j].act_inv_force(&world);
}

/// A copy of `model` (built from the same files) with every payload's mass multiplied by
/// `factor` (e.g. 1.2 for 20 % more payload); offsets and inertias unchanged, so a point mass
/// stays a point mass. Errors on a factor that is not finite and positive.
pub fn payload_scaled_model(model: &Model, factor: f64) -> Result<Model, ModelError> {
    if !(factor.is_finite() && factor > 0.0) {
        return Err(ModelError::InvalidOption {
            reason: format!("payload factor {factor} must be finite and positive"),
        });
    }
    let mut options = model.options().clone();
    for p in &mut options.payloads {
        p.mass *= factor;
        if let Some(i) = &mut p.inertia {
            for x in i.iter_mut() {
                *x *= factor;
            }
        }
    }
    Model::build(model.tree().clone(), model.loop_description().cloned(), options)
}

/// Seeded standard normal samples (Box-Muller on [`crate::model::sample::SplitMix64`]).
#[derive(Clone, Debug)]
pub struct GaussianNoise {
    rng: crate::model::sample::SplitMix64,
    spare: Option<f64>,
}

impl GaussianNoise {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self { rng: crate::model::sample::SplitMix64::new(seed), spare: None }
    }

    /// The next standard normal sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        // u1 in (0, 1]: avoids ln(0).
        let u1 = 1.0 - self.rng.uniform(0.0, 1.0);
        let u2 = self.rng.uniform(0.0, 1.0);
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::{compute_joint_jacobians, forward_kinematics, frame_jacobian};
    use crate::algorithms::{rnea, rnea_with_external_forces, ReferenceFrame};
    use crate::model::sample::{branched_tree, random_state};
    use nalgebra::DMatrix;

    /// A force at a frame origin enters the efforts as −J_pᵀ F, J_p the frame's world-aligned
    /// linear Jacobian (an independent path through the Jacobian).
    #[test]
    fn frame_force_enters_through_the_frame_jacobian() {
        let model = branched_tree().unwrap();
        let mut data = model.create_data();
        let (q, v, a) = random_state(&model, 2);
        let frame = model.frame_index("tip").unwrap();
        let force = Vector3::new(2.0, -3.0, 1.5);
        forward_kinematics(&model, &mut data, q.as_slice()).unwrap();
        let mut f_ext = vec![Force::zero(); model.nv()];
        add_frame_force(&model, &data, frame, &force, &mut f_ext);
        let tau_f = rnea_with_external_forces(
            &model,
            &mut data,
            q.as_slice(),
            v.as_slice(),
            a.as_slice(),
            &f_ext,
        )
        .unwrap()
        .clone();
        let tau =
            rnea(&model, &mut data, q.as_slice(), v.as_slice(), a.as_slice()).unwrap().clone();
        compute_joint_jacobians(&model, &mut data, q.as_slice()).unwrap();
        let mut j = DMatrix::zeros(6, model.nv());
        frame_jacobian(&model, &data, frame, ReferenceFrame::LocalWorldAligned, &mut j).unwrap();
        let expected = tau - j.rows(0, 3).transpose() * force;
        assert!((tau_f - expected).amax() < 1e-12);
    }

    /// The samples have mean 0 and variance 1 (10⁵ samples: 5 standard errors).
    #[test]
    fn gaussian_noise_is_standard_normal() {
        let mut g = GaussianNoise::new(7);
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|_| g.sample()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 5.0 / (n as f64).sqrt());
        assert!((var - 1.0).abs() < 5.0 * (2.0 / n as f64).sqrt());
    }

    /// Scaling the payloads changes the masses by exactly the payload difference.
    #[test]
    fn payload_scaling_adds_the_extra_mass() {
        let model = branched_tree().unwrap();
        let p = crate::model::Payload::point_mass("tip", 2.0, [0.0, 0.0, 0.1]);
        let with = model.with_payloads(&[p]).unwrap();
        let heavier = payload_scaled_model(&with, 1.5).unwrap();
        let total = |m: &Model| m.inertias().iter().map(|i| i.mass).sum::<f64>();
        assert!((total(&heavier) - total(&with) - 1.0).abs() < 1e-12);
        assert!(payload_scaled_model(&with, 0.0).is_err());
    }
}
