//! Payload continuation: a lift whose start the actuators cannot hold still is first solved with
//! a lighter payload, and that plan warm-starts the real one.
//!
//! The entry point here is [`plan`], which [`super::solve_problem`] calls when it starts from the
//! default guess (with the default solver after a direct attempt that stalled or failed,
//! [`super::StallSettings::direct_first`]). The default guess holds the start still with the gravity-compensating efforts
//! ([`super::static_efforts`]); when they exceed an effort limit (heavy payloads on RH5:
//! the elbows and the torso from about 20 kg per hand) the guess is far from any plan within the
//! limits, and the Gauss-Newton steps from it diverge (issue 12: 20 kg per hand ended
//! `qp_failed` after 32 iterations, 25 kg after 27). The static efforts are affine in the payload
//! masses (gravity loads are linear in mass, the actuation map does not depend on it), so the
//! largest common scale `s` of the payload masses at which every hold effort is within
//! [`HOLD_FRACTION`] of its limit is exact. That problem starts from a guess inside the limits;
//! its plan, at the limits where they bind, is the start of the real solve (measured: 20 kg per
//! hand from the 7.5 kg plan in 18 SQP iterations, 25 kg in 22).

use super::guess::static_efforts;
use super::problem::LiftProblem;
use super::status::SolveStatus;
use crate::model::Payload;
use crate::Error;
use serde::{Deserialize, Serialize};

/// The lighter problem's hold efforts are at most this fraction of their limits.
pub const HOLD_FRACTION: f64 = 0.8;

/// The continuation's first stage: the problem at lighter payloads, and why.
pub struct ContinuationPlan {
    /// The problem with the payloads scaled by [`ContinuationPlan::scale`].
    pub light: LiftProblem,
    /// The common scale of the payload masses (0 ≤ scale < 1).
    pub scale: f64,
    /// The actuator whose hold effort exceeds its limit most at the real payloads.
    pub actuator: String,
    /// Its hold effort over its limit at the real payloads (> 1).
    pub ratio: f64,
}

impl ContinuationPlan {
    /// One line for the log and `summary.json`.
    pub fn describe(&self, problem: &LiftProblem) -> String {
        let masses = |p: &LiftProblem| {
            p.source().payloads.iter().map(|p| format!("{:.3} kg", p.mass)).collect::<Vec<_>>()
        };
        format!(
            "payload continuation: the start cannot be held still within the limits ({} needs \
             {:.2}x its effort limit at payloads [{}]); solving at payloads [{}] (scale {:.3}) \
             first and warm-starting from that plan",
            self.actuator,
            self.ratio,
            masses(problem).join(", "),
            masses(&self.light).join(", "),
            self.scale,
        )
    }
}

/// What the continuation's first stage did (`summary.json`: `solver.continuation`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContinuationRecord {
    /// The log line ([`ContinuationPlan::describe`]).
    pub note: String,
    /// The common scale of the payload masses in the first stage.
    pub scale: f64,
    /// The actuator whose hold effort exceeds its limit most at the real payloads.
    pub actuator: String,
    /// Its hold effort over its limit at the real payloads.
    pub hold_ratio: f64,
    /// How the first stage ended.
    pub light_status: SolveStatus,
    /// Its iterations.
    pub light_iterations: usize,
    /// Its wall time (s).
    pub light_wall_time_s: f64,
    /// Its longest single linear solve (s).
    pub light_longest_linear_solve_s: f64,
    /// Its solver runs ([`super::auto::SolverRun`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub light_runs: Vec<super::auto::SolverRun>,
    /// The runs of the direct attempt before the continuation
    /// ([`super::StallSettings::direct_first`]), if one was made.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub direct_runs: Vec<super::auto::SolverRun>,
}

