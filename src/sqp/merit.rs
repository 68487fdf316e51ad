//! Backtracking line search on the l1 merit function, and the second-order correction QP
//! shared with the filter line search.
//!
//! The entry point here is `Solver::line_search` (see [`crate::sqp`] for the algorithm).

use super::kkt::violation;
use super::state::Solver;
use crate::nlp::Nlp;
use std::time::Instant;

/// Result of a line search (`Solver::line_search`, `Solver::filter_search`).
pub(crate) enum Search {
    /// `w.xt`, `w.ft`, `w.ct` hold the accepted point.
    Accepted {
        /// Step length.
        alpha: f64,
        /// The point came from a second-order correction.
        soc: bool,
        /// Filter: the step was an objective ("f-type") step, which leaves the filter as is.
        f_type: bool,
    },
    /// No acceptable step; `nonfinite` if every rejection was a failed evaluation.
    Failed { nonfinite: bool },
}

impl Solver {
    /// Penalty update and backtracking line search on `φ = f + ν θ`, with a second-order
    /// correction of the full step. Returns the accepted point in `w.xt`, `w.ft`, `w.ct`.
    pub(crate) fn line_search<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        elastic: bool,
        theta_lin: f64,
    ) -> Search {
        let ls = self.settings.line_search.clone();
        let (theta1, _) = violation(&self.w.c, &self.w.cl, &self.w.cu);
        self.tmp_n.fill(0.0);
        self.asm.qp.P.sym_upper_mul_add(&self.w.d, &mut self.tmp_n);
        let dpd: f64 = self.tmp_n.iter().zip(&self.w.d).map(|(a, b)| a * b).sum();
        let gd: f64 = self.w.g.iter().zip(&self.w.d).map(|(a, b)| a * b).sum();
        let lin_red = (theta1 - theta_lin).max(0.0);
        let pen = &self.settings.penalty;
        if !elastic {
            // Exactness of the l1 penalty needs ν > ‖λ‖∞ (λ of the QP, i.e. of the new iterate).
            let lam_max = self.w.lam_qp.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if self.nu < 1.1 * lam_max {
                self.nu = (1.5 * lam_max).min(pen.max);
            }
        }
        if lin_red > 0.0 {
            let nu_req = (gd + 0.5 * dpd.max(0.0)) / ((1.0 - pen.rho) * lin_red);
            if self.nu < nu_req {
                self.nu = (1.5 * nu_req).min(pen.max);
            }
        }
        let nu = self.nu;
        let pred = -(gd + 0.5 * dpd) + nu * lin_red;
        let phi0 = self.w.f + nu * theta1;
        let tiny = 10.0 * f64::EPSILON * phi0.abs().max(1.0);
        let mut alpha = 1.0;
        let mut nonfinite = true;
        let mut first = true;
        loop {
            if alpha < ls.min_step {
                return Search::Failed { nonfinite };
            }
            let w = &mut self.w;
            for j in 0..self.n {
                w.xt[j] = (w.x[j] + alpha * w.d[j]).clamp(w.xl[j], w.xu[j]);
            }
            self.step_work.trials += 1;
            match self.ev.functions(nlp, &w.xt, &mut w.ct) {
                Ok(ft) => {
                    nonfinite = false;
                    w.ft = ft;
                    let (theta_t, _) = violation(&w.ct, &w.cl, &w.cu);
                    let phi_t = ft + nu * theta_t;
                    // With no predicted decrease (d ≈ 0 near a solution) only ask for no
                    // increase.
                    let target = phi0 - ls.armijo * alpha * pred.max(0.0) + tiny;
                    if phi_t <= target {
                        return Search::Accepted { alpha, soc: false, f_type: false };
                    }
                    if first
                        && ls.second_order_correction
                        && !elastic
                        && self.m > 0
                        && theta_t > theta1
                        && self.try_soc(nlp, phi0 - ls.armijo * pred + tiny, nu)
                    {
                        return Search::Accepted { alpha: 1.0, soc: true, f_type: false };
                    }
                }
                Err(e) => self.log.note(format_args!("trial point rejected: {e}")),
            }
            first = false;
            alpha *= ls.backtrack;
        }
    }

    /// Second-order correction: same QP matrices, constraint bounds shifted by the violation at
    /// `x + d`. On success the corrected point is in `w.xt`.
    fn try_soc<N: Nlp + ?Sized>(&mut self, nlp: &mut N, phi_target: f64, nu: f64) -> bool {
        if !self.soc_point(nlp, false) {
            return false;
        }
        let w = &mut self.w;
        let (theta_t, _) = violation(&w.ct, &w.cl, &w.cu);
        if w.ft + nu * theta_t <= phi_target {
            w.d.copy_from_slice(&w.dsoc);
            return true;
        }
        false
    }

    /// One second-order-correction QP: with `from_soc == false` the base step is `w.d` (and
    /// `w.ct` holds `g(x + d)`), else the last corrected step `w.dsoc` (and `w.ct` holds
    /// `g(x + dsoc)`). The QP keeps the matrices and shifts the constraint bounds,
    /// `g_l − g(x + d_b) + J d_b ≤ J d̂ ≤ g_u − g(x + d_b) + J d_b`; the corrected step goes to
    /// `w.dsoc`, the point `x + d̂` (projected onto the bounds) to `w.xt`, `w.ft`, `w.ct`.
    /// `false` if the QP or the evaluation fails.
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn soc_point<N: Nlp + ?Sized>(&mut self, nlp: &mut N, from_soc: bool) -> bool {
        let t = Instant::now();
        let w = &mut self.w;
        let base = if from_soc { &w.dsoc } else { &w.d };
        self.asm.jac_mul(&w.jac, base, &mut w.jd);
        self.asm.set_soc_bounds(&w.ct, &w.jd, &w.cl, &w.cu);
        if !from_soc {
            self.step_work.step_qp_iterations = self.qp.as_ref().map_or(0, |q| q.info().iterations);
        }
        let limit = soc_iteration_limit(
            self.step_work.step_qp_iterations,
            self.settings.line_search.soc_qp_iterations,
        );
        let upd = self.qp.as_mut().map(|q| {
            q.set_iteration_limit(limit);
            q.update_vectors(&self.asm.scaled)
        });
        self.timing.qp_assembly += t.elapsed().as_secs_f64();
        if !matches!(upd, Some(Ok(()))) {
            return false;
        }
        let solved = self.run_qp(false).is_solved();
        if let Some(q) = self.qp.as_mut() {
            q.set_iteration_limit(None);
        }
        if !solved {
            return false;
        }
        let Some(qp) = self.qp.as_ref() else { return false };
        let w = &mut self.w;
        let xs = &qp.solution().x[..self.n];
        for j in 0..self.n {
            w.dsoc[j] = xs[j] * self.asm.col_scale[j];
        }
        for j in 0..self.n {
            w.xt[j] = (w.x[j] + w.dsoc[j]).clamp(w.xl[j], w.xu[j]);
            w.dsoc[j] = w.xt[j] - w.x[j];
        }
        self.step_work.trials += 1;
        match self.ev.functions(nlp, &w.xt, &mut w.ct) {
            Ok(ft) => {
                w.ft = ft;
                true
            }
            Err(_) => false,
        }
    }
}

/// The iteration limit of a second-order correction's QP after a step whose QP took
/// `step_iterations` ([`super::LineSearchSettings::soc_qp_iterations`] = `factor`): `None` (no
/// limit) when the step's count is unknown (0) or the factor infinite.
fn soc_iteration_limit(step_iterations: u32, factor: f64) -> Option<usize> {
    let limit = (f64::from(step_iterations) * factor).ceil();
    (step_iterations > 0 && limit.is_finite()).then(|| (limit as usize).max(1))
}

#[cfg(test)]
mod tests {
    use super::soc_iteration_limit;

    #[test]
    fn soc_limit_scales_the_step_qp_iterations() {
        assert_eq!(soc_iteration_limit(8, 1.5), Some(12));
        assert_eq!(soc_iteration_limit(13, 1.5), Some(20));
        assert_eq!(soc_iteration_limit(1, 0.1), Some(1));
        assert_eq!(soc_iteration_limit(0, 1.5), None);
        assert_eq!(soc_iteration_limit(8, f64::INFINITY), None);
    }
}
