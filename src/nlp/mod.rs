//! Sparse nonlinear programs: the interface the SQP solver works on.
//!
//! The entry point here is the [`Nlp`] trait. A problem is
//!
//! ```text
//!   minimize    f(x)                    x ∈ Rⁿ
//!   subject to  g_l ≤ g(x) ≤ g_u        (m constraints; g_l,i = g_u,i is an equality)
//!               x_l ≤  x   ≤ x_u
//! ```
//!
//! Bounds may be infinite (`±f64::INFINITY`, or any value with `|v| >= 1e20`).
//!
//! # Sparse derivatives
//! Sparsity patterns are declared once as a list of `(row, col)` entries
//! ([`SparsityPattern`], 0-based, duplicates allowed and summed); the value callbacks then fill a
//! slice of values in the same order. The solver maps every entry to its slot in the QP matrices
//! at setup, so the per-iteration assembly is `O(nnz)`.
//! - Jacobian of `g`: `m × n`, [`Nlp::jacobian_pattern`] / [`Nlp::jacobian_values`].
//! - Hessian (optional): one triangle of a symmetric `n × n` matrix, [`Nlp::hessian_pattern`] /
//!   [`Nlp::hessian_values`]. Entries `(i, j)` and `(j, i)` denote the same element: give each
//!   off-diagonal element once (either triangle). With [`HessianKind::Lagrangian`] the values are
//!   those of `σ ∇²f(x) + Σᵢ λᵢ ∇²gᵢ(x)`; with [`HessianKind::GaussNewton`] they are a positive
//!   semidefinite approximation of `σ ∇²f(x)` and `λ` is ignored (constraint curvature dropped).
//! - Least-squares residuals (optional): if `f(x) = ½ Σₖ wₖ rₖ(x)² + (terms without curvature)`,
//!   the problem may give the residual Jacobian instead ([`Nlp::least_squares_pattern`] /
//!   [`Nlp::least_squares_values`]) and the solver forms `σ Jᵣᵀ W Jᵣ` itself
//!   (the SQP layer's `GaussNewtonPlan`).
//! - No second derivatives at all: the solver uses damped BFGS (dense; small problems only).
//!
//! # Multipliers
//! The Lagrangian is `L(x, λ, z) = f(x) + λᵀ g(x) + zᵀ x`, with `λᵢ ≥ 0` when the upper bound of
//! `gᵢ` is active and `λᵢ ≤ 0` when the lower bound is (the IPOPT/CasADi convention).
//!
//! # Evaluation order (what a problem may cache)
//! The solver evaluates [`Nlp::objective`] and [`Nlp::constraints`] at every trial point. It asks
//! for derivatives ([`Nlp::gradient`], [`Nlp::jacobian_values`], then the Hessian or least-squares
//! values) only at the point of the most recent `objective`/`constraints` call, so a problem may
//! compute everything for one point and serve the derivative calls from that cache.
//!
//! # Failures
//! Callbacks return [`EvalError`] when they cannot evaluate (for example outside the domain of a
//! model); the solver also checks every returned value for NaN/Inf. At a trial point either one
//! makes the line search shorten the step; at an accepted point it ends the solve with status
//! `NumericalError` and the last good iterate.

mod check;

pub use check::{check_derivatives, DerivativeCheck};

use thiserror::Error;

/// A list of `(row, col)` entries of a sparse matrix, 0-based.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SparsityPattern {
    /// Row index of each entry.
    pub rows: Vec<usize>,
    /// Column index of each entry.
    pub cols: Vec<usize>,
}

impl SparsityPattern {
    /// An empty pattern.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends entry `(row, col)`.
    pub fn push(&mut self, row: usize, col: usize) {
        self.rows.push(row);
        self.cols.push(col);
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True if there are no entries.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// All entries of a dense `nrows × ncols` matrix, column by column.
    pub fn dense(nrows: usize, ncols: usize) -> Self {
        let mut p = Self::new();
        for c in 0..ncols {
            for r in 0..nrows {
                p.push(r, c);
            }
        }
        p
    }

    /// The lower triangle (with diagonal) of a dense `n × n` matrix, column by column.
    pub fn dense_lower(n: usize) -> Self {
        let mut p = Self::new();
        for c in 0..n {
            for r in c..n {
                p.push(r, c);
            }
        }
        p
    }

    /// The entries of a CSC pattern (`colptr`, `rowval`) in storage order, so that a problem
    /// that keeps its matrix in CSC can pass its `nzval` slice directly as the values.
    pub fn from_csc(colptr: &[usize], rowval: &[usize]) -> Self {
        let mut p = Self::new();
        for c in 0..colptr.len().saturating_sub(1) {
            for &r in &rowval[colptr[c]..colptr[c + 1]] {
                p.push(r, c);
            }
        }
        p
    }

    /// Checks that every entry lies in an `nrows × ncols` matrix.
    pub fn check(&self, what: &'static str, nrows: usize, ncols: usize) -> Result<(), NlpError> {
        if self.rows.len() != self.cols.len() {
            return Err(NlpError::Pattern {
                what,
                detail: format!("{} rows but {} cols", self.rows.len(), self.cols.len()),
            });
        }
        for (k, (&r, &c)) in self.rows.iter().zip(&self.cols).enumerate() {
            if r >= nrows || c >= ncols {
                return Err(NlpError::Pattern {
                    what,
                    detail: format!("entry {k} at ({r}, {c}) outside {nrows} x {ncols}"),
                });
            }
        }
        Ok(())
    }
}

/// What [`Nlp::hessian_values`] computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HessianKind {
    /// `σ ∇²f + Σ λᵢ ∇²gᵢ`, possibly indefinite (the solver convexifies it).
    Lagrangian,
    /// A positive semidefinite approximation of `σ ∇²f` (Gauss-Newton); `λ` is ignored.
    GaussNewton,
}

