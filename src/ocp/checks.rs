//! Checks of a resolved problem at its start, before any solve: the mass matrix is regular there,
//! and the actuators can hold the start against gravity within a margin. Problems that fail them
//! (a massless URDF, gravity of 1e6 m/s², a payload of 1e6 kg) would otherwise run to the
//! iteration limit and end with a misleading verdict.
//!
//! The entry point here is [`check_start`]; [`super::solve_problem`] calls it before transcribing.

use super::guess::static_efforts;
use super::problem::LiftProblem;
use crate::algorithms::crba;
use crate::model::JointKind;
use crate::Error;

/// Largest ratio of the effort that holds the start still against gravity to the effort limit
/// that [`check_start`] accepts (10: a lift can start by accelerating downward, but an actuator
/// ten times too weak to hold the start cannot lift anything).
pub const MAX_STATIC_RATIO: f64 = 10.0;

/// A pivot of the mass matrix's LDLᵀ below this fraction of its largest diagonal entry is zero
/// (RH5v2's smallest, on its wrist links, is about 2e-6).
pub const MASS_PIVOT_TOLERANCE: f64 = 1e-10;

/// Why a problem cannot start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StartError {
    /// The model has no mass at all.
    #[error(
        "the mass matrix at the start is zero: the URDF `{urdf}` gives no link a mass (and \
         payloads add none), so the dynamics are singular; give the links <inertial> elements"
    )]
    Massless {
        /// The URDF.
        urdf: String,
    },
    /// The mass matrix has an entry that is not finite (an overflow of absurd values).
    #[error(
        "the mass matrix at the start is not finite in the row of joint `{joint}` ({value}): a \
         mass, inertia or length of the URDF `{urdf}` or a payload is not finite or so large \
         that the dynamics overflow"
    )]
    NonFiniteMass {
        /// The joint of the first row with a non-finite entry.
        joint: String,
        /// The entry.
        value: f64,
        /// The URDF.
        urdf: String,
    },
    /// The mass matrix is singular or ill-conditioned at the start.
    #[error(
        "the mass matrix at the start is singular or ill-conditioned: the pivot of joint \
         `{joint}` is {pivot:.3e}, below {MASS_PIVOT_TOLERANCE:e} times the largest diagonal \
         entry {max:.3e}. Either the links it moves carry no mass or inertia of their own (give \
         them some in the URDF `{urdf}`), or other masses, inertias, lengths or payload offsets \
         are absurdly large"
    )]
    SingularMass {
        /// The joint whose pivot vanishes.
        joint: String,
        /// Its LDLᵀ pivot.
        pivot: f64,
        /// The largest diagonal entry of the mass matrix.
        max: f64,
        /// The URDF.
        urdf: String,
    },
    /// An actuator is far too weak to hold the start against gravity.
    #[error(
        "the start cannot be held against gravity: `{actuator}` needs {needed:.4e} {unit} there, \
         {ratio:.3e} times its limit {limit:.3} {unit} (more than {MAX_STATIC_RATIO} times); check \
         gravity {gravity:?} m/s² and the payloads ({payloads})"
    )]
    CannotHold {
        /// The actuator.
        actuator: String,
        /// The static effort it needs (N or N m).
        needed: f64,
        /// Its effort limit.
        limit: f64,
        /// `needed / limit`.
        ratio: f64,
        /// `N` or `N m`.
        unit: &'static str,
        /// The model's gravity (m/s²).
        gravity: [f64; 3],
        /// The payloads, as `mass kg on frame`.
        payloads: String,
    },
}

/// Checks `problem` at its start (see the module documentation).
pub fn check_start(problem: &LiftProblem) -> Result<(), Error> {
    check_mass_matrix(problem)?;
    check_static_efforts(problem)
}

/// The mass matrix at `q0` is regular: every pivot of its LDLᵀ (in joint order) is above
/// [`MASS_PIVOT_TOLERANCE`] times its largest diagonal entry.
fn check_mass_matrix(problem: &LiftProblem) -> Result<(), Error> {
    let model = &problem.model;
    let mut data = model.create_data();
    let mut m = crba(model, &mut data, problem.q0.as_slice())?.clone();
    let urdf = problem.source.urdf.clone();
    let n = m.nrows();
    let non_finite =
        (0..n).flat_map(|r| (0..n).map(move |c| (r, c))).find(|&rc| !m[rc].is_finite());
    if let Some((r, c)) = non_finite {
        let joint = model.joints()[r].name.clone();
        return Err(Box::new(StartError::NonFiniteMass { joint, value: m[(r, c)], urdf }).into());
    }
    let max = m.diagonal().iter().copied().fold(0.0, f64::max);
    // Every entry is finite here.
    if max <= 0.0 {
        return Err(Box::new(StartError::Massless { urdf }).into());
    }
    for i in 0..n {
        let pivot = m[(i, i)];
        if pivot.is_nan() || pivot <= MASS_PIVOT_TOLERANCE * max {
            let joint = model.joints()[i].name.clone();
            return Err(Box::new(StartError::SingularMass { joint, pivot, max, urdf }).into());
        }
        for r in i + 1..n {
            let f = m[(r, i)] / pivot;
            if f != 0.0 {
                for c in i + 1..=r {
                    m[(r, c)] -= f * m[(c, i)];
                }
            }
        }
    }
    Ok(())
}

/// Every actuator's effort that holds `q0` still against gravity is within
/// [`MAX_STATIC_RATIO`] times its limit.
fn check_static_efforts(problem: &LiftProblem) -> Result<(), Error> {
    let (u, _) = static_efforts(problem)?;
    let model = &problem.model;
    let b = &problem.bounds;
    for (a, &j) in model.active_joints().iter().enumerate() {
        let limit = b.u_upper[a].min(-b.u_lower[a]);
        if !(limit.is_finite() && limit > 0.0) {
            continue;
        }
        let ratio = u[a].abs() / limit;
        if ratio > MAX_STATIC_RATIO || ratio.is_nan() {
            let joint = &model.joints()[j];
            let payloads = problem
                .source
                .payloads
                .iter()
                .map(|p| format!("{} kg on {}", p.mass, p.frame))
                .collect::<Vec<_>>()
                .join(", ");
            return Err(Box::new(StartError::CannotHold {
                actuator: joint.name.clone(),
                needed: u[a].abs(),
                limit,
                ratio,
                unit: if joint.kind == JointKind::Prismatic { "N" } else { "N m" },
                gravity: problem.source.gravity,
                payloads: if payloads.is_empty() { "none".into() } else { payloads },
            })
            .into());
        }
    }
    Ok(())
}
