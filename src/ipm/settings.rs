//! Interior-point settings.
//!
//! The entry point here is [`IpmSettings`]; its [`Default`] is the documented default and
//! [`IpmSettings::validate`] runs when a solver is built. The names and defaults follow IPOPT
//! (Wächter and Biegler, Math. Prog. 106, 2006) where the algorithm is the same.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How the barrier parameter μ is driven to zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MuStrategy {
    /// Fiacco-McCormick: μ is fixed until the barrier problem is solved to `kappa_eps · μ`, then
    /// `μ ← max(tol / 10, min(kappa_mu · μ, μ^theta_mu))` (IPOPT's default).
    Monotone,
    /// Mehrotra's rule each iteration: `μ = σ · (sᵀz / n_b)`, `σ = (μ_aff / μ_avg)³` from an
    /// affine-scaling predictor solved with the same factorization, never below the monotone
    /// rule's target for the current barrier error; falls back to the monotone rule while the
    /// KKT error does not decrease (see [`crate::ipm`]).
    #[default]
    Adaptive,
}

/// Filter line search (IPOPT's names and defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LineSearchSettings {
    /// Sufficient decrease of the violation. Default `1e-5`.
    pub gamma_theta: f64,
    /// Sufficient decrease of the barrier objective. Default `1e-8`.
    pub gamma_phi: f64,
    /// Switching-condition constant. Default 1.
    pub delta: f64,
    /// Switching-condition exponent of θ. Default 1.1.
    pub s_theta: f64,
    /// Switching-condition exponent of the directional derivative. Default 2.3.
    pub s_phi: f64,
    /// Armijo constant. Default `1e-4`.
    pub eta_phi: f64,
    /// Largest violation accepted: `theta_max_factor · max(1, θ_0)`. Default `1e4`.
    pub theta_max_factor: f64,
    /// Violation below which the Armijo condition applies: `theta_min_factor · max(1, θ_0)`.
    /// Default `1e-4`.
    pub theta_min_factor: f64,
    /// Safety factor of the smallest step before the restoration phase. Default `0.05`.
    pub gamma_alpha: f64,
    /// Backtracking factor. Default 0.5.
    pub alpha_red: f64,
    /// Second-order corrections per line search. Default 4.
    pub max_soc: u32,
    /// Each correction must reduce the violation by this factor. Default 0.99.
    pub kappa_soc: f64,
}

impl Default for LineSearchSettings {
    fn default() -> Self {
        Self {
            gamma_theta: 1e-5,
            gamma_phi: 1e-8,
            delta: 1.0,
            s_theta: 1.1,
            s_phi: 2.3,
            eta_phi: 1e-4,
            theta_max_factor: 1e4,
            theta_min_factor: 1e-4,
            gamma_alpha: 0.05,
            alpha_red: 0.5,
            max_soc: 4,
            kappa_soc: 0.99,
        }
    }
}

/// Inertia correction: the primal shift `δ_w` (IPOPT's schedule).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegularizationSettings {
    /// First shift tried. Default `1e-4`.
    pub delta_w_first: f64,
    /// Smallest shift. Default `1e-20`.
    pub delta_w_min: f64,
    /// Largest shift; beyond it the step fails. Default `1e40`.
    pub delta_w_max: f64,
    /// Factor of the last successful shift at the next first try. Default `1/3`.
    pub kappa_w_minus: f64,
    /// Growth of the shift. Default 8.
    pub kappa_w_plus: f64,
    /// Growth of the shift when the last iteration needed none. Default 100.
    pub kappa_w_plus_first: f64,
}

impl Default for RegularizationSettings {
    fn default() -> Self {
        Self {
            delta_w_first: 1e-4,
            delta_w_min: 1e-20,
            delta_w_max: 1e40,
            kappa_w_minus: 1.0 / 3.0,
            kappa_w_plus: 8.0,
            kappa_w_plus_first: 100.0,
        }
    }
}

