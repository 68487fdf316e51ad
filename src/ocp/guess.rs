//! Initial guesses: the start held still with gravity-compensating efforts, or a previous
//! solution.
//!
//! The entry point here is [`default_guess`]: q_k = q_0, v_k = 0, a_k = 0 at every knot; for the
//! full model the actuator efforts come from inverse statics at q_0 (`u = G_A⁻ᵀ Gᵀ g(q_0)`) and
//! the loop forces from the least-squares solution of `g(q_0) − Sᵀ u = J_cᵀ λ`; for the tree
//! abstraction `u = g(q_0)`. A warm start from a previous solution ([`from_trajectory`]) is
//! checked first ([`check_warm_start`]): its rows must match its name lists and hold finite
//! numbers.

use super::layout::Layout;
use super::problem::LiftProblem;
use super::sections::VariantKind;
use crate::algorithms::{compute_actuation_map, compute_loop_jacobian, rnea};
use crate::Error;
use nalgebra::DVector;

/// Why a warm start (`trajectory.json`) cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WarmStartError {
    /// A row has a different length from the name list that labels it.
    #[error("warm start: row {row} of `{field}` has {len} values, but `{names}` lists {expected}")]
    RowLength {
        /// `q`, `v`, `a`, `u` or `lambda`.
        field: &'static str,
        /// The row (knot or interval index).
        row: usize,
        /// Its length.
        len: usize,
        /// The name list that labels it.
        names: &'static str,
        /// The name list's length.
        expected: usize,
    },
    /// A field has the wrong number of rows.
    #[error("warm start: `{field}` has {got} rows, but {why}")]
    RowCount {
        /// The field.
        field: &'static str,
        /// Its number of rows.
        got: usize,
        /// What it should be.
        why: String,
    },
    /// A value is NaN or infinite.
    #[error(
        "warm start: `{field}` row {row}, entry {col} ({name}) is {value}, not a finite number"
    )]
    NonFinite {
        /// The field.
        field: &'static str,
        /// The row.
        row: usize,
        /// The entry in the row.
        col: usize,
        /// The name labelling the entry.
        name: String,
        /// The value.
        value: f64,
    },
    /// The interval length is not a positive number.
    #[error("warm start: `dt` = {0} s must be a finite number > 0")]
    Dt(f64),
    /// The trajectory shares no joint with the model.
    #[error("warm start from problem `{0}` shares no joint name with this model")]
    NoSharedJoint(String),
}

/// A field of a warm start, its rows, and the name list that labels them.
type Table<'a> = (&'static str, &'a [Vec<f64>], &'static str, &'a [String]);

/// Checks that a warm start's rows match its name lists (`q`, `v`, `a` by `joint_names`; `u` by
/// `actuator_names`; `lambda` by `constraint_names`), that `q`, `v` and `t` have one row per knot
/// and `a`, `u`, `lambda` one per interval, and that every number is finite.
pub fn check_warm_start(traj: &super::Trajectory) -> Result<(), WarmStartError> {
    if !(traj.dt.is_finite() && traj.dt > 0.0) {
        return Err(WarmStartError::Dt(traj.dt));
    }
    let knots = traj.q.len();
    if knots == 0 {
        return Err(WarmStartError::RowCount {
            field: "q",
            got: 0,
            why: "a trajectory has at least one knot".into(),
        });
    }
    let per_knot = [("v", traj.v.len()), ("t", traj.t.len())];
    for (field, got) in per_knot {
        if got != knots {
            return Err(WarmStartError::RowCount {
                field,
                got,
                why: format!("`q` has {knots} (one row per knot)"),
            });
        }
    }
    for (field, rows) in [("a", &traj.a), ("u", &traj.u), ("lambda", &traj.lambda)] {
        if rows.len() != knots - 1 {
            return Err(WarmStartError::RowCount {
                field,
                got: rows.len(),
                why: format!("`q` has {knots} knots, so {} intervals", knots - 1),
            });
        }
    }
    let tables: [Table; 5] = [
        ("q", &traj.q, "joint_names", &traj.joint_names),
        ("v", &traj.v, "joint_names", &traj.joint_names),
        ("a", &traj.a, "joint_names", &traj.joint_names),
        ("u", &traj.u, "actuator_names", &traj.actuator_names),
        ("lambda", &traj.lambda, "constraint_names", &traj.constraint_names),
    ];
    for (field, rows, names, labels) in tables {
        for (row, r) in rows.iter().enumerate() {
            if r.len() != labels.len() {
                return Err(WarmStartError::RowLength {
                    field,
                    row,
                    len: r.len(),
                    names,
                    expected: labels.len(),
                });
            }
            if let Some((col, &value)) = r.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                let name = labels.get(col).cloned().unwrap_or_default();
                return Err(WarmStartError::NonFinite { field, row, col, name, value });
            }
        }
    }
    if let Some((k, &value)) = traj.t.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(WarmStartError::NonFinite {
            field: "t",
            row: k,
            col: 0,
            name: "t".into(),
            value,
        });
    }
    Ok(())
}