/// Largest hold effort over its limit, and the actuator (its joint's name) where it is.
fn hold_ratio(problem: &LiftProblem) -> Result<(f64, String), Error> {
    let (u, _) = static_efforts(problem)?;
    let b = problem.bounds();
    let model = problem.model();
    let mut worst = (0.0, String::new());
    for (a, &j) in model.active_joints().iter().enumerate() {
        let (Some(&lo), Some(&hi), Some(&ua)) = (b.u_lower.get(a), b.u_upper.get(a), u.get(a))
        else {
            continue;
        };
        let limit = hi.min(-lo);
        if !(limit.is_finite() && limit > 0.0) {
            continue;
        }
        let ratio = ua.abs() / limit;
        if ratio > worst.0 {
            let name =
                model.joints().get(j).map_or_else(|| format!("actuator {a}"), |j| j.name.clone());
            worst = (ratio, name);
        }
    }
    Ok(worst)
}

/// The payloads of `problem` with every mass scaled by `scale`.
fn scaled(problem: &LiftProblem, scale: f64) -> Vec<Payload> {
    let mut payloads = problem.source().payloads.clone();
    for p in &mut payloads {
        p.mass *= scale;
    }
    payloads
}

/// The largest common scale `s` of `problem`'s payload masses such that for every scale in
/// `[0, s]` every effort holding the start still against gravity ([`static_efforts`]) is within
/// `fraction` of its limit: exact, since the hold efforts are affine in the payload masses.
/// `None` when even without payloads an effort exceeds that; infinite when no effort grows with
/// the payloads.
pub fn hold_scale(problem: &LiftProblem, fraction: f64) -> Result<Option<f64>, Error> {
    let empty = problem.with_payloads(scaled(problem, 0.0))?;
    let (u0, _) = static_efforts(&empty)?;
    let (u1, _) = static_efforts(problem)?;
    let b = problem.bounds();
    let mut scale = f64::INFINITY;
    let rows = b.u_lower.iter().zip(b.u_upper.iter()).zip(u0.iter().zip(u1.iter()));
    for ((&lo, &hi), (&e0, &e1)) in rows {
        let limit = hi.min(-lo);
        if !(limit.is_finite() && limit > 0.0) {
            continue;
        }
        let bound = fraction * limit;
        if e0.abs() > bound {
            return Ok(None);
        }
        // |e0 + s d| ≤ bound for s in [0, scale].
        let d = e1 - e0;
        let s = if d > 0.0 {
            (bound - e0) / d
        } else if d < 0.0 {
            (-bound - e0) / d
        } else {
            f64::INFINITY
        };
        scale = scale.min(s);
    }
    Ok(Some(scale))
}

/// Whether [`plan`] may plan a continuation: the problem has payloads and its start cannot be
/// held still within the effort limits. Cheap (one RNEA at the start, no problem is built);
/// `plan` can still return `None` (when even without payloads a hold effort is above
/// [`HOLD_FRACTION`] of its limit).
pub fn needed(problem: &LiftProblem) -> Result<bool, Error> {
    if problem.source().payloads.iter().all(|p| p.mass <= 0.0) {
        return Ok(false);
    }
    Ok(hold_ratio(problem)?.0 > 1.0)
}

/// The continuation's first stage, or `None` when the start can be held within the limits (or
/// cannot be held even without payloads: then no payload scale helps). It builds the problem
/// twice more (without payloads and at the lighter ones: 0.44 s on RH5 tree-lower, whose tree
/// limits are swept over the range of motion), so the default solver plans only after a direct
/// attempt that needs it ([`super::solve_problem`]).
pub fn plan(problem: &LiftProblem) -> Result<Option<ContinuationPlan>, Error> {
    if !needed(problem)? {
        return Ok(None);
    }
    let (ratio, actuator) = hold_ratio(problem)?;
    let scale = match hold_scale(problem, HOLD_FRACTION)? {
        Some(s) if s.is_finite() && s > 0.0 && s < 1.0 => s,
        _ => return Ok(None),
    };
    let light = problem.with_payloads(scaled(problem, scale))?;
    Ok(Some(ContinuationPlan { light, scale, actuator, ratio }))
}
