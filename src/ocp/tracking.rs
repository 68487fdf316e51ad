//! Time-varying cost references of the transcription: what a receding-horizon controller tracks.
//!
//! The entry point here is [`TrackingReference`]. Without one, the cost terms of a
//! [`super::LiftProblem`] pull toward constants (each frame's target, the posture reference, zero
//! velocity and zero effort). With one ([`super::EulerTranscription::set_tracking`]), every knot
//! k has its own: the residuals become `p_f(q_k) − p_f,k`, `q_I,k − q_I,k*`, `v_I,k − v_I,k*` and
//! `W (u_k − u_k*)`. The weights stay the problem's.

use nalgebra::Vector3;

/// The references of one knot.
#[derive(Clone, Debug, PartialEq)]
pub struct KnotReference {
    /// Position of each tracked frame (m, base frame), in [`super::LiftProblem::frames`] order.
    pub frames: Vec<Vector3<f64>>,
    /// Independent joint positions ([`crate::model::Model::independent_joints`] order).
    pub posture: Vec<f64>,
    /// Independent joint velocities.
    pub velocity: Vec<f64>,
    /// Actuator efforts ([`crate::model::Model::active_joints`] order); unused at the last knot.
    pub control: Vec<f64>,
}

/// References for knots 0..=N of a transcription.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingReference {
    /// One per knot.
    pub knots: Vec<KnotReference>,
}

impl TrackingReference {
    /// Checks the sizes against a problem with `n` intervals, `frames` tracked frames, `ni`
    /// independent joints and `na` actuators, and that every value is finite.
    pub fn check(&self, n: usize, frames: usize, ni: usize, na: usize) -> Result<(), crate::Error> {
        let dim = |what, expected, got| crate::Error::Dimension { what, expected, got };
        if self.knots.len() != n + 1 {
            return Err(dim("tracking reference (knots)", n + 1, self.knots.len()));
        }
        for k in &self.knots {
            if k.frames.len() != frames {
                return Err(dim("tracking reference (frames)", frames, k.frames.len()));
            }
            if k.posture.len() != ni || k.velocity.len() != ni {
                return Err(dim("tracking reference (independent joints)", ni, k.posture.len()));
            }
            if k.control.len() != na {
                return Err(dim("tracking reference (actuators)", na, k.control.len()));
            }
            let finite = k.frames.iter().all(|f| f.iter().all(|x| x.is_finite()))
                && k.posture.iter().chain(&k.velocity).chain(&k.control).all(|x| x.is_finite());
            if !finite {
                return Err(crate::model::ModelError::NonFinite {
                    what: "tracking reference".into(),
                }
                .into());
            }
        }
        Ok(())
    }
}
