//! SQP settings.
//!
//! The entry point here is [`SqpSettings`]; its [`Default`] is the documented default and
//! [`SqpSettings::validate`] runs when a solver is built. In a TOML problem file the settings are a
//! partial `[sqp]` table (unknown keys are errors), for example
//!
//! ```toml
//! [sqp]
//! backend = "osqp"
//! max_iter = 100
//! hessian = "bfgs"
//! [sqp.line_search]
//! second_order_correction = false
//! ```

use crate::qp::{QpBackend, QpSettings};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Which curvature the QP subproblems use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HessianMode {
    /// The problem's Hessian if it declares one, else Gauss-Newton from its least-squares
    /// residuals if it declares them, else damped BFGS.
    #[default]
    Auto,
    /// The Hessian of [`crate::nlp::Nlp::hessian_values`] (exact Lagrangian or the problem's
    /// Gauss-Newton, by its [`crate::nlp::HessianKind`]).
    Problem,
    /// `σ Jᵣᵀ W Jᵣ` from [`crate::nlp::Nlp::least_squares_values`].
    LeastSquares,
    /// Damped BFGS (Powell), dense: for small problems only (see
    /// [`SqpSettings::bfgs_max_variables`]).
    Bfgs,
}

/// When to test the QP Hessian for positive definiteness (and shift it until it is).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InertiaCheck {
    /// Only for an exact Lagrangian Hessian (Gauss-Newton and BFGS are PSD by construction).
    #[default]
    Auto,
    /// Every iteration, whatever the Hessian.
    Always,
    /// Never (the caller guarantees a PSD Hessian).
    Never,
}

/// Backtracking line search on the l1 merit function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineSearchSettings {
    /// Armijo constant `η` in `φ(x + αd) ≤ φ(x) − η α pred`. Default `1e-4`.
    pub armijo: f64,
    /// Step reduction factor per backtrack. Default 0.5.
    pub backtrack: f64,
    /// Smallest step length tried. Default `1e-10`.
    pub min_step: f64,
    /// Try a second-order correction when the full step is rejected and increases the
    /// constraint violation (Maratos effect). Default `true`.
    pub second_order_correction: bool,
}

impl Default for LineSearchSettings {
    fn default() -> Self {
        Self { armijo: 1e-4, backtrack: 0.5, min_step: 1e-10, second_order_correction: true }
    }
}

/// Penalty parameter `ν` of the l1 merit function `φ = f + ν θ` (scaled problem).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PenaltySettings {
    /// Initial `ν`. Default 1.
    pub initial: f64,
    /// Largest `ν`. Default `1e10`.
    pub max: f64,
    /// Fraction `ρ` of the linearized infeasibility reduction that the model must predict,
    /// `pred ≥ ρ ν (θ − θ_lin)`. Default 0.1.
    pub rho: f64,
    /// Factor by which `ν` grows in the elastic mode while that reduces the linearized
    /// infeasibility. Default 10.
    pub elastic_increase: f64,
}

impl Default for PenaltySettings {
    fn default() -> Self {
        Self { initial: 1.0, max: 1e10, rho: 0.1, elastic_increase: 10.0 }
    }
}

/// Convexification `H + δ I` of the QP Hessian (IPOPT-like schedule for `δ`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegularizationSettings {
    /// When to test `H` for positive definiteness. Default `auto`.
    pub inertia_check: InertiaCheck,
    /// Smallest pivot of `LDLᵀ(H + δI)` accepted as positive, relative to `max(1, max |Hᵢᵢ|)`.
    /// Default `1e-10`.
    pub pivot_tol: f64,
    /// Try the augmented-Lagrangian term `ρ J_AᵀJ_A` before a shift (exact Hessians).
    /// Default `true`.
    pub augmented_lagrangian: bool,
    /// First `ρ` of the augmented-Lagrangian term. Default 1.
    pub rho_first: f64,
    /// Largest `ρ` tried before falling back to a shift. Default `1e8`.
    pub rho_max: f64,
    /// First `δ` tried when `H` is not positive definite and no `δ` was needed before.
    /// Default `1e-4`.
    pub delta_first: f64,
    /// Smallest nonzero `δ`. Default `1e-20`.
    pub delta_min: f64,
    /// Largest `δ`; beyond it the iteration fails. Default `1e20`.
    pub delta_max: f64,
    /// Growth of `δ` after each later failed test. Default 8.
    pub increase: f64,
    /// Growth of `δ` after the first failed test when no `δ` was needed in the last
    /// iteration. Default 100.
    pub first_increase: f64,
    /// Factor applied to the last successful `δ` for the first try of the next iteration.
    /// Default 1/3.
    pub decrease: f64,
    /// `δ` always added to the Hessian's diagonal (0 = none). Default 0.
    pub delta_floor: f64,
}

impl Default for RegularizationSettings {
    fn default() -> Self {
        Self {
            inertia_check: InertiaCheck::Auto,
            pivot_tol: 1e-10,
            augmented_lagrangian: true,
            rho_first: 1.0,
            rho_max: 1e8,
            delta_first: 1e-4,
            delta_min: 1e-20,
            delta_max: 1e20,
            increase: 8.0,
            first_increase: 100.0,
            decrease: 1.0 / 3.0,
            delta_floor: 0.0,
        }
    }
}

