//! QP backend settings.
//!
//! The entry point here is [`QpSettings`]; each backend reads its own sub-table
//! ([`ClarabelOptions`], [`OsqpOptions`]): in a problem file, `[solver.qp]` with
//! `[solver.qp.clarabel]` and `[solver.qp.osqp]`.

use serde::{Deserialize, Serialize};

/// Settings shared by the QP backends plus one sub-table per backend.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QpSettings {
    /// Print the backend's own iteration log. Default `false`.
    pub verbose: bool,
    /// Wall-time limit per solve in seconds. Default `+inf`.
    pub time_limit: f64,
    /// Clarabel options.
    pub clarabel: ClarabelOptions,
    /// OSQP options (used only with the `osqp` feature).
    pub osqp: OsqpOptions,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            verbose: false,
            time_limit: f64::INFINITY,
            clarabel: ClarabelOptions::default(),
            osqp: OsqpOptions::default(),
        }
    }
}

/// Clarabel's sparse LDLᵀ factorization.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ClarabelLinearSolver {
    /// Clarabel's choice (QDLDL, or faer when the `faer-sparse` feature is on).
    #[default]
    Auto,
    /// Clarabel's built-in QDLDL.
    Qdldl,
    /// faer's supernodal LDLᵀ (cargo feature `faer-sparse`).
    Faer,
}

/// Clarabel options (see Clarabel's `DefaultSettings`).
///
/// Presolve is always off and structural zeros are always kept: both would change the problem
/// structure and forbid Clarabel's in-place data updates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClarabelOptions {
    /// Interior point iteration limit. Default 200.
    pub max_iter: u32,
    /// Feasibility tolerance (relative). Default `1e-10`.
    pub tol_feas: f64,
    /// Absolute duality gap tolerance. Default `1e-10`.
    pub tol_gap_abs: f64,
    /// Relative duality gap tolerance. Default `1e-10`.
    pub tol_gap_rel: f64,
    /// Ruiz equilibration at setup. The scaling computed from the first values is reapplied to
    /// every update (that is how Clarabel's data updates work), which is poor when the values
    /// change a lot between SQP iterations; the SQP scales the NLP itself. Default `false`.
    pub equilibrate: bool,
    /// Linear solver. Default `auto`.
    pub linear_solver: ClarabelLinearSolver,
    /// Threads for the faer solver (0 = Clarabel's choice). Default 0.
    pub max_threads: u32,
    /// Static regularization added to the KKT diagonal (Clarabel's
    /// `static_regularization_constant`). Default `1e-8` (Clarabel's).
    pub static_regularization: f64,
    /// Iterative-refinement steps per KKT solve (Clarabel's `iterative_refinement_max_iter`).
    /// Default 10 (Clarabel's).
    pub refinement_max_iter: u32,
}

impl Default for ClarabelOptions {
    fn default() -> Self {
        Self {
            max_iter: 200,
            tol_feas: 1e-10,
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            equilibrate: false,
            linear_solver: ClarabelLinearSolver::Auto,
            max_threads: 0,
            static_regularization: 1e-8,
            refinement_max_iter: 10,
        }
    }
}

/// OSQP options (see OSQP's settings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OsqpOptions {
    /// ADMM iteration limit. Default 20000.
    pub max_iter: u32,
    /// Absolute tolerance. Default `1e-7` (polishing then usually recovers the exact solution
    /// on the detected active set).
    pub eps_abs: f64,
    /// Relative tolerance. Default `1e-7`.
    pub eps_rel: f64,
    /// Primal and dual infeasibility detection tolerance (OSQP's `eps_prim_inf`,
    /// `eps_dual_inf`). Default `1e-7` (OSQP's own default, 1e-4, declares nearly degenerate
    /// but feasible SQP subproblems infeasible).
    pub eps_infeasible: f64,
    /// Polish the solution on the detected active set. Default `true`.
    pub polish: bool,
    /// Adaptive step size `rho`. Default `true`.
    pub adaptive_rho: bool,
    /// Initial step size `rho`. Default 0.1.
    pub rho: f64,
    /// Ruiz scaling iterations (0 = off). Default 10.
    pub scaling: u32,
}

impl Default for OsqpOptions {
    fn default() -> Self {
        Self {
            max_iter: 20000,
            eps_abs: 1e-7,
            eps_rel: 1e-7,
            eps_infeasible: 1e-7,
            polish: true,
            adaptive_rho: true,
            rho: 0.1,
            scaling: 10,
        }
    }
}

impl QpSettings {
    /// Checks ranges and feature availability; returns the offending field name.
    pub fn validate(&self) -> Result<(), &'static str> {
        if self.time_limit.is_nan() || self.time_limit <= 0.0 {
            return Err("qp.time_limit");
        }
        let c = &self.clarabel;
        for (name, v) in [
            ("qp.clarabel.tol_feas", c.tol_feas),
            ("qp.clarabel.tol_gap_abs", c.tol_gap_abs),
            ("qp.clarabel.tol_gap_rel", c.tol_gap_rel),
            ("qp.clarabel.static_regularization", c.static_regularization),
            ("qp.osqp.eps_abs", self.osqp.eps_abs),
            ("qp.osqp.eps_rel", self.osqp.eps_rel),
            ("qp.osqp.eps_infeasible", self.osqp.eps_infeasible),
            ("qp.osqp.rho", self.osqp.rho),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(name);
            }
        }
        if c.max_iter == 0 {
            return Err("qp.clarabel.max_iter");
        }
        if self.osqp.max_iter == 0 {
            return Err("qp.osqp.max_iter");
        }
        if c.linear_solver == ClarabelLinearSolver::Faer && !cfg!(feature = "faer-sparse") {
            return Err("qp.clarabel.linear_solver (\"faer\" needs the faer-sparse feature)");
        }
        Ok(())
    }
}
