//! Maps between independent-joint space and actuator space at an assembled configuration.
//!
//! The entry point here is [`compute_actuation_map`]. With the loops closed (`J_c q̇ = 0`), split
//! into dependent joints D and independent joints I: `J_D q̇_D + J_I q̇_I = 0`, so by the implicit
//! function theorem `q̇ = G q̇_I` with `G_I = 1` and `G_D = −J_D⁺ J_I` (least-norm: idle passive
//! motions do not move). The actuator rows of `G` give the actuator Jacobian
//! `G_A = ∂q_A/∂q_I`.
//!
//! By virtual work (actuator power = independent-joint power, `uᵀ q̇_A = τ_Iᵀ q̇_I`), actuator
//! efforts `u` produce independent-joint efforts `τ_I = G_Aᵀ u`, and inverse statics gives
//! `u = G_A⁻ᵀ τ_I` when `G_A` is square and regular.

use super::closure::compute_loop_jacobian;
use crate::model::{ActuatorLimits, Data, Model};
use crate::Error;
use nalgebra::{DMatrix, DVector};

/// Why an actuation map is not available.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ActuationError {
    /// The loop Jacobian of the dependent joints is singular (a singular configuration).
    #[error("singular configuration of submechanism `{mechanism}`: the dependent joints are not determined by the independent ones (loop Jacobian rank deficient)")]
    Singular {
        /// The submechanism.
        mechanism: String,
    },
    /// The actuators cannot produce arbitrary independent-joint efforts.
    #[error("inverse statics is not defined: {reason}")]
    NotInvertible {
        /// Why.
        reason: String,
    },
}

/// The independent-to-full and independent-to-actuator velocity maps at one configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuationMap {
    /// `G` (nv × n_independent): `q̇ = G q̇_I`.
    pub g: DMatrix<f64>,
    /// `G_A` (n_active × n_independent): `q̇_A = G_A q̇_I`, rows in [`Model::active_joints`] order.
    pub g_act: DMatrix<f64>,
}

impl ActuationMap {
    /// Independent-joint efforts produced by actuator efforts `u` (virtual work): `G_Aᵀ u`.
    pub fn independent_efforts(&self, u: &DVector<f64>) -> DVector<f64> {
        self.g_act.transpose() * u
    }

    /// Actuator efforts that produce independent-joint efforts `tau_i` (inverse statics).
    pub fn actuator_efforts(
        &self,
        model: &Model,
        tau_i: &DVector<f64>,
    ) -> Result<DVector<f64>, Error> {
        let (na, ni) = self.g_act.shape();
        if na != ni {
            return Err(ActuationError::NotInvertible {
                reason: format!(
                    "{na} active joints for {ni} independent joints (lock the extra joints, e.g. \
                     the head)"
                ),
            }
            .into());
        }
        let lu = self.g_act.transpose().lu();
        lu.solve(tau_i).filter(|u| u.iter().all(|x| x.is_finite())).ok_or_else(|| {
            let dead: Vec<String> = (0..na)
                .filter(|&a| self.g_act.row(a).amax() == 0.0)
                .map(|a| model.joints()[model.active_joints()[a]].name.clone())
                .collect();
            let reason = if dead.is_empty() {
                "the actuator Jacobian is singular at this configuration".to_string()
            } else {
                format!(
                    "actuators {} do not move with the independent joints (no loop closure \
                     couples them); lock their submechanism",
                    dead.join(", ")
                )
            };
            ActuationError::NotInvertible { reason }.into()
        })
    }
}

