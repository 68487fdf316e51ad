//! The SQP solver.
//!
//! The entry point here is [`Solver`]: `Solver::new(&nlp, settings)` fixes every sparsity
//! pattern, `solver.solve(&mut nlp)` returns an [`SqpResult`] whose [`SqpStatus`] says how the
//! solve ended. [`solve`] does both in one call.
//!
//! # Algorithm
//! At iterate `x` with multipliers `(λ, z)` the step `d` solves the convex QP
//!
//! ```text
//!   min_d  ½ dᵀ (H + δI) d + ∇f(x)ᵀ d
//!   s.t.   g_l − g(x) ≤ J(x) d ≤ g_u − g(x),   x_l − x ≤ d ≤ x_u − x
//! ```
//!
//! whose multipliers are the new `(λ, z)` (full dual step). `H` is the exact Lagrangian Hessian,
//! a Gauss-Newton approximation (the problem's, or `Jᵣᵀ W Jᵣ` from its residuals) or damped BFGS
//! ([`HessianMode`]); `δ ≥ 0` makes it positive definite (see below). The QP's patterns are fixed
//! at [`Solver::new`]: the Jacobian and Hessian entries are mapped once to their slots in the
//! QP matrices, each iteration scatters new values in `O(nnz)`, and the backend reuses its
//! symbolic factorization (Clarabel's data updates, OSQP's matrix updates).
//!
//! **Globalization: l1 merit line search with second-order correction.** The merit function is
//! `φ(x) = f(x) + ν θ(x)` with `θ` the l1 norm of the constraint violation (bounds on `x` always
//! hold: the QP keeps `x + d` inside them and iterates are projected). A step length `α` is
//! accepted when `φ(x + αd) ≤ φ(x) − η α pred`, with the model reduction
//! `pred = −∇fᵀd − ½ dᵀ(H + δI)d + ν (θ − θ_lin)` (`θ_lin` = linearized violation after the step:
//! 0 for a normal QP, the slack sum for the elastic QP). `ν` is raised so that
//! `pred ≥ ρ ν (θ − θ_lin)` (Byrd-Nocedal rule), which makes `d` a descent direction of `φ`.
//! If the full step is rejected and increases `θ` (Maratos effect), one second-order correction
//! is tried: the same QP (same factorization pattern, only the bounds change) with the
//! constraints shifted by the violation at `x + d`.
//!
//! We chose this over a filter line search because (i) the same l1 penalty drives the elastic
//! mode: the elastic QP below minimizes exactly the quadratic model of `φ`, so infeasible
//! subproblems, feasibility restoration and the detection of local infeasibility are one
//! mechanism with one parameter, whereas a filter method needs a separate restoration phase
//! (itself an NLP solve) with its own heuristics; (ii) it needs only the QP's primal-dual solution,
//! which suits an interior-point QP solver that has no active-set information; (iii) with the
//! second-order correction it keeps the fast local convergence that filters are usually chosen
//! for. The price is the penalty parameter, which is updated by the rule above and never
//! decreased.
//!
//! **Elastic mode.** When the QP is infeasible (inconsistent linearization), or when a line
//! search fails at an infeasible point, the step comes from the elastic QP: slacks `v, w ≥ 0`
//! per constraint row, `g_l − g ≤ J d + v − w ≤ g_u − g`, cost `+ ν Σ(v + w)` (S-l1QP). Its
//! pattern is built on first use and kept. A second solve with a penalty that dominates the
//! objective model gives `θ_∞`, the smallest linearized violation reachable; `ν` is raised
//! (×`penalty.elastic_increase`) until the step achieves a tenth of that reduction (steering).
//! If `θ(x) − θ_∞`, per unit of the relative step box, is below `tol_infeasibility · max(1, θ)`
//! while `x` violates the constraints, `x` is a stationary point of the violation and the solve
//! ends with [`SqpStatus::LocallyInfeasible`]. After an elastic step the multipliers are reset to
//! zero for the next normal QP (the elastic ones, `±ν`, are poor estimates), and the next elastic
//! QP uses a Hessian built with the elastic multipliers (the curvature of the penalty function).
//!
//! **Step box.** Every QP step is boxed, `|d_j| ≤ r · max(1, |x_j|)`, with `r = step_bound`
//! (1e3) after full steps and `r = 2 × (relative length of the accepted step)` after a shortened
//! one (doubling again after full steps). Near a solution it is inactive; far from one it turns a
//! nearly inconsistent linearization (huge QP step) into an infeasible QP, i.e. an elastic step.
//!
//! **Regularization.** Clarabel and OSQP need `P ⪰ 0`. An exact Hessian is tested by a sparse
//! `LDLᵀ` factorization (QDLDL, symbolic analysis once). If it is not positive definite, first
//! the augmented-Lagrangian term `ρ J_AᵀJ_A` on the equalities and active inequalities and bounds
//! is added (it does not change the QP's solution when those rows are its active set, and keeps
//! Newton steps on nonconvex problems whose reduced Hessian is positive definite), then a shift
//! `δ I` with IPOPT's schedule (`1e-4` or a third of the last `δ`, ×100 once, then ×8); this
//! also handles singular Hessians. Gauss-Newton and BFGS Hessians are PSD and skip the test; an
//! unbounded QP (singular `H`) triggers a larger `δ`. See [`RegularizationSettings`].
//!
//! **Scaling.** At the starting point the objective and each constraint are scaled by
//! `min(1, 100 / ‖gradient‖∞)` (IPOPT's gradient-based scaling); variables are not scaled.
//! Clarabel's own equilibration is off by default: its data updates reapply the scaling computed
//! from the first QP, which degrades when the Hessian changes by orders of magnitude between
//! iterations (seen on HS1). The starting point is moved `bound_push` inside its bounds (IPOPT's
//! rule), because a start exactly on a bound can hide descent directions (HS33).
//!
//! **Termination** is on the scaled KKT residuals ([`IterationStats`]): primal infeasibility
//! `≤ tol_primal` (1e-8), dual infeasibility `‖∇f + Jᵀλ + z‖∞ / s_d ≤ tol_dual` (1e-6) and
//! complementarity `≤ tol_compl` (1e-6), with IPOPT's `s_d`; or the acceptable tolerances for
//! `acceptable_iter` consecutive iterates; or the iteration and time limits.
//!
//! **Non-finite values.** A NaN/Inf (or an [`crate::nlp::EvalError`]) at a trial point shortens
//! the step; if every trial fails, or derivatives fail at an accepted point, the solve ends with
//! [`SqpStatus::NumericalError`] and the best iterate so far. The solver never panics on them.
//!
//! # Example
//! ```
//! use hybrid_trajopt::nlp::{EvalError, HessianKind, Nlp, SparsityPattern};
//! use hybrid_trajopt::sqp::{solve, SqpSettings, SqpStatus};
//!
//! /// min (x0 - 1)² + (x1 - 2)²  s.t.  x0 + x1 = 1,  x0 ≥ 0.25.
//! struct Tiny;
//! impl Nlp for Tiny {
//!     fn num_variables(&self) -> usize { 2 }
//!     fn num_constraints(&self) -> usize { 1 }
//!     fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
//!         l.copy_from_slice(&[0.25, f64::NEG_INFINITY]);
//!         u.fill(f64::INFINITY);
//!     }
//!     fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) { l[0] = 1.0; u[0] = 1.0; }
//!     fn initial_point(&self, x: &mut [f64]) { x.fill(3.0); }
//!     fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
//!         Ok((x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2))
//!     }
//!     fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
//!         g[0] = 2.0 * (x[0] - 1.0);
//!         g[1] = 2.0 * (x[1] - 2.0);
//!         Ok(())
//!     }
//!     fn constraints(&mut self, x: &[f64], c: &mut [f64]) -> Result<(), EvalError> {
//!         c[0] = x[0] + x[1];
//!         Ok(())
//!     }
//!     fn jacobian_pattern(&self) -> SparsityPattern { SparsityPattern::dense(1, 2) }
//!     fn jacobian_values(&mut self, _x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
//!         v.fill(1.0);
//!         Ok(())
//!     }
//!     fn hessian_pattern(&self) -> Option<(HessianKind, SparsityPattern)> {
//!         let mut p = SparsityPattern::new();
//!         p.push(0, 0);
//!         p.push(1, 1);
//!         Some((HessianKind::Lagrangian, p))
//!     }
//!     fn hessian_values(&mut self, _x: &[f64], s: f64, _l: &[f64], v: &mut [f64])
//!         -> Result<(), EvalError> {
//!         v.fill(2.0 * s);
//!         Ok(())
//!     }
//! }
//!
//! let r = solve(&mut Tiny, SqpSettings::default()).unwrap();
//! assert_eq!(r.status, SqpStatus::Solved);
//! assert!((r.x[0] - 0.25).abs() < 1e-8 && (r.x[1] - 0.75).abs() < 1e-8);
//! // ∇f + λ ∇g + z = 0: λ = 2.5 (from x1), z0 = -1 < 0 (lower bound of x0 active).
//! assert!((r.lambda[0] - 2.5).abs() < 1e-6 && (r.z[0] + 1.0).abs() < 1e-6);
//! ```

