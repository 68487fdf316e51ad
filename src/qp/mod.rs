//! Sparse convex QP backends behind one small trait.
//!
//! The entry point here is [`create_solver`]: it builds the backend chosen by [`QpBackend`] for a
//! [`SparseQp`] and returns it as a `Box<dyn QpSolver>`.
//!
//! # The problem
//!
//! ```text
//!   minimize    ½ xᵀ P x + qᵀ x
//!   subject to  l  ≤ A x ≤ u        (m rows; l_i = u_i is an equality)
//!               lb ≤  x  ≤ ub       (n variable bounds)
//! ```
//!
//! `P` (n × n) is given by its upper triangle in CSC and must be positive semidefinite; `A`
//! (m × n) is CSC. Bounds may be infinite: any value with `|v| >= `[`INFINITY`] counts as
//! infinite. The sparsity patterns of `P` and `A` and which bounds are finite (and which rows
//! are equalities) are fixed at [`QpSolver::setup`]; [`QpSolver::update_values`] then only
//! overwrites values, so factorization symbolics are reused.
//!
//! # Sign convention of the duals
//!
//! With `y` (length m) the multipliers of the rows and `z` (length n) those of the bounds, a
//! solution satisfies
//!
//! ```text
//!   P x + q + Aᵀ y + z = 0,
//! ```
//!
//! with `y_i >= 0` where the upper bound `u_i` is active, `y_i <= 0` where the lower bound `l_i`
//! is active and `y_i = 0` where neither is (same for `z` and `lb`, `ub`). This is the OSQP and
//! IPOPT/CasADi (`lam_g`, `lam_x`) convention.
//!
//! # Backends
//! - [`ClarabelQp`] (default): interior point; its symbolic KKT factorization is reused through
//!   Clarabel's data-updating API. No warm start (Clarabel computes its own initial point).
//! - `OsqpQp` (cargo feature `osqp`): ADMM with polishing, warm-started. Its C build needs
//!   `cmake`, and osqp-sys clones QDLDL from a git host at build time; on machines that reach
//!   only package registries run `scripts/fetch_qdldl.sh` first (it takes the same sources from
//!   the `qdldl` package on PyPI; `.cargo/config.toml` points the build at them).

#![allow(non_snake_case)]

pub mod clarabel;
mod csc;
pub mod lq;
pub mod ocp_ipm;
pub mod ocp_qp;
#[cfg(feature = "osqp")]
pub mod osqp;
mod riccati;
mod settings;

pub use clarabel::ClarabelQp;
pub use csc::CscMatrix;
#[cfg(feature = "osqp")]
pub use osqp::OsqpQp;
pub use riccati::{reset_riccati_counters, riccati_counters, RiccatiCounters};
pub use settings::{ClarabelLinearSolver, ClarabelOptions, OsqpOptions, QpSettings};

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Bounds with an absolute value at or above this are treated as infinite.
pub const INFINITY: f64 = 1e20;

/// True if `v` is a finite bound in the sense of [`INFINITY`].
#[inline]
pub fn is_finite_bound(v: f64) -> bool {
    v.abs() < INFINITY
}

/// A convex QP in the form of the [module documentation](self).
#[derive(Debug, Clone)]
pub struct SparseQp {
    /// Upper triangle of the Hessian `P` (n × n, positive semidefinite).
    pub P: CscMatrix,
    /// Linear cost (length n).
    pub q: Vec<f64>,
    /// Constraint matrix (m × n).
    pub A: CscMatrix,
    /// Lower bounds of `A x` (length m, may be `-inf`).
    pub l: Vec<f64>,
    /// Upper bounds of `A x` (length m, may be `+inf`).
    pub u: Vec<f64>,
    /// Lower bounds of `x` (length n, may be `-inf`).
    pub lb: Vec<f64>,
    /// Upper bounds of `x` (length n, may be `+inf`).
    pub ub: Vec<f64>,
}

impl SparseQp {
    /// A QP with the given patterns, zero values and infinite bounds.
    pub fn new(P: CscMatrix, A: CscMatrix) -> Self {
        let n = P.ncols;
        let m = A.nrows;
        Self {
            P,
            q: vec![0.0; n],
            A,
            l: vec![f64::NEG_INFINITY; m],
            u: vec![f64::INFINITY; m],
            lb: vec![f64::NEG_INFINITY; n],
            ub: vec![f64::INFINITY; n],
        }
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.P.ncols
    }

    /// Number of constraint rows.
    pub fn m(&self) -> usize {
        self.A.nrows
    }

