//! Filter line search (Wächter & Biegler 2005/2006, as in IPOPT) on the SQP step.
//!
//! The entry point here is `Solver::filter_search`. A trial point `x + α d` with violation
//! `θ_t` (l1 norm, scaled problem) and objective `f_t` is accepted when
//! - no single constraint is violated by more than `θ_max` (a max-norm safeguard, so that it
//!   does not tighten as the problem grows: an l1 cap rejects a step of a 240-interval OCP
//!   that it accepts at 30 intervals), and the objective did not grow by more than
//!   `obj_max_inc` orders of magnitude;
//! - if the *switching condition* `∇fᵀd < 0` and `α (−∇fᵀd)^s_φ > δ θ^s_θ` holds at a nearly
//!   feasible point (`θ ≤ θ_min`): the Armijo condition `f_t ≤ f + η α ∇fᵀd` (an "f-type" step);
//!   otherwise sufficient decrease of either measure, `θ_t ≤ (1 − γ_θ) θ` or
//!   `f_t ≤ f − γ_φ θ`;
//! - and the pair is acceptable to the filter: for every entry `(θ_j, f_j)` (stored with the
//!   margins applied), `θ_t ≤ θ_j` or `f_t ≤ f_j`.
//!
//! After a step that is not f-type the current pair enters the filter. If the full step is
//! rejected and did not reduce `θ`, up to `max_soc` second-order corrections are tried (each
//! shifts the QP's constraint bounds by the violation at the last corrected point, as long as
//! the violation falls by `kappa_soc`). If `α` falls below IPOPT's estimate of the smallest
//! useful step (times `gamma_alpha`), the search fails and the solver enters restoration: the
//! elastic QP with the l1 merit line search, until an iterate is acceptable to the filter
//! (augmented by the point where restoration started). After `reset_trigger` consecutive
//! iterations whose first trial point only the filter rejected, the filter is emptied (IPOPT's
//! filter reset heuristic, at most `max_resets` times).

use super::kkt::violation;
use super::merit::Search;
use super::settings::FilterSettings;
use super::state::{Filter, Solver};
use crate::nlp::Nlp;

/// Verdict on one trial point.
enum Verdict {
    Accept {
        f_type: bool,
    },
    /// Not a sufficient decrease with respect to the current iterate (or beyond `θ_max`).
    RejectCurrent,
    /// Acceptable to the current iterate, not to the filter.
    RejectFilter,
}

/// `a ≤ b` up to rounding relative to `base` (IPOPT's `Compare_le`).
fn le(a: f64, b: f64, base: f64) -> bool {
    a - b <= 10.0 * f64::EPSILON * base.abs().max(1.0)
}

impl Filter {
    /// Empties the filter for a solve starting with violation `theta0` (l1 norm) whose largest
    /// single violation is `theta0_max`.
    pub(crate) fn reset(&mut self, theta0: f64, theta0_max: f64, fs: &FilterSettings) {
        self.entries.clear();
        self.theta_max = fs.theta_max_factor * theta0_max.max(1.0);
        self.theta_min = fs.theta_min_factor * theta0.max(1.0);
        self.restoration = false;
        self.rejections = 0;
        self.resets = 0;
    }

    /// True if `(theta, f)` (l1 violation, objective) is acceptable to the filter and the
    /// largest single violation `theta_mx` is within `theta_max`.
    pub(crate) fn acceptable(&self, theta: f64, theta_mx: f64, f: f64) -> bool {
        theta_mx <= self.theta_max && self.entries.iter().all(|&(tj, fj)| theta <= tj || f <= fj)
    }

    /// Adds the pair `(theta, f)` with its margins, dropping the entries it dominates.
    pub(crate) fn add(&mut self, theta: f64, f: f64, fs: &FilterSettings) {
        let t = (1.0 - fs.gamma_theta) * theta;
        let g = f - fs.gamma_phi * theta;
        self.entries.retain(|&(tj, fj)| !(tj >= t && fj >= g));
        self.entries.push((t, g));
    }

    /// Number of entries.
    pub(crate) fn len(&self) -> usize {
        self.entries.len()
    }
}

