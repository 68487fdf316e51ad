//! SQP settings.
//!
//! The entry point here is [`SqpSettings`]; its [`Default`] is the documented default and
//! [`SqpSettings::validate`] runs when a solver is built. In a TOML problem file the settings are a
//! partial `[solver]` table (unknown keys are errors), for example
//!
//! ```toml
//! [solver]
//! backend = "osqp"
//! max_iter = 100
//! hessian = "bfgs"
//! [solver.line_search]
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

/// How trial points are accepted (see [`crate::sqp`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Globalization {
    /// Backtracking on the l1 merit function `f + ν θ` (Armijo), with one second-order
    /// correction.
    Merit,
    /// Wächter-Biegler filter line search on `(θ, f)` with up to `filter.max_soc` second-order
    /// corrections; the elastic QP with the l1 merit is its restoration phase.
    #[default]
    Filter,
}

/// How the QP step is boxed (`|d_j| ≤ r · max(1, |x_j|)`, see [`crate::sqp`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepBox {
    /// `r = step_bound` after full steps; twice the relative length of the accepted step after
    /// a shortened one, doubling again after full steps.
    Adaptive,
    /// Always `r = step_bound`.
    Fixed,
    /// No box (only the variable bounds); the elastic QP's infeasibility test then uses `r = 1`.
    #[default]
    Off,
}

/// Which multipliers the next iterate gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DualStep {
    /// The QP's multipliers (full dual step), whatever the step length.
    #[default]
    Full,
    /// `λ + α (λ_QP − λ)` with the accepted primal step length `α` (IPOPT's `alpha_for_y =
    /// primal`).
    Primal,
}

/// Filter line search (Wächter & Biegler 2006, Section 2.3; IPOPT's defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterSettings {
    /// Margin `γ_θ` on the violation. Default `1e-5`.
    pub gamma_theta: f64,
    /// Margin `γ_φ` on the objective. Default `1e-8`.
    pub gamma_phi: f64,
    /// Switching condition `α (−∇fᵀd)^s_φ > δ θ^s_θ`: `δ`. Default 1.
    pub delta: f64,
    /// Exponent `s_θ`. Default 1.1.
    pub s_theta: f64,
    /// Exponent `s_φ` (`s_φ > 2 s_θ` keeps the fast local convergence). Default 2.3.
    pub s_phi: f64,
    /// Largest violation of any one constraint accepted (max-norm, scaled problem):
    /// `theta_max_factor · max(1, max_i v_i(x₀))`. Default `1e3`.
    pub theta_max_factor: f64,
    /// Below `theta_min_factor · max(1, θ₀)` objective steps need the Armijo condition.
    /// Default `1e-4`.
    pub theta_min_factor: f64,
    /// Smallest step before restoration: `gamma_alpha` times IPOPT's `α_min` estimate.
    /// Default 0.05.
    pub gamma_alpha: f64,
    /// Second-order corrections per step. Default 4.
    pub max_soc: u32,
    /// A further correction needs the violation to fall by this factor. Default 0.99.
    pub kappa_soc: f64,
    /// Reject trial points whose objective grows by more than this many orders of magnitude.
    /// Default 5.
    pub obj_max_inc: f64,
    /// Empty the filter after this many consecutive iterations whose first trial point the
    /// filter alone rejected (0 = never). Default 5.
    pub reset_trigger: u32,
    /// Most filter resets per solve. Default 5.
    pub max_resets: u32,
}

impl Default for FilterSettings {
    fn default() -> Self {
        Self {
            gamma_theta: 1e-5,
            gamma_phi: 1e-8,
            delta: 1.0,
            s_theta: 1.1,
            s_phi: 2.3,
            theta_max_factor: 1e3,
            theta_min_factor: 1e-4,
            gamma_alpha: 0.05,
            max_soc: 4,
            kappa_soc: 0.99,
            obj_max_inc: 5.0,
            reset_trigger: 5,
            max_resets: 5,
        }
    }
}

