//! How an interior-point solve ended and what it returns.
//!
//! The entry point here is [`IpmResult`], with its [`IpmStatus`] and per-iteration
//! [`IpmIteration`] rows.

use serde::{Deserialize, Serialize};

/// How an interior-point solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IpmStatus {
    /// The scaled KKT error is below `tol` and the unscaled violation, dual infeasibility and
    /// complementarity below their tolerances.
    Solved,
    /// The KKT error stayed below `acceptable_tol` for `acceptable_iter` iterates.
    Acceptable,
    /// `max_iter` iterations without convergence.
    MaxIterations,
    /// `max_time` elapsed; the result is the best iterate so far.
    TimeLimit,
    /// The restoration phase converged to a point where the constraint violation is
    /// stationary but positive: no feasible point nearby.
    LocallyInfeasible,
    /// The restoration phase could not find a point acceptable to the filter.
    RestorationFailed,
    /// A callback failed or returned NaN/Inf at an accepted point, or the linear algebra
    /// failed (the log says which).
    NumericalError,
}

impl IpmStatus {
    /// True for [`IpmStatus::Solved`] and [`IpmStatus::Acceptable`].
    pub fn is_success(self) -> bool {
        matches!(self, Self::Solved | Self::Acceptable)
    }

    /// Snake-case name (as serialized).
    pub fn name(self) -> &'static str {
        match self {
            Self::Solved => "solved",
            Self::Acceptable => "acceptable",
            Self::MaxIterations => "max_iterations",
            Self::TimeLimit => "time_limit",
            Self::LocallyInfeasible => "locally_infeasible",
            Self::RestorationFailed => "restoration_failed",
            Self::NumericalError => "numerical_error",
        }
    }
}

/// One row of the iteration log: iterate `iter` and the step that produced it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IpmIteration {
    /// Iteration number (0 = starting point).
    pub iter: usize,
    /// Objective (unscaled).
    pub objective: f64,
    /// Scaled max constraint violation.
    pub inf_pr: f64,
    /// Scaled dual infeasibility.
    pub inf_du: f64,
    /// Barrier parameter.
    pub mu: f64,
    /// `‖dx‖∞` of the step that produced this iterate.
    pub step_norm: f64,
    /// Primal shift `δ_w` of that step.
    pub regularization: f64,
    /// Dual step length.
    pub alpha_dual: f64,
    /// Primal step length.
    pub alpha_primal: f64,
    /// Line-search trials.
    pub trials: u32,
    /// The step came from the restoration phase.
    pub restoration: bool,
    /// The step was a second-order correction.
    pub soc: bool,
    /// Weight of the exact curvature beyond the backend's model in that step's Hessian (1:
    /// exact).
    pub curvature: f64,
    /// Seconds since the start.
    pub time: f64,
}

/// Wall time split of a solve, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct IpmTiming {
    /// Whole solve.
    pub total: f64,
    /// Function and first-derivative callbacks.
    pub evaluation: f64,
    /// The backend's per-iterate work (Hessian of the Lagrangian, structure of the KKT system).
    pub kkt_update: f64,
    /// Factorizations (all inertia-correction retries).
    pub factorization: f64,
    /// Back-substitutions.
    pub solve: f64,
    /// The longest single linear solve: the factorizations one step needed plus its first
    /// back-substitution.
    pub longest_linear_solve: f64,
}

/// The local infeasibility certificate of a [`IpmStatus::LocallyInfeasible`] solve, as checked
/// explicitly at the returned iterate (scaled problem; see [`crate::ipm`], "Restoration").
///
/// With `y` the multipliers of the relaxed rows divided by the restoration's penalty `ρ` (set
/// to `sign(c_i)` on every row violated by more than `sign_threshold`, clipped to `[−1, 1]` on
/// the others; free on the rows that are not relaxed), `r = J̃ᵀ y` is a (Clarke) gradient of
/// the l1 violation `Σ |c̃_i|`, and `stationarity = ‖x − P(x − r)‖∞` (`P`: projection on the
/// bounds) is zero exactly at a first-order stationary point of that violation within the
/// bounds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IpmInfeasibility {
    /// `‖x − P(x − J̃ᵀ y)‖∞` (dimensionless: the violation's gradient is normalized by `ρ`).
    pub stationarity: f64,
    /// The tolerance it passed (`RestorationSettings::stationarity_tol`).
    pub stationarity_tol: f64,
    /// Scaled l1 violation `Σ |c̃_i|` at the iterate.
    pub violation_l1: f64,
    /// Max unscaled constraint residual at the iterate.
    pub violation_max: f64,
    /// Rows violated by more than `sign_threshold` (scaled).
    pub violated_rows: usize,
    /// Scaled residual above which a row counts as violated.
    pub sign_threshold: f64,
}

/// Counts of the work done.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct IpmCounts {
    /// Objective + constraint evaluations.
    pub functions: usize,
    /// Gradient + Jacobian evaluations.
    pub derivatives: usize,
    /// Factorizations (including inertia-correction retries).
    pub factorizations: usize,
    /// Back-substitutions.
    pub solves: usize,
    /// Iterations spent in the restoration phase.
    pub restoration_iterations: usize,
}

/// The result of a solve: always the best iterate found, whatever the status.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IpmResult {
    /// How the solve ended.
    pub status: IpmStatus,
    /// A sentence on why it ended (for the log and summaries).
    pub message: String,
    /// The returned iterate (length n): the last on success and for `locally_infeasible`,
    /// otherwise the best (smallest KKT error among the nearly feasible, else least violation).
    pub x: Vec<f64>,
    /// Constraint multipliers (length m, unscaled; Lagrangian `f + λᵀg + zᵀx`).
    pub lambda: Vec<f64>,
    /// Net bound multipliers (length n, unscaled; positive at the upper bound).
    pub z: Vec<f64>,
    /// Objective at `x` (unscaled).
    pub objective: f64,
    /// Max |g(x) − g_l| at `x` (unscaled).
    pub constraint_violation: f64,
    /// Scaled max constraint violation at `x`.
    pub inf_pr: f64,
    /// Scaled dual infeasibility at `x`.
    pub inf_du: f64,
    /// Scaled complementarity at `x` (μ = 0).
    pub inf_co: f64,
    /// Iterations taken (restoration iterations included).
    pub iterations: usize,
    /// One row per iterate.
    pub stats: Vec<IpmIteration>,
    /// Wall-time split.
    pub timing: IpmTiming,
    /// Work counts.
    pub counts: IpmCounts,
    /// Objective scale factor.
    pub objective_scale: f64,
    /// The checked certificate of a [`IpmStatus::LocallyInfeasible`] end (`None` otherwise).
    pub infeasibility: Option<IpmInfeasibility>,
}