mod assemble;
mod bfgs;
mod eval;
mod filter;
mod gauss_newton;
mod hessian;
mod kkt;
mod log;
mod merit;
mod settings;
mod solver;
mod state;
mod status;
mod step;
mod work;

pub use gauss_newton::GaussNewtonPlan;
pub use settings::{
    DualStep, FilterSettings, Globalization, HessianMode, InertiaCheck, LineSearchSettings,
    PenaltySettings, RegularizationSettings, SettingsError, SqpSettings, StepBox,
};
pub use state::{ProgressCallback, QpFactory, Solver};
pub use status::{EvalCounts, IterationStats, SqpResult, SqpStatus, Timing};

use crate::nlp::{Nlp, NlpError};
use thiserror::Error;

/// Bad input to the SQP solver (how a solve ended is an [`SqpStatus`], not an error).
#[derive(Debug, Error)]
pub enum SqpError {
    /// Invalid settings.
    #[error("SQP settings: {0}")]
    Settings(#[from] SettingsError),
    /// Inconsistent problem declarations (patterns, bounds, starting point).
    #[error(transparent)]
    Nlp(#[from] NlpError),
    /// A pattern could not be turned into a QP matrix.
    #[error("SQP: invalid {what} pattern: {detail}")]
    Pattern {
        /// Which pattern.
        what: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// The chosen Hessian mode needs a declaration the problem does not make.
    #[error("SQP: the Hessian mode needs the problem to implement {0}")]
    MissingHessian(&'static str),
    /// Dense BFGS was requested for too many variables.
    #[error("SQP: dense BFGS requested for {n} variables (limit bfgs_max_variables = {max})")]
    BfgsTooLarge {
        /// Variables.
        n: usize,
        /// Limit.
        max: usize,
    },
    /// A vector has the wrong size.
    #[error("SQP: wrong size for {what}: expected {expected}, got {got}")]
    Dimension {
        /// Which vector.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Given size.
        got: usize,
    },
    /// The problem's dimensions differ from those at [`Solver::new`].
    #[error("SQP: the problem's dimensions changed since the solver was built")]
    ProblemChanged,
}

/// Builds a [`Solver`] for `nlp` and solves from its initial point.
pub fn solve<N: Nlp + ?Sized>(nlp: &mut N, settings: SqpSettings) -> Result<SqpResult, SqpError> {
    Solver::new(nlp, settings)?.solve(nlp)
}