/// Backtracking line search (shared by both globalizations).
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
    /// A second-order correction's QP may take at most this many times the interior-point
    /// iterations of the step's own QP (with a QP backend that takes an iteration limit: the
    /// structured one); a correction stopped there is not taken, and the line search
    /// backtracks as after a rejected one. The correction shares the step's matrices, so it
    /// never costs much more than the step. Default 1.5 (measured, `sqp-solve solve` on copies
    /// of `problems/rh5_lift_15kg.toml`: the corrections that took longer than 1.5x their
    /// step's QP, 20-32 iterations after 8-13, were all rejected, and were the longest linear
    /// solves of the 15 and 20 kg lifts).
    pub soc_qp_iterations: f64,
}

impl Default for LineSearchSettings {
    fn default() -> Self {
        Self {
            armijo: 1e-4,
            backtrack: 0.5,
            min_step: 1e-10,
            second_order_correction: true,
            soc_qp_iterations: 1.5,
        }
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
    /// Wall-time limit in seconds: the solve ends `time_limit` before an iteration that would
    /// not end within it (predicted from the last iteration's duration). Default `+inf`.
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
    /// Globalization. Default `filter`.
    pub globalization: Globalization,
    /// Step-box policy. Default `off`.
    pub step_box: StepBox,
    /// Largest relative step box `|d_j| ≤ step_bound · max(1, |x_j|)` (policies `adaptive`
    /// and `fixed`, see [`crate::sqp`]). Default `1e3`; must stay below `1e19` (larger values
    /// count as infinite bounds).
    pub step_bound: f64,
    /// Multipliers of the next iterate. Default `full`.
    pub dual_step: DualStep,
    /// Hand the QPs to the backend in the variables `d_j / D_j`, with `D` the problem's
    /// typical magnitudes ([`crate::nlp::Nlp::variable_scales`]). Default `true`.
    pub variable_scaling: bool,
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
    /// Filter (globalization `filter`).
    pub filter: FilterSettings,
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
            globalization: Globalization::Filter,
            step_box: StepBox::Off,
            step_bound: 1e3,
            dual_step: DualStep::Full,
            variable_scaling: true,
            bound_push: 1e-2,
            bound_frac: 1e-2,
            scaling: true,
            scaling_max_gradient: 100.0,
            scaling_min_factor: 1e-8,
            tol_infeasibility: 1e-6,
            line_search: LineSearchSettings::default(),
            filter: FilterSettings::default(),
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
    ///
    /// Long by design: one independent check per field, in field order.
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
            ("filter.delta", self.filter.delta),
            ("filter.theta_max_factor", self.filter.theta_max_factor),
            ("filter.theta_min_factor", self.filter.theta_min_factor),
            ("filter.obj_max_inc", self.filter.obj_max_inc),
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
        let soc = self.line_search.soc_qp_iterations;
        if soc.is_nan() || soc <= 0.0 {
            return Err(SettingsError::BadValue {
                field: "line_search.soc_qp_iterations",
                value: soc,
                expected: "> 0 (may be inf)",
            });
        }
        in_open_unit("penalty.rho", self.penalty.rho)?;
        let f = &self.filter;
        in_open_unit("filter.gamma_theta", f.gamma_theta)?;
        in_open_unit("filter.gamma_phi", f.gamma_phi)?;
        in_open_unit("filter.gamma_alpha", f.gamma_alpha)?;
        in_open_unit("filter.kappa_soc", f.kappa_soc)?;
        if !(f.s_theta > 1.0 && f.s_theta.is_finite()) {
            return Err(SettingsError::BadValue {
                field: "filter.s_theta",
                value: f.s_theta,
                expected: "finite and > 1",
            });
        }
        if !(f.s_phi >= 1.0 && f.s_phi.is_finite()) {
            return Err(SettingsError::BadValue {
                field: "filter.s_phi",
                value: f.s_phi,
                expected: "finite and >= 1",
            });
        }
        if f.theta_min_factor >= f.theta_max_factor {
            return Err(SettingsError::BadValue {
                field: "filter.theta_min_factor",
                value: f.theta_min_factor,
                expected: "< filter.theta_max_factor",
            });
        }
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