/// Feasibility restoration (IPOPT's restoration problem, see [`crate::ipm`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RestorationSettings {
    /// Penalty `ρ` of the elastic slacks. Default 1000.
    pub rho: f64,
    /// Restoration succeeds once the violation is below this fraction of the violation where
    /// it started (and the original filter accepts the point). Default 0.9.
    pub required_reduction: f64,
    /// Iteration limit of one restoration phase. Default 300.
    pub max_iter: usize,
    /// The problem is declared locally infeasible when the restoration phase converges (its
    /// barrier error below `tol`) at a violation above `infeasibility_tol` (scaled, ∞-norm).
    /// In the certificate check, a relaxed row counts as violated (its multiplier fixed to the
    /// sign of its residual) above `infeasibility_tol · max(1, ‖c̃‖∞)`. Default `1e-6`.
    pub infeasibility_tol: f64,
    /// ... and only if the explicit check of the certificate passes: the projected l1
    /// gradient of the violation ([`crate::ipm::IpmInfeasibility::stationarity`]) is at most
    /// this. The same check runs where the restoration phase stops without converging; if it
    /// passes there, the end is `locally_infeasible` too. Default `1e-6`.
    pub stationarity_tol: f64,
    /// Where the check fails at the iterate, it is repeated with the variables that lie within
    /// `certificate_snap · max(1, |bound|)` of a bound (toward which the violation's gradient
    /// pushes them) moved onto it, and the least-squares multipliers of the l1 violation there
    /// (see [`crate::ipm`]). Default `1e-4`.
    pub certificate_snap: f64,
}

impl Default for RestorationSettings {
    fn default() -> Self {
        Self {
            rho: 1000.0,
            required_reduction: 0.9,
            max_iter: 300,
            infeasibility_tol: 1e-6,
            stationarity_tol: 1e-6,
            certificate_snap: 1e-4,
        }
    }
}

/// Interior-point settings (tolerances on the scaled problem unless marked unscaled).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IpmSettings {
    /// Overall tolerance on the scaled KKT error `E_0`. Default `1e-8`.
    pub tol: f64,
    /// Unscaled max constraint violation at a solution. Default `1e-8`.
    pub constr_viol_tol: f64,
    /// Unscaled max dual infeasibility at a solution. Default 1.
    pub dual_inf_tol: f64,
    /// Unscaled max complementarity at a solution. Default `1e-8`.
    pub compl_inf_tol: f64,
    /// Acceptable KKT error: the solve ends `acceptable` after `acceptable_iter` consecutive
    /// iterates below it. Default `1e-6`.
    pub acceptable_tol: f64,
    /// See [`IpmSettings::acceptable_tol`]. Default 15.
    pub acceptable_iter: usize,
    /// Iteration limit. Default 1000.
    pub max_iter: usize,
    /// Wall-time limit in seconds, checked before every iteration, between line-search trials
    /// and in the restoration phase. Default `+inf`.
    pub max_time: f64,
    /// 0: quiet; 1: iteration log; 2: also line-search and inertia details. Default 0.
    pub print_level: u8,
    /// Barrier strategy. Default `adaptive` (fewer iterations on every lift measured, see the
    /// README).
    pub mu_strategy: MuStrategy,
    /// Initial barrier parameter. Default 0.1.
    pub mu_init: f64,
    /// Smallest barrier parameter (0: see [`IpmSettings::mu_floor`]). Default 0.
    pub mu_min: f64,
    /// Linear decrease factor of the monotone rule. Default 0.2.
    pub kappa_mu: f64,
    /// Superlinear decrease exponent of the monotone rule. Default 1.5.
    pub theta_mu: f64,
    /// The barrier problem counts as solved when its error is below `kappa_eps · μ`. Default 10.
    pub kappa_eps: f64,
    /// Smallest fraction-to-the-boundary factor (`τ = max(tau_min, 1 − μ)`). Default 0.99.
    pub tau_min: f64,
    /// Starting points closer than `min(bound_push · max(1, |bound|), bound_frac · (x_u − x_l))`
    /// to a bound are moved that far inside. Default `1e-2`.
    pub bound_push: f64,
    /// See [`IpmSettings::bound_push`]. Default `1e-2`.
    pub bound_frac: f64,
    /// Bounds are relaxed by this factor times `max(1, |bound|)`. Default `1e-8`.
    pub bound_relax_factor: f64,
    /// Initial bound multipliers. Default 1.
    pub bound_mult_init: f64,
    /// Bound multipliers are kept within `[μ / (κ s), κ μ / s]`. Default `1e10`.
    pub kappa_sigma: f64,
    /// Initial constraint multipliers from least squares, discarded (set to 0) if larger than
    /// this. Default `1e3`.
    pub lambda_init_max: f64,
    /// Gradient-based scaling of the objective and each constraint at the start. Default `true`.
    pub scaling: bool,
    /// Target largest gradient entry after scaling. Default 100.
    pub scaling_max_gradient: f64,
    /// Smallest scale factor. Default `1e-8`.
    pub scaling_min_factor: f64,
    /// Inertia correction: when the exact Hessian has the wrong inertia, blend it toward the
    /// backend's convex model (weights 1/4, then 0) before shifting it by `δ_w`. Default
    /// `true`.
    pub curvature_fallback: bool,
    /// Line search.
    pub line_search: LineSearchSettings,
    /// Inertia correction.
    pub regularization: RegularizationSettings,
    /// Restoration phase.
    pub restoration: RestorationSettings,
}