    /// Checks dimensions, CSC invariants, that `P` is upper triangular, and that every bound
    /// pair is ordered and not NaN.
    pub fn check(&self) -> Result<(), QpError> {
        let n = self.n();
        let m = self.m();
        self.P.check("P")?;
        self.A.check("A")?;
        if self.P.nrows != n {
            return Err(QpError::Dimension { what: "P rows", expected: n, got: self.P.nrows });
        }
        if !self.P.is_upper_triangular() {
            return Err(QpError::Invalid {
                what: "P",
                detail: "has entries below the diagonal; give the upper triangle".into(),
            });
        }
        if self.A.ncols != n {
            return Err(QpError::Dimension { what: "A columns", expected: n, got: self.A.ncols });
        }
        for (what, len, expected) in [
            ("q", self.q.len(), n),
            ("lb", self.lb.len(), n),
            ("ub", self.ub.len(), n),
            ("l", self.l.len(), m),
            ("u", self.u.len(), m),
        ] {
            if len != expected {
                return Err(QpError::Dimension { what, expected, got: len });
            }
        }
        check_bounds("constraint row", &self.l, &self.u)?;
        check_bounds("variable", &self.lb, &self.ub)?;
        Ok(())
    }
}

fn check_bounds(what: &'static str, lo: &[f64], hi: &[f64]) -> Result<(), QpError> {
    for (i, (&a, &b)) in lo.iter().zip(hi).enumerate() {
        if a.is_nan() || b.is_nan() || a > b {
            return Err(QpError::Bounds { what, index: i, lower: a, upper: b });
        }
    }
    Ok(())
}

/// Which side(s) of a bound pair are present; fixed at setup.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BoundKind {
    /// Both infinite.
    Free,
    /// Only the lower bound is finite.
    Lower,
    /// Only the upper bound is finite.
    Upper,
    /// Both finite and different.
    Both,
    /// Both finite and equal.
    Equal,
}

impl BoundKind {
    pub(crate) fn of(lo: f64, hi: f64) -> Self {
        match (is_finite_bound(lo), is_finite_bound(hi)) {
            (false, false) => Self::Free,
            (true, false) => Self::Lower,
            (false, true) => Self::Upper,
            (true, true) if lo == hi => Self::Equal,
            (true, true) => Self::Both,
        }
    }

    pub(crate) fn has_lower(self) -> bool {
        matches!(self, Self::Lower | Self::Both)
    }

    pub(crate) fn has_upper(self) -> bool {
        matches!(self, Self::Upper | Self::Both)
    }
}

/// How a QP solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QpStatus {
    /// Solved to the requested tolerances.
    Solved,
    /// Solved to the backend's reduced tolerances; the solution is usable.
    AlmostSolved,
    /// The constraints are inconsistent (a certificate was found).
    PrimalInfeasible,
    /// The QP is unbounded below (for a PSD `P`: a recession direction exists).
    DualInfeasible,
    /// The backend's iteration limit was hit.
    MaxIterations,
    /// The backend's time limit was hit.
    MaxTime,
    /// The backend failed numerically.
    NumericalError,
}

impl QpStatus {
    /// True for [`QpStatus::Solved`] and [`QpStatus::AlmostSolved`].
    pub fn is_solved(self) -> bool {
        matches!(self, Self::Solved | Self::AlmostSolved)
    }
}

/// Primal and dual solution of the last solve (sign convention in the
/// [module documentation](self)).
#[derive(Debug, Clone, Copy)]
pub struct QpSolution<'a> {
    /// Primal solution (length n).
    pub x: &'a [f64],
    /// Multipliers of the rows of `A` (length m).
    pub y: &'a [f64],
    /// Multipliers of the variable bounds (length n).
    pub z: &'a [f64],
}

/// Statistics of the last solve.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct QpInfo {
    /// Iterations of the last solve (IPM or ADMM iterations).
    pub iterations: u32,
    /// Wall time of the last solve in seconds (backend-reported where available).
    pub solve_time: f64,
    /// Wall time of setup in seconds (symbolic analysis, scaling, first factorization where the
    /// backend does it there).
    pub setup_time: f64,
    /// Parts of the last solve's `solve_time`, for backends that reduce the QP first (the lift's
    /// structured backend, `ocp::reduction`; zero elsewhere): reduction to the stage QP,
    /// its interior-point solve, recovery of the full solution (s).
    pub reduce_time: f64,
    /// See [`QpInfo::reduce_time`].
    pub reduced_solve_time: f64,
    /// See [`QpInfo::reduce_time`].
    pub recover_time: f64,
}

/// Errors of QP setup and data updates (bad input, not how a solve ended).
#[derive(Debug, Error)]
pub enum QpError {
    /// A vector or matrix has the wrong size.
    #[error("QP: wrong size for {what}: expected {expected}, got {got}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Given size.
        got: usize,
    },
    /// A matrix or pattern is malformed.
    #[error("QP: invalid {what}: {detail}")]
    Invalid {
        /// Which argument.
        what: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// A bound pair is NaN or has `lower > upper`.
    #[error("QP: {what} {index} has bounds [{lower}, {upper}] (NaN or lower > upper)")]
    Bounds {
        /// "constraint row" or "variable".
        what: &'static str,
        /// Row or variable index.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// An update changed which bounds are finite or which rows are equalities.
    #[error(
        "QP: {what} {index} changed bound kind since setup (from {before} to {after}); \
         finite/infinite/equality structure is fixed at setup"
    )]
    BoundStructureChanged {
        /// "constraint row" or "variable".
        what: &'static str,
        /// Row or variable index.
        index: usize,
        /// Kind at setup.
        before: String,
        /// Kind now.
        after: String,
    },
    /// An update changed the sparsity pattern.
    #[error("QP: the pattern of {what} changed since setup (nnz {expected} at setup, {got} now)")]
    PatternChanged {
        /// "P" or "A".
        what: &'static str,
        /// Stored entries at setup.
        expected: usize,
        /// Stored entries now.
        got: usize,
    },
    /// The backend rejected the problem or its settings.
    #[error("QP backend {backend}: {detail}")]
    Backend {
        /// Backend name.
        backend: &'static str,
        /// The backend's message.
        detail: String,
    },
    /// The requested backend is not compiled in.
    #[error("QP backend {0} is not available: build with `--features {0}`")]
    Unavailable(&'static str),
}