impl Solver {
    /// The filter's verdict on a trial point `(theta_t, ft)` (largest single violation
    /// `theta_t_mx`) at step length `alpha`, from the current `(theta, f)` with directional
    /// derivative `gd = ∇fᵀd`.
    fn verdict(
        &self,
        theta: f64,
        f: f64,
        gd: f64,
        alpha: f64,
        (theta_t, theta_t_mx): (f64, f64),
        ft: f64,
    ) -> Verdict {
        let fs = &self.settings.filter;
        if theta_t_mx > self.filter.theta_max {
            return Verdict::RejectCurrent;
        }
        if ft > f && (ft - f).log10() > fs.obj_max_inc + f.abs().max(1.0).log10() {
            return Verdict::RejectCurrent;
        }
        let switching =
            gd < 0.0 && alpha * (-gd).powf(fs.s_phi) > fs.delta * theta.powf(fs.s_theta);
        let f_type = switching && theta <= self.filter.theta_min;
        let ok = if f_type {
            le(ft - f, self.settings.line_search.armijo * alpha * gd, f)
        } else {
            le(theta_t, (1.0 - fs.gamma_theta) * theta, theta)
                || le(ft - f, -fs.gamma_phi * theta, f)
        };
        if !ok {
            Verdict::RejectCurrent
        } else if !self.filter.acceptable(theta_t, theta_t_mx, ft) {
            Verdict::RejectFilter
        } else {
            Verdict::Accept { f_type }
        }
    }

    /// IPOPT's smallest useful step length (times `gamma_alpha`).
    fn alpha_min(&self, theta: f64, gd: f64) -> f64 {
        let fs = &self.settings.filter;
        let mut a = fs.gamma_theta;
        if gd < 0.0 {
            a = a.min(fs.gamma_phi * theta / -gd);
            if theta <= self.filter.theta_min {
                a = a.min(fs.delta * theta.powf(fs.s_theta) / (-gd).powf(fs.s_phi));
            }
        }
        (fs.gamma_alpha * a).max(self.settings.line_search.min_step)
    }

    /// Backtracking filter line search along `w.d` with second-order corrections; the accepted
    /// point is in `w.xt`, `w.ft`, `w.ct` (and `w.d` is the step taken).
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn filter_search<N: Nlp + ?Sized>(&mut self, nlp: &mut N) -> Search {
        let ls = self.settings.line_search.clone();
        let fs = self.settings.filter.clone();
        let (theta, _) = violation(&self.w.c, &self.w.cl, &self.w.cu);
        let f = self.w.f;
        let gd: f64 = self.w.g.iter().zip(&self.w.d).map(|(a, b)| a * b).sum();
        let tiny = (0..self.n)
            .all(|j| self.w.d[j].abs() <= 10.0 * f64::EPSILON * (1.0 + self.w.x[j].abs()));
        let alpha_min = self.alpha_min(theta, gd);
        let mut alpha = 1.0;
        let mut nonfinite = true;
        let mut first = true;
        loop {
            if alpha < alpha_min {
                return Search::Failed { nonfinite };
            }
            let w = &mut self.w;
            for j in 0..self.n {
                w.xt[j] = (w.x[j] + alpha * w.d[j]).clamp(w.xl[j], w.xu[j]);
            }
            self.step_work.trials += 1;
            let ft = match self.ev.functions(nlp, &w.xt, &mut w.ct) {
                Ok(ft) => ft,
                Err(e) => {
                    self.log.note(format_args!("trial point rejected: {e}"));
                    first = false;
                    alpha *= ls.backtrack;
                    continue;
                }
            };
            nonfinite = false;
            w.ft = ft;
            if tiny {
                // The step is at the rounding level of x: nothing to decide.
                return Search::Accepted { alpha, soc: false, f_type: true };
            }
            let (theta_t, theta_t_mx) = violation(&w.ct, &w.cl, &w.cu);
            let v = self.verdict(theta, f, gd, alpha, (theta_t, theta_t_mx), ft);
            if first {
                self.count_filter_rejection(matches!(v, Verdict::RejectFilter), &fs);
            }
            if let Verdict::Accept { f_type } = v {
                return Search::Accepted { alpha, soc: false, f_type };
            }
            if first && ls.second_order_correction && self.m > 0 && theta_t >= theta {
                if let Some(f_type) = self.filter_soc(nlp, theta, f, gd, theta_t) {
                    return Search::Accepted { alpha: 1.0, soc: true, f_type };
                }
            }
            first = false;
            alpha *= ls.backtrack;
        }
    }