impl Default for IpmSettings {
    fn default() -> Self {
        Self {
            tol: 1e-8,
            constr_viol_tol: 1e-8,
            dual_inf_tol: 1.0,
            compl_inf_tol: 1e-8,
            acceptable_tol: 1e-6,
            acceptable_iter: 15,
            max_iter: 1000,
            max_time: f64::INFINITY,
            print_level: 0,
            mu_strategy: MuStrategy::Adaptive,
            mu_init: 0.1,
            mu_min: 0.0,
            kappa_mu: 0.2,
            theta_mu: 1.5,
            kappa_eps: 10.0,
            tau_min: 0.99,
            bound_push: 1e-2,
            bound_frac: 1e-2,
            bound_relax_factor: 1e-8,
            bound_mult_init: 1.0,
            kappa_sigma: 1e10,
            lambda_init_max: 1e3,
            scaling: true,
            scaling_max_gradient: 100.0,
            scaling_min_factor: 1e-8,
            curvature_fallback: true,
            line_search: LineSearchSettings::default(),
            regularization: RegularizationSettings::default(),
            restoration: RestorationSettings::default(),
        }
    }
}

/// A settings field is out of range.
#[derive(Debug, Error, PartialEq)]
pub enum IpmSettingsError {
    /// `field` has `value`, outside `expected`.
    #[error("IPM setting {field} = {value} is invalid: expected {expected}")]
    BadValue {
        /// Field name (dotted path).
        field: &'static str,
        /// Given value.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
}

fn check(
    field: &'static str,
    v: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), IpmSettingsError> {
    if ok {
        Ok(())
    } else {
        Err(IpmSettingsError::BadValue { field, value: v, expected })
    }
}

impl IpmSettings {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), IpmSettingsError> {
        let ls = &self.line_search;
        let rg = &self.regularization;
        let rs = &self.restoration;
        for (f, v) in [
            ("tol", self.tol),
            ("constr_viol_tol", self.constr_viol_tol),
            ("dual_inf_tol", self.dual_inf_tol),
            ("compl_inf_tol", self.compl_inf_tol),
            ("acceptable_tol", self.acceptable_tol),
            ("mu_init", self.mu_init),
            ("kappa_eps", self.kappa_eps),
            ("bound_mult_init", self.bound_mult_init),
            ("kappa_sigma", self.kappa_sigma),
            ("lambda_init_max", self.lambda_init_max),
            ("scaling_max_gradient", self.scaling_max_gradient),
            ("scaling_min_factor", self.scaling_min_factor),
            ("line_search.gamma_theta", ls.gamma_theta),
            ("line_search.gamma_phi", ls.gamma_phi),
            ("line_search.delta", ls.delta),
            ("line_search.eta_phi", ls.eta_phi),
            ("line_search.theta_max_factor", ls.theta_max_factor),
            ("line_search.theta_min_factor", ls.theta_min_factor),
            ("line_search.gamma_alpha", ls.gamma_alpha),
            ("regularization.delta_w_first", rg.delta_w_first),
            ("regularization.delta_w_min", rg.delta_w_min),
            ("regularization.delta_w_max", rg.delta_w_max),
            ("restoration.rho", rs.rho),
            ("restoration.infeasibility_tol", rs.infeasibility_tol),
            ("restoration.stationarity_tol", rs.stationarity_tol),
            ("restoration.certificate_snap", rs.certificate_snap),
        ] {
            check(f, v, v.is_finite() && v > 0.0, "finite and > 0")?;
        }
        for (f, v) in [
            ("kappa_mu", self.kappa_mu),
            ("tau_min", self.tau_min),
            ("line_search.alpha_red", ls.alpha_red),
            ("line_search.kappa_soc", ls.kappa_soc),
            ("regularization.kappa_w_minus", rg.kappa_w_minus),
            ("restoration.required_reduction", rs.required_reduction),
        ] {
            check(f, v, v > 0.0 && v < 1.0, "in (0, 1)")?;
        }
        for (f, v) in [
            ("theta_mu", self.theta_mu),
            ("line_search.s_theta", ls.s_theta),
            ("regularization.kappa_w_plus", rg.kappa_w_plus),
            ("regularization.kappa_w_plus_first", rg.kappa_w_plus_first),
        ] {
            check(f, v, v.is_finite() && v > 1.0, "finite and > 1")?;
        }
        check(
            "line_search.s_phi",
            ls.s_phi,
            ls.s_phi.is_finite() && ls.s_phi >= 1.0,
            "finite and >= 1",
        )?;
        check(
            "line_search.theta_min_factor",
            ls.theta_min_factor,
            ls.theta_min_factor < ls.theta_max_factor,
            "< line_search.theta_max_factor",
        )?;
        check(
            "regularization.delta_w_first",
            rg.delta_w_first,
            rg.delta_w_min <= rg.delta_w_first && rg.delta_w_first <= rg.delta_w_max,
            "between delta_w_min and delta_w_max",
        )?;
        for (f, v) in [
            ("bound_push", self.bound_push),
            ("bound_frac", self.bound_frac),
            ("bound_relax_factor", self.bound_relax_factor),
        ] {
            check(f, v, (0.0..0.5).contains(&v), "in [0, 0.5)")?;
        }
        check("bound_push", self.bound_push, self.bound_push > 0.0, "> 0")?;
        check(
            "mu_min",
            self.mu_min,
            self.mu_min.is_finite() && self.mu_min >= 0.0,
            "finite and >= 0",
        )?;
        check("max_time", self.max_time, self.max_time > 0.0, "> 0 (may be inf)")?;
        check("print_level", f64::from(self.print_level), self.print_level <= 2, "0, 1 or 2")?;
        Ok(())
    }

