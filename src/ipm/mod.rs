//! A primal-dual interior-point method for nonlinear programs with equality constraints and
//! simple bounds, whose linear algebra is a backend ([`KktBackend`]).
//!
//! The entry point here is [`Ipm`]: `Ipm::new(settings)?.solve(&mut nlp, &mut backend)` returns
//! an [`IpmResult`] whose [`IpmStatus`] says how the solve ended. [`DenseKkt`] is a backend for
//! small problems; the lift OCP (a layer above) has its own structured backend (`StructuredKkt`),
//! which solves each KKT system by the exact stage reduction and a Riccati recursion.
//!
//! # Algorithm (IPOPT's, Wächter and Biegler 2006, with the differences stated)
//! The problem is `min f(x) s.t. g(x) = g_l, x_l ≤ x ≤ x_u` (rows with `g_l < g_u` are
//! rejected). The barrier problem `min φ_μ(x) = f − μ Σ ln(x − x_l) − μ Σ ln(x_u − x)` with the
//! equalities is solved by Newton steps on its primal-dual optimality conditions; each step is
//! one KKT system with `W = ∇²L` (exact Hessian of the Lagrangian), `Σ = Z_l S_l⁻¹ + Z_u S_u⁻¹`.
//! - **Inertia correction:** if `W + Σ` is not positive definite on the null space of the
//!   Jacobian (the backend reports it), `δ_w D` is added with IPOPT's schedule until it is.
//! - **Line search:** the filter in `(θ = ‖c‖₁, φ_μ)` with the switching condition and Armijo
//!   ([`filter`]), up to `max_soc` second-order corrections on the first trial, and the
//!   fraction-to-the-boundary rule `τ = max(τ_min, 1 − μ)`.
//! - **Barrier parameter:** [`MuStrategy::Monotone`] (Fiacco-McCormick) or
//!   [`MuStrategy::Adaptive`] (Mehrotra's probing rule on the affine-scaling step, safeguarded by
//!   the monotone rule's target: μ never drops below `min(κ_μ μ, μ^θ_μ)` of the current barrier
//!   error until the barrier problem is nearly solved; the filter is reset when μ changes).
//! - **Restoration:** when the step length falls below `α_min`, IPOPT's restoration problem
//!   `min ρ Σ(p + n) + ζ/2 ‖D_R (x − x_R)‖²` s.t. `c(x) − p + n = 0` on the rows the backend can
//!   relax (the others stay equalities), with `p, n ≥ 0` eliminated from the linear systems (a
//!   diagonal `R = P Z_p⁻¹ + N Z_n⁻¹` on those rows). It returns when the original filter
//!   accepts a point with `θ ≤ 0.9 θ_R`. Where it stops otherwise (converged at a positive
//!   violation, line search failed, iteration limit), the certificate is checked explicitly
//!   ([`IpmInfeasibility`]: the l1 violation's gradient from the restoration multipliers,
//!   projected on the bounds, below `stationarity_tol`, the rows not relaxed met); if it fails
//!   with the restoration multipliers, it is repeated with least-squares multipliers of the l1
//!   violation (one factorization), then with the variables near a bound moved onto it
//!   (`certificate_snap`; rows violated by less than `infeasibility_tol · max(1, ‖c̃‖∞)` count
//!   as met). The solve ends [`IpmStatus::LocallyInfeasible`] only if a check passes.
//! - **Scaling:** objective and constraint rows by `min(1, 100 / ‖gradient‖∞)` at the start.
//! - **Termination:** scaled KKT error `E_0 ≤ tol` with the unscaled violation, dual
//!   infeasibility and complementarity below their tolerances; the iteration and wall-time
//!   limits (`time_limit`, the best iterate returned).

mod backend;
mod dense;
pub mod filter;
mod restoration;
mod settings;
mod solver;
mod status;

pub use backend::{Inertia, KktBackend, KktDiagonal, KktError, KktPoint};
pub use dense::DenseKkt;
pub use settings::{
    IpmSettings, IpmSettingsError, LineSearchSettings, MuStrategy, RegularizationSettings,
    RestorationSettings,
};
pub use solver::{Ipm, WarmDuals};
pub use status::{IpmCounts, IpmInfeasibility, IpmIteration, IpmResult, IpmStatus, IpmTiming};

use thiserror::Error;

/// Bad input to the interior-point solver (how a solve *ended* is an [`IpmStatus`]).
#[derive(Debug, Error)]
pub enum IpmError {
    /// The settings are invalid.
    #[error(transparent)]
    Settings(#[from] IpmSettingsError),
    /// The problem definition is inconsistent.
    #[error(transparent)]
    Nlp(#[from] crate::nlp::NlpError),
    /// A constraint row is an inequality (this solver takes equalities only).
    #[error(
        "IPM: constraint {row} has bounds [{lower}, {upper}]; only equality rows are supported"
    )]
    Inequality {
        /// Row index.
        row: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The problem cannot be evaluated at the starting point.
    #[error("IPM: cannot evaluate the starting point: {0}")]
    Start(String),
}