    /// Up to `max_soc` second-order corrections of the rejected full step; on acceptance the
    /// corrected point is in `w.xt` and `w.d` is the corrected step.
    #[allow(clippy::too_many_arguments)]
    fn filter_soc<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        theta: f64,
        f: f64,
        gd: f64,
        theta_full: f64,
    ) -> Option<bool> {
        let fs = self.settings.filter.clone();
        let mut theta_old = theta_full;
        for p in 0..fs.max_soc {
            if !self.soc_point(nlp, p > 0) {
                return None;
            }
            let w = &self.w;
            let soc = violation(&w.ct, &w.cl, &w.cu);
            let theta_soc = soc.0;
            if let Verdict::Accept { f_type } = self.verdict(theta, f, gd, 1.0, soc, w.ft) {
                self.w.d.copy_from_slice(&self.w.dsoc);
                return Some(f_type);
            }
            if theta_soc > fs.kappa_soc * theta_old {
                return None;
            }
            theta_old = theta_soc;
        }
        None
    }

    /// IPOPT's filter reset heuristic: called once per iteration with whether the first trial
    /// point was rejected by the filter alone.
    fn count_filter_rejection(&mut self, by_filter: bool, fs: &FilterSettings) {
        let fl = &mut self.filter;
        if !by_filter {
            fl.rejections = 0;
            return;
        }
        fl.rejections += 1;
        if fs.reset_trigger > 0 && fl.rejections >= fs.reset_trigger && fl.resets < fs.max_resets {
            fl.entries.clear();
            fl.rejections = 0;
            fl.resets += 1;
            self.log.note(format_args!("filter reset {}", fl.resets));
        }
    }

    /// Filter bookkeeping after a step from the current point (`w.x`) to the accepted trial
    /// point (`w.xt`): restoration steps (elastic) enter and leave the restoration phase,
    /// other steps that are not f-type add the current pair.
    pub(crate) fn update_filter(&mut self, elastic: bool, f_type: bool) {
        let fs = self.settings.filter.clone();
        let w = &self.w;
        let (theta, _) = violation(&w.c, &w.cl, &w.cu);
        let (theta_t, theta_t_mx) = violation(&w.ct, &w.cl, &w.cu);
        let (f, ft) = (w.f, w.ft);
        if elastic {
            if !self.filter.restoration {
                self.filter.add(theta, f, &fs);
                self.filter.restoration = true;
                self.log.note(format_args!("restoration phase starts at theta {theta:.3e}"));
            }
            if self.filter.acceptable(theta_t, theta_t_mx, ft) {
                self.filter.restoration = false;
                self.log.note(format_args!("restoration phase ends at theta {theta_t:.3e}"));
            }
        } else if !f_type {
            self.filter.add(theta, f, &fs);
            self.log.note(format_args!("filter: {} entries", self.filter.len()));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filter_keeps_only_nondominated_entries_with_margins() {
        let fs = FilterSettings::default();
        let mut fl = Filter::default();
        fl.reset(2.0, 2.0, &fs);
        assert_eq!(fl.theta_max, 2e3);
        assert!(fl.acceptable(1.0, 1.0, 10.0));
        fl.add(1.0, 10.0, &fs);
        // Dominated by the entry (with margins): worse in both measures.
        assert!(!fl.acceptable(1.0, 1.0, 10.0));
        assert!(!fl.acceptable(1.5, 1.5, 11.0));
        // Better in one measure.
        assert!(fl.acceptable(0.5, 0.5, 11.0));
        assert!(fl.acceptable(1.5, 1.5, 9.0));
        fl.add(0.5, 12.0, &fs);
        assert_eq!(fl.len(), 2);
        // This entry dominates both (smaller θ and smaller f): they are dropped.
        fl.add(0.1, 1.0, &fs);
        assert_eq!(fl.len(), 1);
        assert!(!fl.acceptable(0.1, 3e3, -1e9), "beyond theta_max");
        // The cap is on the largest single violation: a large l1 sum of small violations (a
        // long horizon) is not capped.
        let mut fl = Filter::default();
        fl.reset(2.0, 2.0, &fs);
        assert!(fl.acceptable(3e4, 1.0, 10.0), "l1 sum beyond theta_max, max-norm within");
    }
}