    /// The smallest barrier parameter for objective scale `sf`: `mu_min`, or (when it is 0)
    /// `min(tol, compl_inf_tol · sf) / (kappa_eps + 1)`, low enough for both the scaled and the
    /// unscaled complementarity tests.
    pub fn mu_floor(&self, sf: f64) -> f64 {
        if self.mu_min > 0.0 {
            self.mu_min
        } else {
            self.tol.min(self.compl_inf_tol * sf) / (self.kappa_eps + 1.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_roundtrip_through_toml() {
        let s = IpmSettings::default();
        s.validate().unwrap();
        let text = toml::to_string(&s).unwrap();
        let back: IpmSettings = toml::from_str(&text).unwrap();
        assert_eq!(back, s);
        assert!(toml::from_str::<IpmSettings>("max_iters = 3").is_err());
    }

    #[test]
    fn validate_names_the_bad_field() {
        let s = IpmSettings { tau_min: 1.5, ..IpmSettings::default() };
        assert!(matches!(s.validate(), Err(IpmSettingsError::BadValue { field: "tau_min", .. })));
        let mut s = IpmSettings::default();
        s.line_search.s_theta = 1.0;
        assert!(matches!(
            s.validate(),
            Err(IpmSettingsError::BadValue { field: "line_search.s_theta", .. })
        ));
        let s = IpmSettings { max_time: -1.0, ..IpmSettings::default() };
        assert!(matches!(s.validate(), Err(IpmSettingsError::BadValue { field: "max_time", .. })));
    }
}