/// SQP solver settings (all tolerances apply to the scaled problem, see [`crate::sqp`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SqpSettings {
    /// Primal tolerance: max constraint violation. Default `1e-8`.
    pub tol_primal: f64,
    /// Dual tolerance: `‖∇f + Jᵀλ + z‖∞ / s_d`. Default `1e-6`.
    pub tol_dual: f64,
    /// Complementarity tolerance. Default `1e-6`.
    pub tol_compl: f64,
    /// Acceptable primal tolerance. Default `1e-6`.
    pub acceptable_tol_primal: f64,
    /// Acceptable dual tolerance. Default `1e-4`.
    pub acceptable_tol_dual: f64,
    /// Acceptable complementarity tolerance. Default `1e-4`.
    pub acceptable_tol_compl: f64,
    /// Stop with `AcceptableSolved` after this many consecutive acceptable iterates.
    /// Default 10.
    pub acceptable_iter: usize,
    /// Iteration limit. Default 500.
    pub max_iter: usize,
    /// Wall-time limit in seconds. Default `+inf`.
    pub max_time: f64,
    /// 0: quiet; 1: iteration log and summary; 2: also penalty, regularization and QP status.
    /// Default 0.
    pub print_level: u8,
    /// QP backend. Default `clarabel`.
    pub backend: QpBackend,
    /// QP backend settings.
    pub qp: QpSettings,
    /// Curvature of the QP subproblems. Default `auto`.
    pub hessian: HessianMode,
    /// Largest problem for dense BFGS. Default 2000.
    pub bfgs_max_variables: usize,
    /// QP steps are boxed: `|d_j| ≤ step_bound · max(1, |x_j|)` (see [`crate::sqp`]).
    /// Default `1e3`; must stay below `1e19` (larger values count as infinite bounds).
    pub step_bound: f64,
    /// Starting points closer than `min(bound_push · max(1, |bound|), bound_frac · (x_u − x_l))`
    /// to a bound (or outside) are moved that far inside, as IPOPT does (a start exactly on a
    /// bound can hide descent directions whose first derivative vanishes there). 0 = only
    /// project onto the bounds. Default `1e-2`.
    pub bound_push: f64,
    /// See [`SqpSettings::bound_push`]. Default `1e-2`.
    pub bound_frac: f64,
    /// Gradient-based scaling of objective and constraints at the starting point. Default
    /// `true`.
    pub scaling: bool,
    /// Target max gradient entry after scaling (scaling only ever shrinks). Default 100.
    pub scaling_max_gradient: f64,
    /// Smallest scaling factor. Default `1e-8`.
    pub scaling_min_factor: f64,
    /// Local infeasibility is declared when, in the elastic mode, even a penalty that dominates
    /// the objective reduces the linearized l1 violation `θ` by at most this fraction of
    /// `max(1, θ)` per unit of the relative step box (a first-order stationarity test of the
    /// violation). Default `1e-6`.
    pub tol_infeasibility: f64,
    /// Line search.
    pub line_search: LineSearchSettings,
    /// Merit penalty.
    pub penalty: PenaltySettings,
    /// Hessian convexification.
    pub regularization: RegularizationSettings,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            tol_primal: 1e-8,
            tol_dual: 1e-6,
            tol_compl: 1e-6,
            acceptable_tol_primal: 1e-6,
            acceptable_tol_dual: 1e-4,
            acceptable_tol_compl: 1e-4,
            acceptable_iter: 10,
            max_iter: 500,
            max_time: f64::INFINITY,
            print_level: 0,
            backend: QpBackend::Clarabel,
            qp: QpSettings::default(),
            hessian: HessianMode::Auto,
            bfgs_max_variables: 2000,
            step_bound: 1e3,
            bound_push: 1e-2,
            bound_frac: 1e-2,
            scaling: true,
            scaling_max_gradient: 100.0,
            scaling_min_factor: 1e-8,
            tol_infeasibility: 1e-6,
            line_search: LineSearchSettings::default(),
            penalty: PenaltySettings::default(),
            regularization: RegularizationSettings::default(),
        }
    }
}

