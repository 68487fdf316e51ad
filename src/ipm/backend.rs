//! The linear algebra of the interior-point method: one trait for the primal-dual KKT system.
//!
//! The entry point here is [`KktBackend`]. Per iterate the solver calls [`KktBackend::update`]
//! once (the backend evaluates what it needs: the Hessian of the Lagrangian, factors of the
//! Jacobian), then [`KktBackend::factor`] until the inertia is right (larger `δ_w` each retry),
//! then [`KktBackend::solve`] for every right-hand side (the step, second-order corrections,
//! predictor and corrector). The system is
//!
//! ```text
//!   [ W + Σ + δ_w D    Jᵀ ] [dx]     [r_x]
//!   [ J               −R  ] [dλ] = − [r_c]
//! ```
//!
//! with `W` the Hessian of `obj_factor · f + Σ λᵢ gᵢ` (or 0; or a blend of it with the backend's
//! convex model, see [`KktDiagonal::curvature`]), `Σ ≥ 0` a diagonal given by the
//! solver, `D` a positive diagonal the backend chooses (the identity on the variables it
//! regularizes; it must be positive definite on the null space of `J`), and `R ≥ 0` a diagonal
//! on the rows the backend declares relaxable ([`KktBackend::relaxable_rows`]: the restoration
//! phase puts elastic slacks there). Inertia is correct when `W + Σ + δ_w D` is positive
//! definite on the null space of `J` (with `R = 0`); a backend reports it through [`Inertia`].

use thiserror::Error;

/// What [`KktBackend::update`] evaluates the system at.
#[derive(Debug, Clone, Copy)]
pub struct KktPoint<'a> {
    /// The iterate (unscaled variables, length n).
    pub x: &'a [f64],
    /// Values of the (row-scaled) constraint Jacobian in the problem's pattern order.
    pub jacobian: &'a [f64],
    /// Objective factor of the Hessian (the objective scale, or 0 in the restoration phase).
    pub obj_factor: f64,
    /// Constraint multipliers of the Hessian, for the problem's unscaled constraints.
    pub lambda: &'a [f64],
    /// Evaluate `W` (else `W = 0`, as for least-squares multipliers).
    pub hessian: bool,
}

/// The diagonal terms of one factorization.
#[derive(Debug, Clone, Copy)]
pub struct KktDiagonal<'a> {
    /// `Σ` (length n, ≥ 0).
    pub sigma: &'a [f64],
    /// Primal shift `δ_w ≥ 0` (times the backend's `D`).
    pub delta_w: f64,
    /// `R` (length m, ≥ 0, nonzero only on relaxable rows), if any.
    pub rows: Option<&'a [f64]>,
    /// Weight `β ∈ [0, 1]` of the Hessian's curvature beyond the backend's convex model of it
    /// (Gauss-Newton for least-squares costs): `W(β) = W_model + β (W − W_model)`; 1 is the
    /// exact Hessian.
    pub curvature: f64,
}

/// Inertia of a factorization.
#[derive(Debug, Clone, PartialEq)]
pub enum Inertia {
    /// `W + Σ + δ_w D` is positive definite on the null space of `J`.
    Correct,
    /// It is not: the solver retries with a larger `δ_w`. `detail` says where (e.g. the stage
    /// whose factorization failed).
    Wrong {
        /// Where the factorization failed.
        detail: String,
    },
    /// The matrix is singular because the hard rows of `J` are linearly dependent: the solver
    /// retries with a small `R = δ_c I` on the relaxable rows (IPOPT's `δ_c`).
    Singular,
}

/// The backend could not build, factor or solve the system.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum KktError {
    /// A callback of the problem failed.
    #[error("evaluation failed: {0}")]
    Evaluation(String),
    /// The constraint Jacobian is rank deficient (or the structure is not the expected one).
    #[error("constraint Jacobian: {0}")]
    Jacobian(String),
    /// A factorization or solve produced non-finite values or failed otherwise.
    #[error("linear algebra: {0}")]
    Numerical(String),
    /// The backend cannot handle this system (e.g. a relaxed row it does not support).
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// The deadline of [`KktBackend::set_deadline`] passed.
    #[error("wall-time limit reached")]
    TimeLimit,
}

/// The KKT linear algebra of the interior-point method for a problem type `P`.
pub trait KktBackend<P: ?Sized> {
    /// Name for the log.
    fn name(&self) -> &'static str;

    /// Rows on which [`KktDiagonal::rows`] may be nonzero (the restoration phase relaxes them).
    fn relaxable_rows(&self) -> Vec<bool>;

    /// Does the backend have a convex model of the Hessian ([`KktDiagonal::curvature`] < 1
    /// blends toward it)? Default `false`: the curvature weight is ignored.
    fn has_convex_model(&self) -> bool {
        false
    }

    /// Prepares the system at a new point.
    fn update(&mut self, nlp: &mut P, point: &KktPoint<'_>) -> Result<(), KktError>;

    /// A wall-clock deadline: long computations stop with [`KktError::TimeLimit`] once it has
    /// passed (the default ignores it).
    fn set_deadline(&mut self, _deadline: Option<std::time::Instant>) {}

    /// Factors the system with these diagonal terms.
    fn factor(&mut self, diag: &KktDiagonal<'_>) -> Result<Inertia, KktError>;

    /// Solves the last factored system for the right-hand side `(r_x, r_c)` (signs as in the
    /// module documentation), writing `dx` (n) and `dλ` (m).
    fn solve(
        &mut self,
        nlp: &mut P,
        rx: &[f64],
        rc: &[f64],
        dx: &mut [f64],
        dlam: &mut [f64],
    ) -> Result<(), KktError>;
}
