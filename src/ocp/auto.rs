//! The automatic choice of the NLP solver ([`super::NlpSolver::Auto`], the default): the
//! Gauss-Newton SQP first, the interior point when the SQP stalls or fails.
//!
//! The entry point here is [`StallWatch`], the SQP's progress callback that stops a solve which
//! no longer makes progress; [`handover`] decides from the SQP's status whether the interior
//! point takes over. [`super::solve_problem`] runs both and records every run ([`SolverRun`]).
//!
//! Why this order: where the actuator limits bind on a small part of the horizon (every RH5
//! lift measured, the hybrid arm at its file's limits) the SQP converges in fewer iterations
//! and less time than the interior point; where they bind on most of it (the hybrid arm with
//! the elbow force limit at 150 N or lower) the Gauss-Newton Hessian misses the dynamics
//! curvature and the SQP stalls (hundreds of iterations at a KKT error that no longer falls),
//! while the interior point with the exact Hessian converges (README, "Where the Gauss-Newton
//! SQP is weak"). The watch stops such an SQP after a few iterations without progress, so the
//! hand-over costs little.

use super::status::SolveStatus;
use crate::sqp::{IterationStats, SqpSettings};
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::sync::{Arc, Mutex};

/// Parameters of [`StallWatch`].
#[derive(Clone, Debug, PartialEq)]
pub struct StallSettings {
    /// Iterations over which the KKT error must fall. Default 5.
    pub window: usize,
    /// The best KKT error of the last `window` iterations must be below this fraction of the
    /// best one before them. Default 0.5.
    pub factor: f64,
    /// The watch stops the SQP at this iteration (its own `max_iter`, if smaller, ends it
    /// `max_iterations` without a hand-over). Default 100.
    pub max_iter: usize,
    /// Hand over also after the SQP's own iteration limit (`max_iterations`): the limit is then
    /// per solver run, as in a study's budgets. Default `false` (the limit ends the solve).
    pub after_iteration_limit: bool,
    /// Where the interior point starts. Default [`HandoverStart::BestIterateWarm`] with
    /// `mu_init` `1e-4` and `bound_push` `1e-6`.
    pub start: HandoverStart,
}

impl Default for StallSettings {
    fn default() -> Self {
        Self {
            window: 5,
            factor: 0.5,
            max_iter: 100,
            after_iteration_limit: false,
            start: HandoverStart::BestIterateWarm { mu_init: 1e-4, bound_push: 1e-6 },
        }
    }
}

impl HandoverStart {
    /// Where the interior point starts, for the log.
    pub fn describe(&self) -> String {
        match self {
            Self::Guess => "from the SQP's start".into(),
            Self::BestIterate => "from the SQP's best iterate".into(),
            Self::BestIterateWarm { mu_init, bound_push } => format!(
                "from the SQP's best iterate and multipliers, mu_init {mu_init:e}, bound_push \
                 {bound_push:e}"
            ),
        }
    }
}

/// The start of the interior point after the SQP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HandoverStart {
    /// The SQP's start (the default guess or the warm start).
    Guess,
    /// The SQP's best iterate, with the interior point's own initial multipliers.
    BestIterate,
    /// The SQP's best iterate and multipliers, with this initial barrier parameter and bound
    /// push.
    BestIterateWarm {
        /// Initial barrier parameter.
        mu_init: f64,
        /// `bound_push` and `bound_frac`.
        bound_push: f64,
    },
}

/// Watches the SQP's iterations ([`crate::sqp::Solver::set_progress_callback`]) and stops a
/// solve that stalls: its KKT error `E = max(inf_pr / tol_primal, inf_du / tol_dual)` (scaled,
/// as the SQP measures it) has not fallen to [`StallSettings::factor`] of its best value within
/// [`StallSettings::window`] iterations, or it reached [`StallSettings::max_iter`]. The reason
/// is kept for the log and `summary.json` ([`StallWatch::reason_handle`]).
pub struct StallWatch {
    settings: StallSettings,
    tol_primal: f64,
    tol_dual: f64,
    /// KKT error of every iterate so far.
    errors: Vec<f64>,
    reason: Arc<Mutex<Option<String>>>,
}

impl StallWatch {
    /// A watch for an SQP with `sqp`'s tolerances.
    pub fn new(settings: StallSettings, sqp: &SqpSettings) -> Self {
        Self {
            settings,
            tol_primal: sqp.tol_primal,
            tol_dual: sqp.tol_dual,
            errors: Vec::new(),
            reason: Arc::new(Mutex::new(None)),
        }
    }

    /// Where the reason for a stop will be (shared with the callback).
    pub fn reason_handle(&self) -> Arc<Mutex<Option<String>>> {
        Arc::clone(&self.reason)
    }

    /// The KKT error of `row`.
    fn error(&self, row: &IterationStats) -> f64 {
        let e = (row.inf_pr / self.tol_primal).max(row.inf_du / self.tol_dual);
        if e.is_nan() {
            f64::INFINITY
        } else {
            e
        }
    }

    /// Takes iterate `row`; `Break` stops the SQP (the reason is stored).
    pub fn observe(&mut self, row: &IterationStats) -> ControlFlow<()> {
        let e = self.error(row);
        self.errors.push(e);
        let why = self.stalled(row.iter);
        match why {
            Some(why) => {
                if let Ok(mut r) = self.reason.lock() {
                    *r = Some(why);
                }
                ControlFlow::Break(())
            }
            None => ControlFlow::Continue(()),
        }
    }