/// A settings field is out of range or unavailable.
#[derive(Debug, Error, PartialEq)]
pub enum SettingsError {
    /// `field` has `value`, outside `expected`.
    #[error("setting {field} = {value} is invalid: expected {expected}")]
    BadValue {
        /// Field name (dotted path).
        field: &'static str,
        /// Given value.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// A field is invalid for another reason (the name says which).
    #[error("setting {0} is invalid")]
    BadField(&'static str),
    /// The chosen QP backend is not compiled in.
    #[error("backend \"{0}\" is not available in this build (enable the cargo feature \"{0}\")")]
    BackendUnavailable(&'static str),
}

fn positive(field: &'static str, v: f64) -> Result<(), SettingsError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SettingsError::BadValue { field, value: v, expected: "finite and > 0" })
    }
}

fn in_open_unit(field: &'static str, v: f64) -> Result<(), SettingsError> {
    if v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        Err(SettingsError::BadValue { field, value: v, expected: "in (0, 1)" })
    }
}

impl SqpSettings {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SettingsError> {
        for (f, v) in [
            ("tol_primal", self.tol_primal),
            ("tol_dual", self.tol_dual),
            ("tol_compl", self.tol_compl),
            ("acceptable_tol_primal", self.acceptable_tol_primal),
            ("acceptable_tol_dual", self.acceptable_tol_dual),
            ("acceptable_tol_compl", self.acceptable_tol_compl),
            ("scaling_max_gradient", self.scaling_max_gradient),
            ("scaling_min_factor", self.scaling_min_factor),
            ("tol_infeasibility", self.tol_infeasibility),
            ("penalty.initial", self.penalty.initial),
            ("penalty.max", self.penalty.max),
            ("regularization.pivot_tol", self.regularization.pivot_tol),
            ("regularization.delta_first", self.regularization.delta_first),
            ("regularization.rho_first", self.regularization.rho_first),
            ("regularization.rho_max", self.regularization.rho_max),
            ("regularization.delta_min", self.regularization.delta_min),
            ("regularization.delta_max", self.regularization.delta_max),
            ("line_search.min_step", self.line_search.min_step),
        ] {
            positive(f, v)?;
        }
        if !(self.step_bound > 0.0 && self.step_bound < 1e19) {
            return Err(SettingsError::BadValue {
                field: "step_bound",
                value: self.step_bound,
                expected: "in (0, 1e19)",
            });
        }
        for (f, v) in [("bound_push", self.bound_push), ("bound_frac", self.bound_frac)] {
            if !(0.0..0.5).contains(&v) {
                return Err(SettingsError::BadValue {
                    field: f,
                    value: v,
                    expected: "in [0, 0.5)",
                });
            }
        }
        if self.max_time.is_nan() || self.max_time <= 0.0 {
            return Err(SettingsError::BadValue {
                field: "max_time",
                value: self.max_time,
                expected: "> 0 (may be inf)",
            });
        }
        in_open_unit("line_search.armijo", self.line_search.armijo)?;
        in_open_unit("line_search.backtrack", self.line_search.backtrack)?;
        in_open_unit("line_search.min_step", self.line_search.min_step)?;
        in_open_unit("penalty.rho", self.penalty.rho)?;
        in_open_unit("regularization.decrease", self.regularization.decrease)?;
        let r = &self.regularization;
        for (f, v) in [
            ("regularization.increase", r.increase),
            ("regularization.first_increase", r.first_increase),
            ("penalty.elastic_increase", self.penalty.elastic_increase),
        ] {
            if !(v.is_finite() && v > 1.0) {
                return Err(SettingsError::BadValue {
                    field: f,
                    value: v,
                    expected: "finite and > 1",
                });
            }
        }
        if !(r.delta_floor.is_finite() && r.delta_floor >= 0.0) {
            return Err(SettingsError::BadValue {
                field: "regularization.delta_floor",
                value: r.delta_floor,
                expected: "finite and >= 0",
            });
        }
        if self.penalty.initial > self.penalty.max {
            return Err(SettingsError::BadValue {
                field: "penalty.initial",
                value: self.penalty.initial,
                expected: "<= penalty.max",
            });
        }
        if self.print_level > 2 {
            return Err(SettingsError::BadValue {
                field: "print_level",
                value: f64::from(self.print_level),
                expected: "0, 1 or 2",
            });
        }
        if !self.backend.is_available() {
            return Err(SettingsError::BackendUnavailable(self.backend.name()));
        }
        self.qp.validate().map_err(SettingsError::BadField)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_roundtrip_through_toml() {
        let s = SqpSettings::default();
        s.validate().unwrap();
        let text = toml::to_string(&s).unwrap();
        let back: SqpSettings = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn partial_tables_and_typos() {
        let s: SqpSettings =
            toml::from_str("backend = \"clarabel\"\nmax_iter = 7\n[line_search]\narmijo = 0.01")
                .unwrap();
        assert_eq!(s.max_iter, 7);
        assert_eq!(s.line_search.armijo, 0.01);
        assert_eq!(s.tol_primal, 1e-8);
        assert!(toml::from_str::<SqpSettings>("max_iters = 7").is_err());
        assert!(toml::from_str::<SqpSettings>("backend = \"gurobi\"").is_err());
    }

    #[test]
    fn validate_names_the_bad_field() {
        let s = SqpSettings { tol_dual: -1.0, ..SqpSettings::default() };
        assert!(matches!(s.validate(), Err(SettingsError::BadValue { field: "tol_dual", .. })));
        let mut s = SqpSettings::default();
        s.line_search.backtrack = 1.5;
        assert!(matches!(
            s.validate(),
            Err(SettingsError::BadValue { field: "line_search.backtrack", .. })
        ));
        let s = SqpSettings { backend: QpBackend::Osqp, ..SqpSettings::default() };
        assert_eq!(s.validate().is_ok(), cfg!(feature = "osqp"));
    }
}