/// Gravity-compensating actuator efforts and loop forces at the start configuration.
pub fn static_efforts(problem: &LiftProblem) -> Result<(DVector<f64>, DVector<f64>), Error> {
    let model = &problem.model;
    let mut data = model.create_data();
    let zero = vec![0.0; model.nv()];
    let g = rnea(model, &mut data, problem.q0.as_slice(), &zero, &zero)?.clone();
    match problem.variant {
        VariantKind::Tree => Ok((g, DVector::zeros(0))),
        VariantKind::Full => {
            let map = compute_actuation_map(model, &mut data, problem.q0.as_slice())?;
            let tau_i = map.g.transpose() * &g;
            let u = map.actuator_efforts(model, &tau_i)?;
            let mut rest = g.clone();
            for (a, &j) in model.active_joints().iter().enumerate() {
                rest[j] -= u[a];
            }
            let lambda = if model.n_loop_rows() > 0 {
                compute_loop_jacobian(model, &mut data, problem.q0.as_slice())?;
                let jt = data.loop_jacobian.transpose();
                jt.svd(true, true).solve(&rest, 1e-12).map_err(|e| {
                    crate::model::ModelError::InvalidOption { reason: e.to_string() }
                })?
            } else {
                DVector::zeros(0)
            };
            Ok((u, lambda))
        }
    }
}

/// The default initial point of the NLP (see the module documentation).
pub fn default_guess(problem: &LiftProblem, layout: &Layout) -> Result<Vec<f64>, Error> {
    let (u, lambda) = static_efforts(problem)?;
    let mut x = vec![0.0; layout.num_variables()];
    for k in 0..layout.n {
        x[layout.u(k)..layout.u(k) + layout.na].copy_from_slice(u.as_slice());
        x[layout.lambda(k)..layout.lambda(k) + layout.nc].copy_from_slice(lambda.as_slice());
        x[layout.q(k + 1)..layout.q(k + 1) + layout.nv].copy_from_slice(problem.q0.as_slice());
    }
    Ok(x)
}

/// Linear interpolation of rows `rows` (sampled every `dt_in` from t = 0) at time `t`; times past
/// the end hold the last row.
fn sample(rows: &[Vec<f64>], dt_in: f64, t: f64) -> Option<Vec<f64>> {
    let last = rows.len().checked_sub(1)?;
    let s = (t / dt_in).max(0.0);
    let i = (s.floor() as usize).min(last);
    let j = (i + 1).min(last);
    let w = if i == j { 0.0 } else { s - i as f64 };
    Some(rows[i].iter().zip(&rows[j]).map(|(a, b)| a + w * (b - a)).collect())
}

/// An initial point from a previous solution (`trajectory.json`): values matched by joint,
/// actuator and constraint name (names the trajectory lacks start at the default guess), resampled
/// in time when the number of intervals differs.
pub fn from_trajectory(
    problem: &LiftProblem,
    layout: &Layout,
    traj: &super::Trajectory,
) -> Result<Vec<f64>, Error> {
    check_warm_start(traj)?;
    let mut x = default_guess(problem, layout)?;
    let model = &problem.model;
    let pos = |names: &[String], name: &str| names.iter().position(|n| n == name);
    let joints: Vec<Option<usize>> =
        model.joints().iter().map(|j| pos(&traj.joint_names, &j.name)).collect();
    let acts: Vec<Option<usize>> = model
        .active_joints()
        .iter()
        .map(|&j| pos(&traj.actuator_names, &model.joints()[j].name))
        .collect();
    let rows: Vec<Option<usize>> =
        model.constraint_names().iter().map(|c| pos(&traj.constraint_names, c)).collect();
    if joints.iter().all(Option::is_none) {
        return Err(WarmStartError::NoSharedJoint(traj.problem.clone()).into());
    }
    let dt_in = traj.dt;
    for k in 0..layout.n {
        let t = k as f64 * problem.dt;
        let t1 = (k + 1) as f64 * problem.dt;
        let fill = |x: &mut [f64], start: usize, map: &[Option<usize>], src: &Option<Vec<f64>>| {
            if let Some(src) = src {
                for (i, m) in map.iter().enumerate() {
                    // `check_warm_start` made every row as long as its name list.
                    if let (Some(m), Some(slot)) = (m, x.get_mut(start + i)) {
                        *slot = src.get(*m).copied().unwrap_or(*slot);
                    }
                }
            }
        };
        fill(&mut x, layout.a(k), &joints, &sample(&traj.a, dt_in, t));
        fill(&mut x, layout.u(k), &acts, &sample(&traj.u, dt_in, t));
        fill(&mut x, layout.lambda(k), &rows, &sample(&traj.lambda, dt_in, t));
        fill(&mut x, layout.q(k + 1), &joints, &sample(&traj.q, dt_in, t1));
        fill(&mut x, layout.v(k + 1), &joints, &sample(&traj.v, dt_in, t1));
    }
    Ok(x)
}
