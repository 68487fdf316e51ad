//! The automatic choice of the NLP solver ([`super::NlpSolver::Auto`], the default): the
//! Gauss-Newton SQP first, the interior point when the SQP stalls or fails.
//!
//! The entry point here is [`StallWatch`], the SQP's progress callback that stops a solve which
//! no longer makes progress, or converges only linearly ([`LinearRate`]); [`handover`] decides
//! from the SQP's status whether the interior point takes over. [`super::solve_problem`] runs
//! both and records every run ([`SolverRun`]).
//!
//! Why this order: where the actuator limits bind on a small part of the horizon (every RH5
//! lift measured, the hybrid arm at its file's limits) the SQP converges in fewer iterations
//! and less time than the interior point; where they bind on most of it (the hybrid arm with
//! the elbow force limit at 150 N or lower) the Gauss-Newton Hessian misses the dynamics
//! curvature and the SQP stalls (hundreds of iterations at a KKT error that no longer falls),
//! while the interior point with the exact Hessian converges (README, "Where the Gauss-Newton
//! SQP is weak"). The watch stops such an SQP after a few iterations without progress, so the
//! hand-over costs little. Where the limits bind with large multipliers but the SQP still
//! converges, it converges linearly (RH5 tree-lower: the KKT error falls by 0.2-0.4 per
//! iteration, 20 iterations); the watch hands it to the interior point once the rate is
//! measured in the local phase (RH5 tree-lower: 7 SQP + 6 interior-point iterations).
//!
//! With a payload continuation planned ([`super::continuation`]) the real payloads are tried
//! directly first ([`StallSettings::direct_first`]): the hold-effort ratio does not tell which
//! starts diverge (RH5 tree-lower needs 1.79x an effort limit and converges directly, RH5 full
//! at 20 kg per hand 1.80x and diverges), the watch does, within about 5 iterations. A direct
//! attempt that stalls after reducing its KKT error below the start's (the start is in the
//! basin, the Gauss-Newton Hessian is what stalls) goes to the interior point instead
//! ([`StallSettings::direct_stall`], [`direct_handover`]); one whose best iterate is still its
//! start (diverging Gauss-Newton steps) falls back on the continuation.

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
    /// Hand a linearly converging SQP over too ([`LinearRate`]); `None`: only a stall or a
    /// failure. Default [`LinearRate::default`].
    pub linear: Option<LinearRate>,
    /// With a payload continuation planned ([`super::continuation`]), solve the real payloads
    /// from the default guess first and run the continuation only if that SQP stalls or fails
    /// (a linearly converging one goes to the interior point, as without continuation).
    /// Default `true` (measured: RH5 tree-lower 20 SQP iterations directly, 11 + 27 with the
    /// continuation first; README, "Where the Gauss-Newton SQP is weak").
    pub direct_first: bool,
    /// Where the interior point starts when the direct attempt ([`StallSettings::direct_first`])
    /// stalls after its KKT error fell below the start's (its best iterate is not the start);
    /// `None`: run the payload continuation then too, as after a direct attempt that diverges
    /// (whose best iterate is its start). Default [`HandoverStart::BestIterate`]: the stalled
    /// iterate with the interior point's own multipliers, `mu_init` and `bound_push` (its
    /// multipliers are not near the optimum's; measured on the hybrid arm at an elbow limit of
    /// 100 N, `sqp-solve solve` on the limits bench's copy: 9 SQP + 19 interior-point
    /// iterations, against 9 + 32 with [`StallSettings::start`]'s warm start at `mu_init` 1e-4
    /// and `bound_push` 1e-6, 9 + 21 with its multipliers at `bound_push` 1e-2, 9 + 30 from the
    /// guess, and 9 + 7 + 5 + 31 = 52 with the continuation).
    pub direct_stall: Option<HandoverStart>,
}

/// When a converging SQP goes to the interior point: over the last [`LinearRate::window`]
/// iterations, all with full steps (`alpha = 1`) and each changing the objective by at most
/// [`LinearRate::objective_change`] (relative to `max(1, |f|)`: the local phase, not the
/// globalization), each iteration cut the KKT error `E` (over the tolerances, as in
/// [`StallWatch`]) by a factor between [`LinearRate::rate`] and 1 (linear convergence, as the
/// Gauss-Newton Hessian gives where the multipliers of binding limits are large; a
/// superlinear one cuts it ever more), and at the window's mean rate `r` it would need more
/// than [`LinearRate::remaining`] iterations to reach `E = 1` (`ln E / ln(1/r)`). The interior
/// point with the exact Hessian converges superlinearly from such an iterate.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearRate {
    /// Iterations over which the rate is measured. Default 2 (measured against 3, `sqp-solve
    /// solve` on the limits bench's problems: the hybrid arm at 150 N 7 SQP + 4 interior-point
    /// iterations instead of 8 + 4, RH5 tree-lower 7 + 6 instead of 8 + 6, RH5 full at 20, 25 and
    /// 30 kg per hand 24, 25 and 23 iterations in all instead of 25, 25 and 26; the 15 kg lift,
    /// 12.5 kg per hand and the arm at 100 and 30 N unchanged; 1: tree-lower 6 + 8).
    pub window: usize,
    /// Smallest factor per iteration that counts as linear. Default 0.1.
    pub rate: f64,
    /// Predicted remaining SQP iterations above which the SQP hands over. Default 5.
    pub remaining: f64,
    /// Largest relative change of the objective per iteration in the window. Default `1e-2`.
    pub objective_change: f64,
}

