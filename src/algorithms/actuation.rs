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

    /// Actuator efforts that produce independent-joint efforts `tau_i` (inverse statics),
    /// `u = G_A⁻ᵀ τ_I`, solved submechanism by submechanism (each one's actuators drive only its
    /// own independent joints). Errors name the submechanism whose actuators cannot produce the
    /// efforts (e.g. RH5v2's head, whose actuators no loop couples: lock it).
    pub fn actuator_efforts(
        &self,
        model: &Model,
        tau_i: &DVector<f64>,
    ) -> Result<DVector<f64>, Error> {
        let ni = model.independent_joints().len();
        if tau_i.len() != ni {
            return Err(Error::Dimension {
                what: "independent efforts",
                expected: ni,
                got: tau_i.len(),
            });
        }
        let mut u = DVector::zeros(model.active_joints().len());
        for b in self.blocks(model)? {
            let gs = self.g_act.select_rows(&b.active).select_columns(&b.independent);
            let rhs = DVector::from_iterator(
                b.independent.len(),
                b.independent.iter().map(|&k| tau_i[k]),
            );
            let x = gs.transpose().lu().solve(&rhs).filter(|x| x.iter().all(|v| v.is_finite()));
            let Some(x) = x else {
                return Err(ActuationError::NotInvertible {
                    reason: format!(
                        "the actuators of submechanism `{}` are singular at this configuration",
                        b.name
                    ),
                }
                .into());
            };
            for (r, &a) in b.active.iter().enumerate() {
                u[a] = x[r];
            }
        }
        Ok(u)
    }

    /// Per-submechanism blocks of `G_A` (indices into the active and independent lists), checking
    /// that each is square and that no actuator moves with another submechanism's joints.
    pub fn blocks(&self, model: &Model) -> Result<Vec<ActuationBlock>, Error> {
        let act = model.active_joints();
        let ind = model.independent_joints();
        let mut out = Vec::new();
        for s in model.submechanisms() {
            let a: Vec<usize> =
                s.active.iter().filter_map(|j| act.iter().position(|x| x == j)).collect();
            let i: Vec<usize> =
                s.independent.iter().filter_map(|j| ind.iter().position(|x| x == j)).collect();
            if a.is_empty() && i.is_empty() {
                continue;
            }
            if a.len() != i.len() {
                return Err(ActuationError::NotInvertible {
                    reason: format!(
                        "submechanism `{}` has {} active and {} independent joints",
                        s.name,
                        a.len(),
                        i.len()
                    ),
                }
                .into());
            }
            let dead: Vec<String> = a
                .iter()
                .filter(|&&r| i.iter().all(|&c| self.g_act[(r, c)] == 0.0))
                .map(|&r| model.joints()[act[r]].name.clone())
                .collect();
            if !dead.is_empty() {
                return Err(ActuationError::NotInvertible {
                    reason: format!(
                        "actuators {} of submechanism `{}` do not move with its independent \
                         joints (no loop closure couples them); lock that submechanism",
                        dead.join(", "),
                        s.name
                    ),
                }
                .into());
            }
            for &r in &a {
                for (c, &ic) in ind.iter().enumerate() {
                    if !i.contains(&c) && self.g_act[(r, c)].abs() > 1e-9 {
                        return Err(ActuationError::NotInvertible {
                            reason: format!(
                                "actuator `{}` of submechanism `{}` also moves with `{}` of \
                                 another submechanism",
                                model.joints()[act[r]].name,
                                s.name,
                                model.joints()[ic].name
                            ),
                        }
                        .into());
                    }
                }
            }
            out.push(ActuationBlock { name: s.name.clone(), active: a, independent: i });
        }
        Ok(out)
    }
}

/// One submechanism's block of the actuator Jacobian.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuationBlock {
    /// Submechanism name.
    pub name: String,
    /// Rows: indices into [`Model::active_joints`].
    pub active: Vec<usize>,
    /// Columns: indices into [`Model::independent_joints`].
    pub independent: Vec<usize>,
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
    let dep = model.dependent_joints();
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
    // u per unit independent effort, `G_A⁻ᵀ`, block by block where the block is square and
    // regular (other blocks give no torque limit).
    let mut inv_t = DMatrix::<f64>::zeros(act.len(), ni);
    for s in model.submechanisms() {
        let a: Vec<usize> =
            s.active.iter().filter_map(|j| act.iter().position(|x| x == j)).collect();
        let i: Vec<usize> = s
            .independent
            .iter()
            .filter_map(|j| model.independent_joints().iter().position(|x| x == j))
            .collect();
        if a.is_empty() || a.len() != i.len() {
            continue;
        }
        let gs = map.g_act.select_rows(&a).select_columns(&i);
        if let Some(inv) = gs.transpose().try_inverse() {
            for (r, &ar) in a.iter().enumerate() {
                for (c, &ic) in i.iter().enumerate() {
                    inv_t[(ar, ic)] = inv[(r, c)];
                }
            }
        }
    }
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
            let ua = inv_t[(a, k)].abs();
            if ua > 0.0 && l.effort / ua < torque {
                torque = l.effort / ua;
                torque_actuator = Some(aj);
            }
        }
        out.push(ImpliedJointLimit { joint: j, speed, speed_actuator, torque, torque_actuator });
    }
    Ok(out)
}

/// A trajectory mapped into actuator space.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorTrajectory {
    /// Assembled full configurations, one per knot.
    pub q: Vec<DVector<f64>>,
    /// Actuator positions (joint values), one row per knot, columns [`Model::active_joints`].
    pub positions: Vec<DVector<f64>>,
    /// Actuator speeds `G_A q̇_I`, one row per knot.
    pub speeds: Vec<DVector<f64>>,
    /// Actuator efforts by inverse statics `G_A⁻ᵀ τ_I`, one row per effort sample.
    pub efforts: Vec<DVector<f64>>,
}

/// Maps a trajectory given in independent joints (positions and velocities per knot, efforts per
/// interval, each in [`Model::independent_joints`] order) into actuator space of `model`: assembles
/// every knot (warm-started from the previous one, so the branch is tracked from q = 0), and maps
/// velocities with `G_A` and efforts by inverse statics at the knot where each effort acts. This
/// is how a tree-abstraction plan is checked against the real actuators.
pub fn map_independent_trajectory(
    model: &Model,
    q_ind: &[DVector<f64>],
    v_ind: &[DVector<f64>],
    tau_ind: &[DVector<f64>],
) -> Result<ActuatorTrajectory, Error> {
    let settings = super::AssemblySettings::default();
    let mut data = model.create_data();
    let mut out =
        ActuatorTrajectory { q: vec![], positions: vec![], speeds: vec![], efforts: vec![] };
    let mut warm: Option<DVector<f64>> = None;
    for (k, qi) in q_ind.iter().enumerate() {
        let a = super::assemble(
            model,
            &mut data,
            qi.as_slice(),
            warm.as_ref().map(|w| w.as_slice()),
            &settings,
        )?;
        let map = compute_actuation_map(model, &mut data, a.q.as_slice())?;
        let pos = DVector::from_iterator(
            model.active_joints().len(),
            model.active_joints().iter().map(|&j| a.q[j]),
        );
        out.positions.push(pos);
        if let Some(v) = v_ind.get(k) {
            out.speeds.push(&map.g_act * v);
        }
        if let Some(t) = tau_ind.get(k) {
            out.efforts.push(map.actuator_efforts(model, t)?);
        }
        warm = Some(a.q.clone());
        out.q.push(a.q);
    }
    Ok(out)
}