/// The velocity maps at configuration `q` (which should be assembled). Writes the loop Jacobian
/// into `data`.
pub fn compute_actuation_map(
    model: &Model,
    data: &mut Data,
    q: &[f64],
) -> Result<ActuationMap, Error> {
    compute_loop_jacobian(model, data, q)?;
    let ind = model.independent_joints();
    let dep = super::dependent_joints(model);
    let rows = model.n_loop_rows();
    let mut g = DMatrix::zeros(model.nv(), ind.len());
    for (k, &j) in ind.iter().enumerate() {
        g[(j, k)] = 1.0;
    }
    if rows > 0 && !dep.is_empty() {
        let jd = data.loop_jacobian.select_columns(&dep);
        let ji = data.loop_jacobian.select_columns(ind);
        let jjt = &jd * jd.transpose();
        // Regular when every row block of J_D has full row rank: check the pivots of Cholesky
        // against the scale of J_D Jᵀ_D.
        let scale = jjt.amax().max(f64::MIN_POSITIVE);
        let chol = jjt
            .clone()
            .cholesky()
            .filter(|c| c.l().diagonal().iter().all(|d| d * d > 1e-12 * scale));
        let Some(chol) = chol else {
            return Err(singular_mechanism(model, &jjt, scale).into());
        };
        let gd = -(jd.transpose() * chol.solve(&ji));
        for (r, &j) in dep.iter().enumerate() {
            g.set_row(j, &gd.row(r));
        }
    }
    let g_act = g.select_rows(model.active_joints());
    Ok(ActuationMap { g, g_act })
}

/// The submechanism whose loop rows make `J_D J_Dᵀ` singular.
fn singular_mechanism(model: &Model, jjt: &DMatrix<f64>, scale: f64) -> ActuationError {
    for s in model.submechanisms() {
        let rows: Vec<usize> = s
            .loops
            .iter()
            .flat_map(|&l| {
                let c = &model.loops()[l];
                c.row_offset..c.row_offset + c.axes.len()
            })
            .collect();
        if rows.is_empty() {
            continue;
        }
        let block = jjt.select_rows(&rows).select_columns(&rows);
        let ok = block
            .cholesky()
            .map(|c| c.l().diagonal().iter().all(|d| d * d > 1e-12 * scale))
            .unwrap_or(false);
        if !ok {
            return ActuationError::Singular { mechanism: s.name.clone() };
        }
    }
    ActuationError::Singular { mechanism: "(coupled submechanisms)".into() }
}

/// Limits that the actuators impose on one independent joint at one configuration, moving or
/// loading that joint alone.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpliedJointLimit {
    /// Independent joint index.
    pub joint: usize,
    /// Largest |speed| of the joint alone before some actuator reaches its speed limit
    /// (rad/s or m/s); `min_a v_a / |G_A[a, i]|`.
    pub speed: f64,
    /// The actuator that limits the speed.
    pub speed_actuator: Option<usize>,
    /// Largest |effort| on the joint alone (other independent joints unloaded) before some
    /// actuator reaches its force limit; `min_a F_a / |(G_A⁻ᵀ)[a, i]|`.
    pub torque: f64,
    /// The actuator that limits the torque.
    pub torque_actuator: Option<usize>,
}

/// The speed and torque limits implied by actuator limits on every independent joint, at the
/// configuration of `map`. Actuators without limits in `limits` are unlimited.
pub fn implied_joint_limits(
    model: &Model,
    map: &ActuationMap,
    limits: &ActuatorLimits,
) -> Result<Vec<ImpliedJointLimit>, Error> {
    let act = model.active_joints();
    let ni = model.independent_joints().len();
    // Columns of G_A⁻ᵀ: u per unit independent effort.
    let inv_t = if act.len() == ni { map.g_act.transpose().try_inverse() } else { None };
    let mut out = Vec::with_capacity(ni);
    for (k, &j) in model.independent_joints().iter().enumerate() {
        let mut speed = f64::INFINITY;
        let mut speed_actuator = None;
        let mut torque = f64::INFINITY;
        let mut torque_actuator = None;
        for (a, &aj) in act.iter().enumerate() {
            let Some(l) = limits.actuator(aj) else { continue };
            let ga = map.g_act[(a, k)].abs();
            if ga > 0.0 && l.speed / ga < speed {
                speed = l.speed / ga;
                speed_actuator = Some(aj);
            }
            if let Some(inv) = &inv_t {
                let ua = inv[(a, k)].abs();
                if ua > 0.0 && l.effort / ua < torque {
                    torque = l.effort / ua;
                    torque_actuator = Some(aj);
                }
            }
        }
        out.push(ImpliedJointLimit { joint: j, speed, speed_actuator, torque, torque_actuator });
    }
    Ok(out)
}