impl Default for LinearRate {
    fn default() -> Self {
        Self { window: 2, rate: 0.1, remaining: 5.0, objective_change: 1e-2 }
    }
}

/// Why [`StallWatch`] stopped the SQP.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopKind {
    /// The KKT error stopped falling ([`StallSettings::window`], [`StallSettings::factor`]).
    Stalled,
    /// The SQP converges linearly ([`LinearRate`]).
    Linear,
    /// [`StallSettings::max_iter`].
    IterationCap,
}

/// A stop of [`StallWatch`]: its kind and the reason for the log.
#[derive(Clone, Debug, PartialEq)]
pub struct Stop {
    /// Which test stopped it.
    pub kind: StopKind,
    /// The reason, for the log and `summary.json`.
    pub why: String,
}

impl Default for StallSettings {
    fn default() -> Self {
        Self {
            window: 5,
            factor: 0.5,
            max_iter: 100,
            after_iteration_limit: false,
            start: HandoverStart::BestIterateWarm { mu_init: 1e-4, bound_push: 1e-6 },
            linear: Some(LinearRate::default()),
            direct_first: true,
            direct_stall: Some(HandoverStart::BestIterate),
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
    /// Step length of every iterate so far (that of the step to it).
    alphas: Vec<f64>,
    /// Objective of every iterate so far.
    objectives: Vec<f64>,
    reason: Arc<Mutex<Option<Stop>>>,
}

impl StallWatch {
    /// A watch for an SQP with `sqp`'s tolerances.
    pub fn new(settings: StallSettings, sqp: &SqpSettings) -> Self {
        Self {
            settings,
            tol_primal: sqp.tol_primal,
            tol_dual: sqp.tol_dual,
            errors: Vec::new(),
            alphas: Vec::new(),
            objectives: Vec::new(),
            reason: Arc::new(Mutex::new(None)),
        }
    }

    /// Where the reason for a stop will be (shared with the callback).
    pub fn reason_handle(&self) -> Arc<Mutex<Option<Stop>>> {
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
        self.alphas.push(row.alpha);
        self.objectives.push(row.objective);
        let why = self.stalled(row.iter).or_else(|| self.linear(row.iter));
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

    /// Why the SQP stops at iteration `iter` by the iteration cap or a stall, if it does.
    fn stalled(&self, iter: usize) -> Option<Stop> {
        let s = &self.settings;
        if iter >= s.max_iter {
            let why = format!("the SQP did not converge in {iter} iterations");
            return Some(Stop { kind: StopKind::IterationCap, why });
        }
        let n = self.errors.len();
        if n <= s.window {
            return None;
        }
        let (before, window) = self.errors.split_at(n - s.window);
        let best_before = before.iter().copied().fold(f64::INFINITY, f64::min);
        let best_window = window.iter().copied().fold(f64::INFINITY, f64::min);
        (best_window > s.factor * best_before).then(|| Stop {
            kind: StopKind::Stalled,
            why: format!(
                "the SQP stalled: its KKT error (scaled, over the tolerances) fell only from \
                 {best_before:.3e} to {best_window:.3e} in the last {} iterations (iteration \
                 {iter})",
                s.window
            ),
        })
    }

    /// Why the SQP stops at iteration `iter` by [`LinearRate`], if it does.
    fn linear(&self, iter: usize) -> Option<Stop> {
        let l = self.settings.linear.as_ref()?;
        let n = self.errors.len();
        if l.window == 0 || n <= l.window {
            return None;
        }
        let first = n - 1 - l.window;
        let (e, f) = (self.errors.get(first..)?, self.objectives.get(first..)?);
        let full = self.alphas.get(first + 1..)?.iter().all(|&a| a >= 1.0);
        let linear = e.windows(2).all(|p| p[1] < p[0] && p[1] >= l.rate * p[0]);
        let local =
            f.windows(2).all(|p| (p[1] - p[0]).abs() <= l.objective_change * p[1].abs().max(1.0));
        let (Some(&e0), Some(&e1)) = (e.first(), e.last()) else {
            return None;
        };
        if !(full && linear && local && e1 > 1.0 && e1.is_finite()) {
            return None;
        }
        let rate = (e1 / e0).powf(1.0 / l.window as f64);
        let remaining = e1.ln() / (1.0 / rate).ln();
        (remaining > l.remaining).then(|| Stop {
            kind: StopKind::Linear,
            why: format!(
                "the SQP converges linearly: with full steps its KKT error (scaled, over the \
                 tolerances) fell from {e0:.3e} to {e1:.3e} in the last {} iterations, a rate of \
                 {rate:.2} per iteration, about {remaining:.0} more iterations (iteration {iter})",
                l.window
            ),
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

/// Where the interior point starts after the direct attempt ([`StallSettings::direct_first`])
/// was stopped by the watch with `stop` (`None`: it ended by itself) and had its best iterate at
/// iteration `best_iteration`; `None`: no hand-over (the caller runs the payload continuation).
/// A linearly converging attempt goes over from [`StallSettings::start`], a stalled one whose
/// best iterate is not its start from [`StallSettings::direct_stall`].
pub fn direct_handover(
    settings: &StallSettings,
    stop: Option<StopKind>,
    best_iteration: usize,
) -> Option<HandoverStart> {
    match stop {
        Some(StopKind::Linear) => Some(settings.start),
        Some(StopKind::Stalled) if best_iteration > 0 => settings.direct_stall,
        _ => None,
    }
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

    /// A KKT error that halves every iteration is never stopped as a stall; one that stops
    /// falling is stopped exactly `window` iterations after its best value, with the reason
    /// stored.
    #[test]
    fn stops_a_stall_and_not_a_converging_solve() {
        let sqp = SqpSettings::default();
        let settings = StallSettings { window: 5, linear: None, ..Default::default() };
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
        assert_eq!(why.kind, StopKind::Stalled);
        assert!(why.why.contains("stalled"), "{}", why.why);
    }

    /// The first iteration at which the watch stops the errors `e` (inf_pr, tolerance 1e-8)
    /// reached with step lengths `alpha`, and the kind of stop.
    fn first_stop(e: &[f64], alpha: f64) -> Option<(usize, StopKind)> {
        first_stop_with(e, alpha, |_| 1.0)
    }

    /// [`first_stop`] with the objective `f(k)`.
    fn first_stop_with(
        e: &[f64],
        alpha: f64,
        f: impl Fn(usize) -> f64,
    ) -> Option<(usize, StopKind)> {
        let sqp = SqpSettings::default();
        let mut w = StallWatch::new(StallSettings::default(), &sqp);
        let reason = w.reason_handle();
        for (k, &e) in e.iter().enumerate() {
            let mut r = row(k, e);
            r.alpha = if k == 0 { f64::NAN } else { alpha };
            r.objective = f(k);
            if w.observe(&r).is_break() {
                return reason.lock().unwrap().as_ref().map(|s| (k, s.kind));
            }
        }
        None
    }

    /// A linear rate of 0.3 per iteration with full steps far from the tolerance is handed over
    /// as soon as the window is full; the same with damped steps or a changing objective, a
    /// quadratically converging error, and a linear one that is almost converged are not.
    #[test]
    fn hands_over_a_linearly_converging_sqp_only() {
        let linear: Vec<f64> = (0..30).map(|k| 1e-2 * 0.3f64.powi(k)).collect();
        let window = LinearRate::default().window;
        assert_eq!(first_stop(&linear, 1.0), Some((window, StopKind::Linear)));
        assert_eq!(first_stop(&linear, 0.5), None);
        assert_eq!(first_stop_with(&linear, 1.0, |k| 10.0 * 0.9f64.powi(k as i32)), None);
        // E = 1e6, 1e4, 1e0, 1e-8 (tolerance units): quadratic.
        let quadratic: Vec<f64> = (0..4).map(|k| 1e-2 * 1e-2f64.powi((1 << k) - 1)).collect();
        assert_eq!(first_stop(&quadratic, 1.0), None);
        // From E = 300 at rate 0.3: at most 2 more iterations after the window, fewer than 5.
        let near: Vec<f64> = (0..8).map(|k| 3e-6 * 0.3f64.powi(k)).collect();
        assert_eq!(first_stop(&near, 1.0), None);
    }

    /// The iteration cap stops the watch's SQP even while it progresses.
    #[test]
    fn caps_the_iterations() {
        let sqp = SqpSettings::default();
        // Without the rate test: errors halving with full steps are linear, and it would stop first.
        let settings = StallSettings { max_iter: 3, linear: None, ..Default::default() };
        let mut w = StallWatch::new(settings, &sqp);
        let stops: Vec<bool> =
            (0..4).map(|k| w.observe(&row(k, 0.5f64.powi(k as i32))).is_break()).collect();
        assert_eq!(stops, [false, false, false, true]);
    }

    /// The direct attempt goes to the interior point when linear (warm start) or stalled after
    /// progress (its own start); not when its best iterate is the start, nor at the cap.
    #[test]
    fn direct_attempt_hands_over_after_progress_only() {
        let s = StallSettings::default();
        assert_eq!(direct_handover(&s, Some(StopKind::Linear), 0), Some(s.start));
        assert_eq!(
            direct_handover(&s, Some(StopKind::Stalled), 8),
            Some(HandoverStart::BestIterate)
        );
        assert_eq!(direct_handover(&s, Some(StopKind::Stalled), 0), None);
        assert_eq!(direct_handover(&s, Some(StopKind::IterationCap), 8), None);
        assert_eq!(direct_handover(&s, None, 8), None);
        let off = StallSettings { direct_stall: None, ..Default::default() };
        assert_eq!(direct_handover(&off, Some(StopKind::Stalled), 8), None);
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