/// Residual structure for a least-squares objective `½ Σₖ wₖ rₖ(x)²`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LeastSquaresPattern {
    /// Number of residuals `rₖ`.
    pub n_residuals: usize,
    /// Pattern of the residual Jacobian `∂r/∂x` (`n_residuals × n`).
    pub jacobian: SparsityPattern,
}

/// A callback could not evaluate.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum EvalError {
    /// The problem could not evaluate `what` (its own reason in `detail`).
    #[error("evaluation of {what} failed: {detail}")]
    Failed {
        /// Which quantity ("objective", "constraints", ...).
        what: &'static str,
        /// The problem's reason.
        detail: String,
    },
    /// A value is NaN or infinite.
    #[error("{what} returned a non-finite value at index {index}")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// Index of the first bad value.
        index: usize,
    },
    /// The problem does not implement this callback.
    #[error("the problem does not implement {0}")]
    NotImplemented(&'static str),
}

/// Inconsistent problem definitions (caught before iterating).
#[derive(Debug, Error)]
pub enum NlpError {
    /// A sparsity pattern is malformed.
    #[error("NLP: invalid {what} pattern: {detail}")]
    Pattern {
        /// Which pattern.
        what: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// A bound pair is NaN or has `lower > upper`.
    #[error("NLP: {what} {index} has bounds [{lower}, {upper}] (NaN or lower > upper)")]
    Bounds {
        /// "variable" or "constraint".
        what: &'static str,
        /// Index.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A variable scale from [`Nlp::variable_scales`] is not finite and positive.
    #[error("NLP: variable scale {index} is {value} (expected finite and > 0)")]
    Scale {
        /// Variable index.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// The initial point has a NaN/Inf.
    #[error("NLP: initial point has a non-finite value at index {0}")]
    InitialPoint(usize),
    /// A callback failed where the solver cannot recover (for example while checking
    /// derivatives).
    #[error(transparent)]
    Eval(#[from] EvalError),
}

/// A sparse nonlinear program (see the [module documentation](self) for the conventions).
///
/// Value callbacks take `&mut self` so that a problem can keep workspaces and caches.
pub trait Nlp {
    /// Number of variables `n`.
    fn num_variables(&self) -> usize;

    /// Number of constraints `m`.
    fn num_constraints(&self) -> usize;

    /// Writes the variable bounds `x_l`, `x_u` (length n).
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]);

    /// Writes the constraint bounds `g_l`, `g_u` (length m; equal for an equality).
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]);

    /// Writes the default starting point (length n).
    fn initial_point(&self, x: &mut [f64]);

    /// `f(x)`.
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError>;

    /// Writes `∇f(x)` (length n).
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError>;

    /// Writes `g(x)` (length m).
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError>;

    /// Pattern of `∂g/∂x` (`m × n`), fixed for the life of the problem.
    fn jacobian_pattern(&self) -> SparsityPattern;

    /// Writes the Jacobian values in the order of [`Nlp::jacobian_pattern`].
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError>;

    /// Kind and pattern (one triangle) of the Hessian this problem computes, if any.
    fn hessian_pattern(&self) -> Option<(HessianKind, SparsityPattern)> {
        None
    }

    /// Writes the Hessian values in the order of [`Nlp::hessian_pattern`]: for
    /// [`HessianKind::Lagrangian`] those of `obj_factor ∇²f(x) + Σᵢ lambda[i] ∇²gᵢ(x)`, for
    /// [`HessianKind::GaussNewton`] a PSD approximation of `obj_factor ∇²f(x)`.
    fn hessian_values(
        &mut self,
        _x: &[f64],
        _obj_factor: f64,
        _lambda: &[f64],
        _values: &mut [f64],
    ) -> Result<(), EvalError> {
        Err(EvalError::NotImplemented("hessian_values"))
    }

    /// Typical magnitudes `D_j > 0` of the variables (for example a force limit for a force),
    /// written into `scales` (length n); `false` (the default) means none (all 1). The solver
    /// hands its QP subproblems to the backend in the variables `d_j / D_j`, so that
    /// directions whose curvature is small only because of the variables' units are not
    /// swamped by the backend's regularization (see the SQP solver's module docs).
    fn variable_scales(&self, _scales: &mut [f64]) -> bool {
        false
    }

    /// Residual pattern if the objective is (partly) a weighted least-squares sum.
    fn least_squares_pattern(&self) -> Option<LeastSquaresPattern> {
        None
    }

    /// Writes the residual weights `wₖ ≥ 0` and the residual Jacobian values (order of
    /// [`LeastSquaresPattern::jacobian`]).
    fn least_squares_values(
        &mut self,
        _x: &[f64],
        _weights: &mut [f64],
        _jacobian: &mut [f64],
    ) -> Result<(), EvalError> {
        Err(EvalError::NotImplemented("least_squares_values"))
    }
}

/// Returns the index of the first non-finite value, if any.
pub(crate) fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}