/// A sparse convex QP solver.
///
/// Lifecycle: [`setup`](QpSolver::setup) once with the final patterns, then any number of
/// [`update_values`](QpSolver::update_values) + [`solve`](QpSolver::solve) rounds.
pub trait QpSolver {
    /// Analyses the problem (patterns, bound structure) and prepares the backend.
    fn setup(qp: &SparseQp, settings: &QpSettings) -> Result<Self, QpError>
    where
        Self: Sized;

    /// Overwrites all values (`P`, `q`, `A`, bounds) keeping the setup's patterns and bound
    /// structure; fails if they changed.
    fn update_values(&mut self, qp: &SparseQp) -> Result<(), QpError>;

    /// Overwrites `q` and the bounds only (matrices unchanged since the last update). The default
    /// calls [`update_values`](QpSolver::update_values).
    fn update_vectors(&mut self, qp: &SparseQp) -> Result<(), QpError> {
        self.update_values(qp)
    }

    /// Solves with the current values.
    fn solve(&mut self) -> QpStatus;

    /// Solution of the last [`solve`](QpSolver::solve) (meaningful when its status
    /// [`is_solved`](QpStatus::is_solved)).
    fn solution(&self) -> QpSolution<'_>;

    /// Statistics of the last solve.
    fn info(&self) -> QpInfo;

    /// Starting point for the next solve (`x` length n, `y` length m, `z` length n). The default
    /// ignores it (interior point methods choose their own start).
    fn warm_start(&mut self, _x: &[f64], _y: &[f64], _z: &[f64]) {}

    /// Wall-time limit in seconds for subsequent solves (default: ignored).
    fn set_time_limit(&mut self, _seconds: f64) {}

    /// Iteration limit for subsequent solves (`None`: the backend's own), below the backend's
    /// own; a solve stopped by it ends [`QpStatus::MaxIterations`] (default: ignored).
    fn set_iteration_limit(&mut self, _limit: Option<usize>) {}

    /// Backend name for logs.
    fn name(&self) -> &'static str;
}

/// Which QP backend to use (`backend = "clarabel" | "osqp"` in settings files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum QpBackend {
    /// Clarabel interior point (default).
    #[default]
    Clarabel,
    /// OSQP ADMM (cargo feature `osqp`).
    Osqp,
}

impl QpBackend {
    /// True if this backend is compiled in.
    pub fn is_available(self) -> bool {
        match self {
            Self::Clarabel => true,
            Self::Osqp => cfg!(feature = "osqp"),
        }
    }

    /// Lower-case name as in settings files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Clarabel => "clarabel",
            Self::Osqp => "osqp",
        }
    }
}

/// Sets up the chosen backend for `qp`.
pub fn create_solver(
    backend: QpBackend,
    qp: &SparseQp,
    settings: &QpSettings,
) -> Result<Box<dyn QpSolver>, QpError> {
    match backend {
        QpBackend::Clarabel => Ok(Box::new(ClarabelQp::setup(qp, settings)?)),
        #[cfg(feature = "osqp")]
        QpBackend::Osqp => Ok(Box::new(OsqpQp::setup(qp, settings)?)),
        #[cfg(not(feature = "osqp"))]
        QpBackend::Osqp => Err(QpError::Unavailable("osqp")),
    }
}

/// Triplets of a row-expanded constraint matrix: used by backends that stack `A` with extra rows
/// (bounds). `src[k]` is the index in the source `nzval` (or `usize::MAX` for a constant entry
/// with value `sign[k]`), and the stored value is `sign[k] * source[src[k]]`.
#[derive(Debug, Clone, Default)]
pub(crate) struct StackedMap {
    pub(crate) src: Vec<usize>,
    pub(crate) sign: Vec<f64>,
}

impl StackedMap {
    /// Writes `out[k] = sign[k] * src_vals[src[k]]` for mapped entries; constants untouched.
    pub(crate) fn apply(&self, src_vals: &[f64], out: &mut [f64]) {
        for (k, (&s, &g)) in self.src.iter().zip(&self.sign).enumerate() {
            if s != usize::MAX {
                out[k] = g * src_vals[s];
            }
        }
    }
}
