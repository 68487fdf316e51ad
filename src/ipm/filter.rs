//! The Wächter-Biegler filter of the line search, in `(θ, φ)`: constraint violation and barrier
//! objective.
//!
//! The entry point here is [`Filter`] with [`Filter::accepts_trial`] (IPOPT's acceptance test:
//! the switching condition, Armijo on φ when it holds and θ is small, sufficient decrease of θ
//! or φ otherwise, and the filter itself).

use super::settings::LineSearchSettings;

/// The current iterate as the line search sees it.
#[derive(Debug, Clone, Copy)]
pub struct LineSearchPoint {
    /// Violation θ = ‖c‖₁ at the iterate.
    pub theta: f64,
    /// Barrier objective φ at the iterate.
    pub phi: f64,
    /// Directional derivative ∇φᵀdx of the step.
    pub slope: f64,
}

/// What an accepted trial point was accepted for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Acceptance {
    /// The switching condition held and φ decreased by Armijo: the filter is not augmented.
    Armijo,
    /// Sufficient decrease of θ or φ: the filter is augmented by the current point.
    Decrease,
}

/// The filter: pairs `(θ_j, φ_j)`; a point is acceptable if for every pair it has `θ < θ_j` or
/// `φ < φ_j`.
#[derive(Debug, Clone, Default)]
pub struct Filter {
    entries: Vec<(f64, f64)>,
    /// Violations above this are never accepted.
    pub theta_max: f64,
    /// Below this violation the Armijo condition is required of switching steps.
    pub theta_min: f64,
}

impl Filter {
    /// An empty filter with `θ_max` and `θ_min` from the violation at the start.
    pub fn new(ls: &LineSearchSettings, theta0: f64) -> Self {
        Self {
            entries: Vec::new(),
            theta_max: ls.theta_max_factor * theta0.max(1.0),
            theta_min: ls.theta_min_factor * theta0.max(1.0),
        }
    }

    /// Forgets all entries (done when μ changes).
    pub fn reset(&mut self) {
        self.entries.clear();
    }

    /// Is `(θ, φ)` acceptable to the filter (entries only)?
    pub fn acceptable(&self, theta: f64, phi: f64) -> bool {
        theta <= self.theta_max && self.entries.iter().all(|&(t, p)| theta < t || phi < p)
    }

    /// Adds the envelope of the current point `(θ (1 − γ_θ), φ − γ_φ θ)`.
    pub fn augment(&mut self, ls: &LineSearchSettings, theta: f64, phi: f64) {
        let (t, p) = (theta * (1.0 - ls.gamma_theta), phi - ls.gamma_phi * theta);
        self.entries.retain(|&(tj, pj)| !(tj >= t && pj >= p));
        self.entries.push((t, p));
    }

    /// Does the switching condition hold for step length `alpha`?
    fn switching(ls: &LineSearchSettings, cur: &LineSearchPoint, alpha: f64) -> bool {
        cur.slope < 0.0
            && alpha * (-cur.slope).powf(ls.s_phi) > ls.delta * cur.theta.powf(ls.s_theta)
    }

    /// IPOPT's acceptance test of the trial point `(θ_t, φ_t)` at step length `alpha`, with
    /// `alpha_armijo` the step length the Armijo condition uses (the first trial's for a
    /// second-order correction).
    pub fn accepts_trial(
        &self,
        ls: &LineSearchSettings,
        cur: &LineSearchPoint,
        alpha: f64,
        alpha_armijo: f64,
        theta_t: f64,
        phi_t: f64,
    ) -> Option<Acceptance> {
        if !(theta_t.is_finite() && phi_t.is_finite() && self.acceptable(theta_t, phi_t)) {
            return None;
        }
        if Self::switching(ls, cur, alpha) && cur.theta <= self.theta_min {
            let armijo = phi_t - cur.phi
                <= ls.eta_phi * alpha_armijo * cur.slope + 10.0 * f64::EPSILON * cur.phi.abs();
            return armijo.then_some(Acceptance::Armijo);
        }
        let decrease = theta_t <= (1.0 - ls.gamma_theta) * cur.theta
            || phi_t <= cur.phi - ls.gamma_phi * cur.theta;
        decrease.then_some(Acceptance::Decrease)
    }

    /// The smallest step length before the line search gives up (IPOPT's `α_min`).
    pub fn min_step(&self, ls: &LineSearchSettings, cur: &LineSearchPoint) -> f64 {
        let mut a = ls.gamma_theta;
        if cur.slope < 0.0 {
            a = a.min(ls.gamma_phi * cur.theta / -cur.slope);
            if cur.theta <= self.theta_min {
                a = a.min(ls.delta * cur.theta.powf(ls.s_theta) / (-cur.slope).powf(ls.s_phi));
            }
        }
        ls.gamma_alpha * a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominated_points_are_rejected_and_the_envelope_is_kept_minimal() {
        let ls = LineSearchSettings::default();
        let mut f = Filter::new(&ls, 1.0);
        f.augment(&ls, 1.0, 5.0);
        assert!(!f.acceptable(1.0, 5.0));
        assert!(f.acceptable(0.5, 6.0));
        assert!(f.acceptable(2.0, 4.0));
        assert!(!f.acceptable(2.0, 6.0));
        // A dominating entry replaces the dominated one.
        f.augment(&ls, 0.5, 4.0);
        assert_eq!(f.entries.len(), 1);
        assert!(!f.acceptable(1e5, 0.0), "above theta_max");
    }

    #[test]
    fn armijo_applies_to_switching_steps_at_small_violation() {
        let ls = LineSearchSettings::default();
        let f = Filter::new(&ls, 1.0);
        let cur = LineSearchPoint { theta: 0.0, phi: 1.0, slope: -1.0 };
        // Decrease of φ by less than the Armijo amount is rejected ...
        assert_eq!(f.accepts_trial(&ls, &cur, 1.0, 1.0, 0.0, 1.0 - 1e-6), None);
        // ... by more accepted as an Armijo step.
        assert_eq!(f.accepts_trial(&ls, &cur, 1.0, 1.0, 0.0, 0.5), Some(Acceptance::Armijo));
        // Far from feasibility a reduction of θ suffices.
        let cur = LineSearchPoint { theta: 10.0, phi: 1.0, slope: 1.0 };
        assert_eq!(f.accepts_trial(&ls, &cur, 1.0, 1.0, 5.0, 2.0), Some(Acceptance::Decrease));
        assert_eq!(f.accepts_trial(&ls, &cur, 1.0, 1.0, 10.0, 2.0), None);
    }
}
