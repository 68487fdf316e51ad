//! How a solve ended and what it returns.
//!
//! The entry point here is [`SqpResult`], with its [`SqpStatus`] and per-iteration
//! [`IterationStats`].

use serde::{Deserialize, Serialize};

/// How an SQP solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SqpStatus {
    /// The scaled KKT residuals are below `tol_primal`, `tol_dual`, `tol_compl`.
    Solved,
    /// The acceptable tolerances held for `acceptable_iter` consecutive iterates, or held when
    /// the solver could make no further progress.
    AcceptableSolved,
    /// `max_iter` iterations without convergence.
    MaxIterations,
    /// The wall-time limit (`max_time`) elapsed (named `time_limit`, as the interior point's).
    TimeLimit,
    /// The iterates converged to a point where the l1 constraint violation is stationary but
    /// positive: no feasible point nearby.
    LocallyInfeasible,
    /// A callback failed or returned NaN/Inf at an accepted point (or at every trial point), or
    /// the Hessian could not be made positive definite.
    NumericalError,
    /// No step length satisfied the line search.
    LineSearchFailed,
    /// The QP subproblem (and its elastic fallback) could not be solved.
    QpFailed,
    /// The progress callback requested the stop.
    UserStop,
}

impl SqpStatus {
    /// True for [`SqpStatus::Solved`] and [`SqpStatus::AcceptableSolved`].
    pub fn is_success(self) -> bool {
        matches!(self, Self::Solved | Self::AcceptableSolved)
    }

    /// Snake-case name (as serialized).
    pub fn name(self) -> &'static str {
        match self {
            Self::Solved => "solved",
            Self::AcceptableSolved => "acceptable_solved",
            Self::MaxIterations => "max_iterations",
            Self::TimeLimit => "time_limit",
            Self::LocallyInfeasible => "locally_infeasible",
            Self::NumericalError => "numerical_error",
            Self::LineSearchFailed => "line_search_failed",
            Self::QpFailed => "qp_failed",
            Self::UserStop => "user_stop",
        }
    }
}

/// One row of the iteration log: iterate `iter` and the step that produced it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IterationStats {
    /// Iteration number (0 = starting point).
    pub iter: usize,
    /// Objective `f(x)` (unscaled).
    pub objective: f64,
    /// Scaled primal infeasibility (max constraint violation).
    pub inf_pr: f64,
    /// Scaled dual infeasibility.
    pub inf_du: f64,
    /// Scaled complementarity.
    pub inf_co: f64,
    /// `‖d‖∞` of the step that produced this iterate (0 for iteration 0).
    pub step_norm: f64,
    /// Step length `α` (0 for iteration 0).
    pub alpha: f64,
    /// QP iterations of that step (all QP solves of the iteration).
    pub qp_iterations: u32,
    /// Merit penalty `ν` used for that step.
    pub penalty: f64,
    /// Hessian shift `δ` used for that step.
    pub regularization: f64,
    /// The step came from the elastic QP.
    pub elastic: bool,
    /// The step was a second-order correction.
    pub soc: bool,
    /// Trial points evaluated by the line search.
    pub trials: u32,
    /// Wall time since the start of the solve, seconds.
    pub time: f64,
}

/// Wall time split of a solve, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Whole solve.
    pub total: f64,
    /// Problem callbacks (functions and derivatives).
    pub evaluation: f64,
    /// Hessian assembly and convexification (inertia tests).
    pub hessian: f64,
    /// QP value assembly and backend updates.
    pub qp_assembly: f64,
    /// QP backend setup (symbolic analysis), first iteration or first elastic step.
    pub qp_setup: f64,
    /// QP solves.
    pub qp_solve: f64,
    /// The longest single QP solve (main, elastic or second-order correction).
    #[serde(default)]
    pub longest_qp_solve: f64,
    /// The part of `qp_solve` spent reducing QPs to stage form and recovering their solutions
    /// (backends that report it in [`crate::qp::QpInfo::reduce_time`]).
    #[serde(default)]
    pub qp_reduction: f64,
}

/// Callback counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EvalCounts {
    /// Objective + constraint evaluations (one per point).
    pub functions: usize,
    /// Gradient + Jacobian evaluations.
    pub derivatives: usize,
    /// Hessian or least-squares evaluations.
    pub hessians: usize,
    /// QP solves (including elastic and second-order-correction QPs).
    pub qp_solves: usize,
}

/// The result of a solve: always the best iterate found, whatever the status.
///
/// "Best" is the accepted iterate with the smallest
/// `max(inf_pr / tol_primal, inf_du / tol_dual, inf_co / tol_compl)`; on success it is the last,
/// and for [`SqpStatus::LocallyInfeasible`] it is the last iterate (where the violation is
/// stationary).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SqpResult {
    /// How the solve ended.
    pub status: SqpStatus,
    /// Best iterate (length n).
    pub x: Vec<f64>,
    /// Constraint multipliers at `x` (length m, unscaled, sign convention of [`crate::nlp`]).
    pub lambda: Vec<f64>,
    /// Bound multipliers at `x` (length n, unscaled).
    pub z: Vec<f64>,
    /// `f(x)` (unscaled).
    pub objective: f64,
    /// Max violation of the constraint bounds at `x` (unscaled).
    pub constraint_violation: f64,
    /// Scaled primal infeasibility at `x`.
    pub inf_pr: f64,
    /// Scaled dual infeasibility at `x`.
    pub inf_du: f64,
    /// Scaled complementarity at `x`.
    pub inf_co: f64,
    /// SQP iterations taken.
    pub iterations: usize,
    /// Iteration number of `x`.
    pub best_iteration: usize,
    /// One row per iterate (iteration 0 = start).
    pub stats: Vec<IterationStats>,
    /// Wall-time split.
    pub timing: Timing,
    /// Callback and QP counts.
    pub counts: EvalCounts,
    /// Objective scale factor `s_f` (scaled objective = `s_f f`).
    pub objective_scale: f64,
}