    /// Why the SQP stops at iteration `iter`, if it does.
    fn stalled(&self, iter: usize) -> Option<String> {
        let s = &self.settings;
        if iter >= s.max_iter {
            return Some(format!("the SQP did not converge in {iter} iterations"));
        }
        let n = self.errors.len();
        if n <= s.window {
            return None;
        }
        let (before, window) = self.errors.split_at(n - s.window);
        let best_before = before.iter().copied().fold(f64::INFINITY, f64::min);
        let best_window = window.iter().copied().fold(f64::INFINITY, f64::min);
        (best_window > s.factor * best_before).then(|| {
            format!(
                "the SQP stalled: its KKT error (scaled, over the tolerances) fell only from \
                 {best_before:.3e} to {best_window:.3e} in the last {} iterations (iteration \
                 {iter})",
                s.window
            )
        })
    }
}

/// Does the interior point take over from an SQP solve that ended with `status` (with
/// `after_iteration_limit`: [`StallSettings::after_iteration_limit`])? Not after
/// a success (`solved`, or `acceptable_solved` by the caller's acceptable tolerances: with the
/// default settings the watch's window, 5, is shorter than `acceptable_iter`, 10, so a stall
/// at acceptable tolerances is stopped first), the caller's iteration or wall-time limit (the
/// budget is spent) or a local infeasibility (the violation is stationary: a verdict on the
/// problem, not on the solver); after anything else (the watch's stop, a failed QP or line
/// search, a numerical error).
pub fn handover(status: SolveStatus, after_iteration_limit: bool) -> bool {
    if status == SolveStatus::MaxIterations {
        return after_iteration_limit;
    }
    !matches!(
        status,
        SolveStatus::Solved
            | SolveStatus::AcceptableSolved
            | SolveStatus::TimeLimit
            | SolveStatus::MaxIterations
            | SolveStatus::LocallyInfeasible
    )
}

/// One run of an NLP solver within a solve (`summary.json`: `solver.runs`, in order).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverRun {
    /// `sqp` or `ipm`.
    pub solver: String,
    /// How the run ended.
    pub status: SolveStatus,
    /// Its iterations.
    pub iterations: usize,
    /// Its wall time (s).
    pub wall_time_s: f64,
    /// Its longest single linear solve (s).
    pub longest_linear_solve_s: f64,
    /// Why the next run started (the stall watch's reason or the status), if one did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub handed_over: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(iter: usize, inf_pr: f64) -> IterationStats {
        IterationStats {
            iter,
            objective: 1.0,
            inf_pr,
            inf_du: 0.0,
            inf_co: 0.0,
            step_norm: 0.0,
            alpha: 1.0,
            qp_iterations: 1,
            penalty: 1.0,
            regularization: 0.0,
            elastic: false,
            soc: false,
            trials: 1,
            time: 0.0,
        }
    }

    /// A KKT error that halves every iteration is never stopped; one that stops falling is
    /// stopped exactly `window` iterations after its best value, with the reason stored.
    #[test]
    fn stops_a_stall_and_not_a_converging_solve() {
        let sqp = SqpSettings::default();
        let settings = StallSettings { window: 5, ..Default::default() };
        let mut w = StallWatch::new(settings.clone(), &sqp);
        for k in 0..40 {
            assert!(w.observe(&row(k, 1e3 * 0.5f64.powi(k as i32))).is_continue(), "{k}");
        }
        let mut w = StallWatch::new(settings, &sqp);
        let reason = w.reason_handle();
        let mut stop = None;
        for k in 0..40 {
            let e = if k < 8 { 1e3 * 0.1f64.powi(k as i32) } else { 9e-5 };
            if w.observe(&row(k, e)).is_break() {
                stop = Some(k);
                break;
            }
        }
        // Best at k = 7 (1e-4); iterations 8..=12 do not halve it.
        assert_eq!(stop, Some(12));
        let why = reason.lock().unwrap().clone().unwrap();
        assert!(why.contains("stalled"), "{why}");
    }

    /// The iteration cap stops the watch's SQP even while it progresses.
    #[test]
    fn caps_the_iterations() {
        let sqp = SqpSettings::default();
        let mut w = StallWatch::new(StallSettings { max_iter: 3, ..Default::default() }, &sqp);
        let stops: Vec<bool> =
            (0..4).map(|k| w.observe(&row(k, 0.5f64.powi(k as i32))).is_break()).collect();
        assert_eq!(stops, [false, false, false, true]);
    }

    #[test]
    fn hands_over_after_failures_only() {
        assert!(!handover(SolveStatus::Solved, true));
        assert!(!handover(SolveStatus::TimeLimit, true));
        assert!(!handover(SolveStatus::LocallyInfeasible, true));
        assert!(!handover(SolveStatus::AcceptableSolved, true));
        assert!(!handover(SolveStatus::MaxIterations, false));
        assert!(handover(SolveStatus::MaxIterations, true));
        for s in [
            SolveStatus::UserStop,
            SolveStatus::QpFailed,
            SolveStatus::LineSearchFailed,
            SolveStatus::NumericalError,
        ] {
            assert!(handover(s, false), "{s}");
        }
    }
}
