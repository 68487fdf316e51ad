//! The feasibility restoration phase (IPOPT's restoration problem on the relaxable rows).
//!
//! The entry point here is [`Run::restore`]. From the iterate `x_R` where the line search
//! failed it solves, by the same interior-point iteration,
//!
//! ```text
//!   min  ρ Σ_{i∈R} (p_i + n_i) + ζ/2 ‖D_R (x − x_R)‖²
//!   s.t. c_i(x) − p_i + n_i = 0 (i ∈ R),   c_i(x) = 0 (i ∉ R),   x_l ≤ x ≤ x_u,  p, n ≥ 0
//! ```
//!
//! with `R` the backend's relaxable rows, `ζ = √μ_R`, `D_R = diag(min(1, 1/|x_R|))`. `p, n` and
//! their multipliers are eliminated from each Newton system, which leaves the original KKT
//! structure with the diagonal `P Z_p⁻¹ + N Z_n⁻¹` on the relaxed rows and `ζ D_R²` in `Σ`.
//! The phase ends when the original filter accepts a point with `θ ≤ required_reduction · θ_R`
//! (the multipliers are then reset by least squares), or when it converges at a violation above
//! `infeasibility_tol`: a stationary point of the weighted l1 violation, i.e. local
//! infeasibility. That end is never taken on the restoration problem's own convergence test
//! alone: [`Run::infeasibility_certificate`] checks the certificate explicitly at the iterate
//! (the projected l1 gradient of the violation, from the multipliers and one product with the
//! Jacobian, no factorization), and the phase ends `locally_infeasible` only if it passes,
//! also where the phase stops without converging (line search failed, iteration limit).

#![allow(clippy::needless_range_loop)] // index loops over several parallel vectors

use super::backend::{Inertia, KktBackend, KktDiagonal, KktPoint};
use super::filter::{Acceptance, Filter, LineSearchPoint};
use super::solver::{amax, asum, max_step_positive, monotone_next, Run, StepError};
use super::status::IpmInfeasibility;
use crate::nlp::Nlp;
use std::time::Instant;

/// How the restoration phase ended.
pub(super) enum Restored {
    /// Back to the main iteration at an acceptable point.
    Returned,
    /// A checked local infeasibility certificate (the message names the worst rows).
    Infeasible(String, IpmInfeasibility),
    /// The wall-time limit was reached.
    TimeLimit,
    /// It could not make progress (the message says why).
    Failed(String),
}

/// The restoration iterate beyond `x`: slacks of the relaxed rows and all multipliers.
struct State {
    /// Relaxed rows.
    rows: Vec<usize>,
    p: Vec<f64>,
    nn: Vec<f64>,
    zp: Vec<f64>,
    zn: Vec<f64>,
    lam: Vec<f64>,
    zl: Vec<f64>,
    zu: Vec<f64>,
    x_ref: Vec<f64>,
    /// `D_R²`.
    d2: Vec<f64>,
    mu: f64,
    zeta: f64,
}

/// A Newton direction of the restoration problem ([`Run::restoration_direction`]): the primal
/// and multiplier steps, and what the line search needs from the point it was computed at.
struct RestorationDirection {
    dx: Vec<f64>,
    dlam: Vec<f64>,
    /// Steps of the slacks `p, n` of the relaxed rows.
    dp: Vec<f64>,
    dn: Vec<f64>,
    /// Steps of the multipliers of `p, n ≥ 0`.
    dzp: Vec<f64>,
    dzn: Vec<f64>,
    /// Steps of the bound multipliers of `x`.
    dzl: Vec<f64>,
    dzu: Vec<f64>,
    /// Gradient of the restoration barrier objective in `x` (for the slope).
    grad_x: Vec<f64>,
    /// Restoration constraint values at the point.
    cr: Vec<f64>,
    /// Bound slacks of `x` at the point.
    sl: Vec<f64>,
    su: Vec<f64>,
    /// Inertia correction `δ_w` and curvature estimate of the factorization (for the log).
    delta: f64,
    beta: f64,
}

/// Largest step lengths of a direction: `primal` for `x, p, n`, `dual` for the bound
/// multipliers.
#[derive(Clone, Copy)]
struct StepLengths {
    primal: f64,
    dual: f64,
}

/// A trial point of the restoration line search.
struct RestorationTrial {
    x: Vec<f64>,
    p: Vec<f64>,
    nn: Vec<f64>,
}

/// How an accepted restoration step was taken: its primal and dual lengths, and the trial
/// points it took.
#[derive(Clone, Copy)]
struct TakenStep {
    alpha: f64,
    alpha_dual: f64,
    trials: u32,
}

impl State {
    /// Restoration constraint values `c − p + n` on the relaxed rows, `c` elsewhere.
    fn constraint_values(&self, c: &[f64], p: &[f64], nn: &[f64]) -> Vec<f64> {
        let mut cr = c.to_vec();
        for (k, &i) in self.rows.iter().enumerate() {
            cr[i] += nn[k] - p[k];
        }
        cr
    }
}

impl<P, B> Run<'_, P, B>
where
    P: Nlp + ?Sized,
    B: KktBackend<P>,
{
    /// Runs the restoration phase from the current iterate.
    pub(super) fn restore(&mut self) -> Result<Restored, StepError> {
        let relax = self.backend.relaxable_rows();
        let rows: Vec<usize> = (0..self.m).filter(|&i| relax[i]).collect();
        if rows.is_empty() {
            return Ok(Restored::Failed(
                "the line search failed and the KKT backend has no relaxable rows".into(),
            ));
        }
        let rs = self.s.restoration.clone();
        let ls = self.s.line_search.clone();
        let (sl0, su0) = self.bounds.slacks(&self.x);
        let theta_start = asum(&self.c);
        let phi_start = self.f + self.bounds.barrier(self.mu, &sl0, &su0);
        self.filter.augment(&ls, theta_start, phi_start);
        if self.s.print_level > 0 {
            let line = format!(
                "     restoration phase: {} relaxed rows, violation {theta_start:.3e}",
                rows.len()
            );
            self.log(&line);
        }
        let mut st = self.restoration_start(rows);
        let theta_r0 = asum(&st.constraint_values(&self.c, &st.p, &st.nn));
        let mut filter = Filter::new(&ls, theta_r0);
        let mut it = 0usize;
        loop {
            let e_mu = self.restoration_error(&st, st.mu);
            if it > 0 {
                if let Some(end) = self.restoration_ended(&st, e_mu, theta_start) {
                    return Ok(end);
                }
            }
            if self.elapsed() >= self.s.max_time {
                return Ok(Restored::TimeLimit);
            }
            if it >= rs.max_iter || self.iter >= self.s.max_iter {
                let why = format!("restoration phase: no acceptable point after {it} iterations");
                return Ok(self.stopped(&st, why));
            }
            let mut e = e_mu;
            let mut changed = false;
            while e <= self.s.kappa_eps * st.mu && st.mu > self.s.mu_floor(self.sf) {
                st.mu = monotone_next(self.s, st.mu, self.sf);
                st.zeta = st.mu.sqrt();
                changed = true;
                e = self.restoration_error(&st, st.mu);
            }
            if changed {
                filter.reset();
            }
            if !self.restoration_step(&mut st, &mut filter)? {
                let why = "the line search of the restoration phase failed".to_string();
                return Ok(self.stopped(&st, why));
            }
            it += 1;
            self.iter += 1;
            self.counts.restoration_iterations += 1;
            let meas = self.measures(self.mu);
            self.record(&meas);
        }
    }

    /// The restoration start at the current iterate for the relaxed `rows`: `μ_R = max(μ,
    /// ‖c‖∞)`, the slacks `p, n` that solve the restoration's complementarity for the current
    /// violation (IPOPT's closed form), their multipliers `μ_R / p`, `μ_R / n`, the reference
    /// point `x_R` with `D_R`, and the bound multipliers capped at `ρ`.
    fn restoration_start(&self, rows: Vec<usize>) -> State {
        let mu = self.mu.max(amax(&self.c));
        let rho = self.s.restoration.rho;
        let mut p = Vec::with_capacity(rows.len());
        let mut nn = Vec::with_capacity(rows.len());
        for &i in &rows {
            let ci = self.c[i];
            let a = (mu - rho * ci) / (2.0 * rho);
            let n_i = a + (a * a + mu * ci / (2.0 * rho)).max(0.0).sqrt();
            nn.push(n_i.max(1e-30));
            p.push((ci + n_i).max(1e-30));
        }
        let zp = p.iter().map(|v| mu / v).collect();
        let zn = nn.iter().map(|v| mu / v).collect();
        let x_ref = self.x.clone();
        let d2 = x_ref.iter().map(|v| (1.0f64).min(1.0 / v.abs().max(1e-300)).powi(2)).collect();
        let zl = self.zl.iter().map(|z| z.min(rho)).collect();
        let zu = self.zu.iter().map(|z| z.min(rho)).collect();
        State {
            rows,
            p,
            nn,
            zp,
            zn,
            lam: vec![0.0; self.m],
            zl,
            zu,
            x_ref,
            d2,
            mu,
            zeta: mu.sqrt(),
        }
    }

    /// How the phase ends at the current iterate, if it does: back to the main iteration when
    /// the violation fell to `required_reduction · θ_start` at a point the original filter
    /// accepts, or (converged restoration problem, barrier error `e_mu` within tolerance at the
    /// smallest μ) locally infeasible or stuck.
    fn restoration_ended(&mut self, st: &State, e_mu: f64, theta_start: f64) -> Option<Restored> {
        let settings = self.s;
        let rs = &settings.restoration;
        let (sl, su) = self.bounds.slacks(&self.x);
        let theta = asum(&self.c);
        let phi = self.f + self.bounds.barrier(self.mu, &sl, &su);
        if theta <= rs.required_reduction * theta_start && self.filter.acceptable(theta, phi) {
            self.leave_restoration(st);
            return Some(Restored::Returned);
        }
        let floor = self.s.mu_floor(self.sf);
        if st.mu <= floor * 1.0001 && e_mu <= self.s.kappa_eps * floor.max(self.s.tol) {
            let viol = amax(&self.c);
            if viol > rs.infeasibility_tol {
                let why = format!(
                    "the restoration phase converged at violation {viol:.2e} (scaled), a \
                     stationary point of its barrier problem"
                );
                return Some(self.stopped(st, why));
            }
            return Some(Restored::Failed(format!(
                "the restoration phase converged at violation {viol:.2e}, but the filter does \
                 not accept the point"
            )));
        }
        None
    }

    /// The barrier error of the restoration problem at parameter `mu`.
    fn restoration_error(&self, st: &State, mu: f64) -> f64 {
        let (sl, su) = self.bounds.slacks(&self.x);
        let jtl = self.jt_mul(&st.lam);
        let mut du = 0.0f64;
        for i in 0..self.n {
            let g = st.zeta * st.d2[i] * (self.x[i] - st.x_ref[i]) + jtl[i] - st.zl[i] + st.zu[i];
            du = du.max(g.abs());
        }
        let rho = self.s.restoration.rho;
        let mut co = 0.0f64;
        for (k, &i) in st.rows.iter().enumerate() {
            du = du.max((rho - st.lam[i] - st.zp[k]).abs()).max((rho + st.lam[i] - st.zn[k]).abs());
            co = co.max((st.p[k] * st.zp[k] - mu).abs()).max((st.nn[k] * st.zn[k] - mu).abs());
        }
        for i in 0..self.n {
            if self.bounds.has_lo[i] {
                co = co.max((sl[i] * st.zl[i] - mu).abs());
            }
            if self.bounds.has_hi[i] {
                co = co.max((su[i] * st.zu[i] - mu).abs());
            }
        }
        let pr = amax(&st.constraint_values(&self.c, &st.p, &st.nn));
        let nb = self.bounds.count() + 2 * st.rows.len();
        let zsum = asum(&st.zl) + asum(&st.zu) + asum(&st.zp) + asum(&st.zn);
        let smax = 100.0f64;
        let s_d = smax.max((asum(&st.lam) + zsum) / (self.m + nb).max(1) as f64) / smax;
        let s_c = smax.max(zsum / nb.max(1) as f64) / smax;
        (du / s_d).max(pr).max(co / s_c)
    }

    /// The barrier objective of the restoration problem.
    fn restoration_phi(&self, st: &State, x: &[f64], p: &[f64], nn: &[f64]) -> f64 {
        let (sl, su) = self.bounds.slacks(x);
        let rho = self.s.restoration.rho;
        let mut phi = self.bounds.barrier(st.mu, &sl, &su);
        for k in 0..p.len() {
            phi += rho * (p[k] + nn[k]) - st.mu * (p[k].ln() + nn[k].ln());
        }
        for i in 0..self.n {
            let d = x[i] - st.x_ref[i];
            phi += 0.5 * st.zeta * st.d2[i] * d * d;
        }
        phi
    }

    /// One Newton step with line search on the restoration problem; false if the line search
    /// fails.
    fn restoration_step(&mut self, st: &mut State, filter: &mut Filter) -> Result<bool, StepError> {
        let d = self.restoration_direction(st)?;
        let lengths = self.restoration_step_lengths(st, &d);
        self.restoration_line_search(st, filter, &d, lengths)
    }

    /// The Newton direction of the restoration problem at the current iterate: the KKT system
    /// updated and factored (inertia-corrected), solved for `(dx, dλ)`, and the eliminated slack
    /// and multiplier steps recovered from it.
    fn restoration_direction(&mut self, st: &State) -> Result<RestorationDirection, StepError> {
        let rho = self.s.restoration.rho;
        let mu = st.mu;
        let t_update = Instant::now();
        let hm = self.hessian_multipliers(&st.lam);
        let point = KktPoint {
            x: &self.x,
            jacobian: &self.jac,
            obj_factor: 0.0,
            lambda: &hm,
            hessian: true,
        };
        self.backend.update(self.nlp, &point)?;
        self.timing.kkt_update += t_update.elapsed().as_secs_f64();
        let (sl, su) = self.bounds.slacks(&self.x);
        let sigma: Vec<f64> =
            (0..self.n).map(|i| st.zl[i] / sl[i] + st.zu[i] / su[i] + st.zeta * st.d2[i]).collect();
        let mut rdiag = vec![0.0; self.m];
        for (k, &i) in st.rows.iter().enumerate() {
            rdiag[i] = st.p[k] / st.zp[k] + st.nn[k] / st.zn[k];
        }
        let fac = self.factor_corrected(&sigma, Some(&rdiag))?;
        let jtl = self.jt_mul(&st.lam);
        let grad_x: Vec<f64> = (0..self.n)
            .map(|i| {
                let mut g = st.zeta * st.d2[i] * (self.x[i] - st.x_ref[i]);
                if self.bounds.has_lo[i] {
                    g -= mu / sl[i];
                }
                if self.bounds.has_hi[i] {
                    g += mu / su[i];
                }
                g
            })
            .collect();
        let rx: Vec<f64> = (0..self.n).map(|i| grad_x[i] + jtl[i]).collect();
        let cr = st.constraint_values(&self.c, &st.p, &st.nn);
        let mut rc = cr.clone();
        for (k, &i) in st.rows.iter().enumerate() {
            let (p, n, l) = (st.p[k], st.nn[k], st.lam[i]);
            // From `J dx − dp + dn = −(c − p + n)` with the eliminated `dp`, `dn` below.
            rc[i] += n / st.zn[k] * (mu / n - rho - l) - p / st.zp[k] * (l - rho + mu / p);
        }
        let t_solve = Instant::now();
        let (dx, dlam) = self.solve_kkt(&rx, &rc)?;
        self.note_linear_solve(fac.seconds + t_solve.elapsed().as_secs_f64());
        let nr = st.rows.len();
        let mut dp = vec![0.0; nr];
        let mut dn = vec![0.0; nr];
        let mut dzp = vec![0.0; nr];
        let mut dzn = vec![0.0; nr];
        for (k, &i) in st.rows.iter().enumerate() {
            let (p, n, l) = (st.p[k], st.nn[k], st.lam[i]);
            dp[k] = p / st.zp[k] * (dlam[i] + l - rho + mu / p);
            dn[k] = n / st.zn[k] * (mu / n - rho - l - dlam[i]);
            dzp[k] = (mu - p * st.zp[k] - st.zp[k] * dp[k]) / p;
            dzn[k] = (mu - n * st.zn[k] - st.zn[k] * dn[k]) / n;
        }
        let mut dzl = vec![0.0; self.n];
        let mut dzu = vec![0.0; self.n];
        for i in 0..self.n {
            if self.bounds.has_lo[i] {
                dzl[i] = mu / sl[i] - st.zl[i] - st.zl[i] / sl[i] * dx[i];
            }
            if self.bounds.has_hi[i] {
                dzu[i] = mu / su[i] - st.zu[i] + st.zu[i] / su[i] * dx[i];
            }
        }
        Ok(RestorationDirection {
            dx,
            dlam,
            dp,
            dn,
            dzp,
            dzn,
            dzl,
            dzu,
            grad_x,
            cr,
            sl,
            su,
            delta: fac.delta,
            beta: fac.beta,
        })
    }

    /// The fraction-to-the-boundary step lengths of a direction: primal (`x` within its bounds,
    /// `p, n > 0`) and dual (every bound multiplier positive).
    fn restoration_step_lengths(&self, st: &State, d: &RestorationDirection) -> StepLengths {
        let tau = self.s.tau_min.max(1.0 - st.mu);
        let all = vec![true; st.rows.len()];
        let primal = self
            .bounds
            .max_step(&d.sl, &d.su, &d.dx, tau)
            .min(max_step_positive(&st.p, &d.dp, &all, tau))
            .min(max_step_positive(&st.nn, &d.dn, &all, tau));
        let dual = max_step_positive(&st.zl, &d.dzl, &self.bounds.has_lo, tau)
            .min(max_step_positive(&st.zu, &d.dzu, &self.bounds.has_hi, tau))
            .min(max_step_positive(&st.zp, &d.dzp, &all, tau))
            .min(max_step_positive(&st.zn, &d.dzn, &all, tau));
        StepLengths { primal, dual }
    }

    /// The restoration filter's backtracking line search along `d` from the primal step
    /// length; the first accepted trial point becomes the iterate
    /// ([`Self::take_restoration_step`]). False if the step falls below the filter's smallest.
    fn restoration_line_search(
        &mut self,
        st: &mut State,
        filter: &mut Filter,
        d: &RestorationDirection,
        lengths: StepLengths,
    ) -> Result<bool, StepError> {
        let rho = self.s.restoration.rho;
        let ls = self.s.line_search.clone();
        let mu = st.mu;
        let nr = st.rows.len();
        let mut slope: f64 = (0..self.n).map(|i| d.grad_x[i] * d.dx[i]).sum();
        for k in 0..nr {
            slope += (rho - mu / st.p[k]) * d.dp[k] + (rho - mu / st.nn[k]) * d.dn[k];
        }
        let cur = LineSearchPoint {
            theta: asum(&d.cr),
            phi: self.restoration_phi(st, &self.x, &st.p, &st.nn),
            slope,
        };
        let alpha_min = filter.min_step(&ls, &cur);
        if self.s.print_level >= 2 {
            let line = format!(
                "      restoration line search: alpha_max {:.3e} alpha_min {alpha_min:.3e} theta \
                 {:.3e} phi {:.6e} slope {slope:.3e} |dx| {:.3e} mu {mu:.3e}",
                lengths.primal,
                cur.theta,
                cur.phi,
                amax(&d.dx)
            );
            self.log(&line);
        }
        let mut alpha = lengths.primal;
        let mut trials = 0u32;
        loop {
            if alpha < alpha_min {
                return Ok(false);
            }
            trials += 1;
            let trial = RestorationTrial {
                x: (0..self.n).map(|i| self.x[i] + alpha * d.dx[i]).collect(),
                p: (0..nr).map(|k| st.p[k] + alpha * d.dp[k]).collect(),
                nn: (0..nr).map(|k| st.nn[k] + alpha * d.dn[k]).collect(),
            };
            if let Some((ft, ct)) = self.eval_fc(&trial.x) {
                let theta_t = asum(&st.constraint_values(&ct, &trial.p, &trial.nn));
                let phi_t = self.restoration_phi(st, &trial.x, &trial.p, &trial.nn);
                let accepted = filter.accepts_trial(&ls, &cur, alpha, alpha, theta_t, phi_t);
                self.log_trial(alpha, theta_t, phi_t, accepted);
                if let Some(acc) = accepted {
                    if acc != Acceptance::Armijo {
                        filter.augment(&ls, cur.theta, cur.phi);
                    }
                    self.f = ft;
                    self.c = ct;
                    let step = TakenStep { alpha, alpha_dual: lengths.dual, trials };
                    self.take_restoration_step(st, d, trial, step);
                    self.eval_derivatives()?;
                    return Ok(true);
                }
            }
            if self.elapsed() >= self.s.max_time {
                // Report the time limit from the caller's next check.
                return Ok(true);
            }
            alpha *= ls.alpha_red;
        }
    }

    /// Makes an accepted trial point the iterate: the primal variables and slacks of `trial`,
    /// the multipliers moved along `d` (`λ` by the primal step, the bound multipliers by the
    /// dual one) and safeguarded, and the step's record for the log.
    fn take_restoration_step(
        &mut self,
        st: &mut State,
        d: &RestorationDirection,
        trial: RestorationTrial,
        step: TakenStep,
    ) {
        let TakenStep { alpha, alpha_dual: alpha_z, trials } = step;
        self.x = trial.x;
        st.p = trial.p;
        st.nn = trial.nn;
        for i in 0..self.m {
            st.lam[i] += alpha * d.dlam[i];
        }
        for i in 0..self.n {
            st.zl[i] += alpha_z * d.dzl[i];
            st.zu[i] += alpha_z * d.dzu[i];
        }
        for k in 0..st.rows.len() {
            st.zp[k] += alpha_z * d.dzp[k];
            st.zn[k] += alpha_z * d.dzn[k];
        }
        self.safeguard_restoration(st);
        self.last_step.step_norm = amax(&d.dx);
        self.last_step.alpha_primal = alpha;
        self.last_step.alpha_dual = alpha_z;
        self.last_step.trials = trials;
        self.last_step.regularization = d.delta;
        self.last_step.curvature = d.beta;
        self.last_step.restoration = true;
        self.last_step.soc = false;
    }

    /// IPOPT's safeguard of the bound multipliers, for the restoration variables.
    fn safeguard_restoration(&self, st: &mut State) {
        let k = self.s.kappa_sigma;
        let mu = st.mu;
        let (sl, su) = self.bounds.slacks(&self.x);
        let clip = |z: f64, s: f64| z.min(k * mu / s).max(mu / (k * s));
        for i in 0..self.n {
            if self.bounds.has_lo[i] {
                st.zl[i] = clip(st.zl[i], sl[i]);
            }
            if self.bounds.has_hi[i] {
                st.zu[i] = clip(st.zu[i], su[i]);
            }
        }
        for j in 0..st.rows.len() {
            st.zp[j] = clip(st.zp[j], st.p[j]);
            st.zn[j] = clip(st.zn[j], st.nn[j]);
        }
    }

    /// Back to the main iteration: bound multipliers from the restoration problem, constraint
    /// multipliers by least squares.
    fn leave_restoration(&mut self, st: &State) {
        self.zl.clone_from(&st.zl);
        self.zu.clone_from(&st.zu);
        self.safeguard_bound_multipliers();
        self.reset_multipliers();
        if self.s.print_level > 0 {
            let line = format!("     restoration phase left at violation {:.3e}", asum(&self.c));
            self.log(&line);
        }
    }

    /// How the phase ends where it stops (`why`) without returning: `locally_infeasible` if
    /// the certificate check passes at the iterate, with the restoration multipliers or (if
    /// those fail it) with the least-squares multipliers of [`Self::polished_multipliers`];
    /// otherwise failed, with the check's figures.
    fn stopped(&mut self, st: &State, why: String) -> Restored {
        let mut cert = self.infeasibility_certificate(st);
        let viol = amax(&self.c);
        let rs = self.s.restoration.clone();
        let hard = self.hard_violation(st);
        let candidate =
            viol > rs.infeasibility_tol && cert.violated_rows > 0 && hard <= rs.infeasibility_tol;
        if candidate && cert.stationarity > rs.stationarity_tol {
            match self.polished_multipliers(st) {
                Ok(y) => {
                    let polished = self.certificate_with(st, y);
                    if self.s.print_level > 0 {
                        let line = format!(
                            "     infeasibility certificate: projected l1 gradient {:.2e} with the \
                             restoration multipliers, {:.2e} with least-squares ones",
                            cert.stationarity, polished.stationarity
                        );
                        self.log(&line);
                    }
                    if polished.stationarity < cert.stationarity {
                        cert = polished;
                    }
                }
                Err(e) => {
                    if self.s.print_level > 0 {
                        let line =
                            format!("     least-squares certificate multipliers failed: {e}");
                        self.log(&line);
                    }
                }
            }
        }
        if candidate && cert.stationarity > rs.stationarity_tol {
            if let Some(snapped) = self.snapped_certificate(st) {
                if self.s.print_level > 0 {
                    let line = format!(
                        "     infeasibility certificate: projected l1 gradient {:.2e} with the \
                         variables within {:.0e} of a bound moved onto it",
                        snapped.stationarity, rs.certificate_snap
                    );
                    self.log(&line);
                }
                if snapped.stationarity <= rs.stationarity_tol {
                    let viol = amax(&self.c);
                    return Restored::Infeasible(
                        self.infeasibility_message(viol, &snapped),
                        snapped,
                    );
                }
            }
        }
        if candidate && cert.stationarity <= rs.stationarity_tol {
            return Restored::Infeasible(self.infeasibility_message(viol, &cert), cert);
        }
        Restored::Failed(format!(
            "{why}; no infeasibility certificate there (projected l1 gradient of the violation \
             {:.2e}, tolerance {:.1e}; violation {viol:.2e} scaled, {:.2e} on the rows that \
             are not relaxed)",
            cert.stationarity, rs.stationarity_tol, hard
        ))
    }

    /// The certificate check at the iterate with every variable that lies within
    /// `certificate_snap · max(1, |bound|)` of a bound toward which the violation's gradient
    /// `J̃ᵀ y` ([`Self::polished_multipliers`]) pushes it moved onto that bound (the original
    /// bound, inside the relaxed one by `bound_relax_factor · max(1, |bound|)`; only variables
    /// that appear in no row kept as an equality, so that those rows stay met): the constraints
    /// and the Jacobian are evaluated there and the multipliers computed again. An interior
    /// point stops a little inside its bounds (the slack is about `μ / z`), and there the
    /// projected gradient is at least that slack; on the bound it is not. The moved point becomes
    /// the iterate if the check passes there (the rows that are not relaxed still met);
    /// otherwise the iterate is left as it was. `None` if nothing moves or a step fails.
    fn snapped_certificate(&mut self, st: &State) -> Option<IpmInfeasibility> {
        let snap = self.s.restoration.certificate_snap;
        // The original bound: the solver's bounds are relaxed by this (its slack stays > 0).
        let relax = self.s.bound_relax_factor.max(1e-12);
        let y = self.polished_multipliers(st).ok()?;
        let r = self.jt_mul(&y);
        let mut hard = vec![true; self.m];
        for &i in &st.rows {
            hard[i] = false;
        }
        let in_hard_rows = self.columns_of_rows(&hard);
        let mut x = self.x.clone();
        let mut moved = 0usize;
        for i in (0..self.n).filter(|&i| !in_hard_rows[i]) {
            let lo = self.bounds.lo[i];
            let hi = self.bounds.hi[i];
            let (lo_scale, hi_scale) = (lo.abs().max(1.0), hi.abs().max(1.0));
            if self.bounds.has_lo[i] && r[i] > 0.0 && x[i] - lo <= snap * lo_scale {
                x[i] = x[i].min(lo + relax * lo_scale);
                moved += 1;
            } else if self.bounds.has_hi[i] && r[i] < 0.0 && hi - x[i] <= snap * hi_scale {
                x[i] = x[i].max(hi - relax * hi_scale);
                moved += 1;
            }
        }
        if moved == 0 {
            return None;
        }
        let saved = (self.x.clone(), self.f, self.c.clone(), self.grad.clone(), self.jac.clone());
        let (f, c) = self.eval_fc(&x)?;
        self.x = x;
        self.f = f;
        self.c = c;
        let cert = match self.eval_derivatives() {
            Ok(()) => self.polished_multipliers(st).ok().map(|y| self.certificate_with(st, y)),
            Err(_) => None,
        };
        let rs = &self.s.restoration;
        let kept = cert.filter(|c| {
            c.stationarity <= rs.stationarity_tol
                && c.violated_rows > 0
                && amax(&self.c) > rs.infeasibility_tol
                && self.hard_violation(st) <= rs.infeasibility_tol
        });
        if kept.is_none() {
            (self.x, self.f, self.c, self.grad, self.jac) = saved;
            return cert;
        }
        kept
    }

    /// Multipliers `y` of the l1 violation's subgradient by least squares at the iterate (one
    /// factorization of the KKT matrix, no Hessian): `y_i = sign(c̃_i)` fixed on the relaxed rows
    /// violated by more than [`Self::sign_threshold`], and the others
    /// `argmin ‖J̃_Vᵀ sign(c̃_V) + J̃_Fᵀ y_F‖²_{Σ⁻¹}` with `Σ = I + Z_l S_l⁻¹ + Z_u S_u⁻¹` from the
    /// restoration's bound multipliers (so the gradient entries of variables held at a bound
    /// weigh little). The violated rows' multipliers are held near 0 in that system by a large
    /// diagonal `R` on their rows (`1e8`; `1e-10` on the other relaxed rows). At a stationary point of the violation whose restoration
    /// multipliers are still off (the barrier and proximal terms at `μ_R > 0`, or a line
    /// search stuck in rounding), these satisfy the check that the restoration's do not.
    fn polished_multipliers(&mut self, st: &State) -> Result<Vec<f64>, StepError> {
        const FIXED_ROW_DIAGONAL: f64 = 1e8;
        // On the other relaxed rows (a structured backend needs R > 0 on every relaxed row).
        const FREE_ROW_DIAGONAL: f64 = 1e-10;
        let threshold = self.sign_threshold();
        let mut sign = vec![0.0; self.m];
        let mut rdiag = vec![0.0; self.m];
        for &i in &st.rows {
            if self.c[i].abs() > threshold {
                sign[i] = self.c[i].signum();
                rdiag[i] = FIXED_ROW_DIAGONAL;
            } else {
                rdiag[i] = FREE_ROW_DIAGONAL;
            }
        }
        let t = Instant::now();
        let zero = vec![0.0; self.m];
        let point = KktPoint {
            x: &self.x,
            jacobian: &self.jac,
            obj_factor: 0.0,
            lambda: &zero,
            hessian: false,
        };
        self.backend.update(self.nlp, &point)?;
        self.timing.kkt_update += t.elapsed().as_secs_f64();
        let (sl, su) = self.bounds.slacks(&self.x);
        let sigma: Vec<f64> = (0..self.n)
            .map(|i| {
                let mut v = 1.0;
                if self.bounds.has_lo[i] {
                    v += st.zl[i] / sl[i];
                }
                if self.bounds.has_hi[i] {
                    v += st.zu[i] / su[i];
                }
                v
            })
            .collect();
        let t = Instant::now();
        let inertia = self.backend.factor(&KktDiagonal {
            sigma: &sigma,
            delta_w: 0.0,
            rows: Some(&rdiag),
            curvature: 1.0,
        })?;
        self.counts.factorizations += 1;
        let seconds = t.elapsed().as_secs_f64();
        self.timing.factorization += seconds;
        if inertia != Inertia::Correct {
            return Err(StepError::Failed(
                "the least-squares system of the certificate has the wrong inertia".into(),
            ));
        }
        let rx = self.jt_mul(&sign);
        let t_solve = Instant::now();
        let (_, mut y) = self.solve_kkt(&rx, &zero)?;
        self.note_linear_solve(seconds + t_solve.elapsed().as_secs_f64());
        for &i in &st.rows {
            if sign[i] != 0.0 {
                y[i] = sign[i];
            }
        }
        Ok(y)
    }

    /// Max scaled violation of the rows the restoration phase keeps as equalities.
    fn hard_violation(&self, st: &State) -> f64 {
        let mut relaxed = vec![false; self.m];
        for &i in &st.rows {
            relaxed[i] = true;
        }
        (0..self.m).filter(|&i| !relaxed[i]).fold(0.0f64, |a, i| a.max(self.c[i].abs()))
    }

    /// The scaled residual above which a relaxed row counts as violated in the certificate:
    /// `infeasibility_tol · max(1, ‖c̃‖∞)`. Relative, because an interior point approaches a
    /// least-violation point with the rows that are met there still violated by a small
    /// fraction of the largest violation (the l1 gradient's sign on such a row is not yet its
    /// sign at the limit); those rows are treated as met (multiplier in `[−1, 1]`).
    fn sign_threshold(&self) -> f64 {
        self.s.restoration.infeasibility_tol * amax(&self.c).max(1.0)
    }

    /// The explicit check of local infeasibility at the current iterate
    /// ([`IpmInfeasibility`]) with the restoration multipliers: `y = λ_R / ρ`, then
    /// [`Self::certificate_with`].
    fn infeasibility_certificate(&self, st: &State) -> IpmInfeasibility {
        let rho = self.s.restoration.rho;
        let y: Vec<f64> = st.lam.iter().map(|l| l / rho).collect();
        self.certificate_with(st, y)
    }

    /// The explicit check of local infeasibility at the current iterate with multipliers `y`:
    /// set to `sign(c̃_i)` on the relaxed rows violated by more than [`Self::sign_threshold`] and
    /// clipped to `[−1, 1]` on the other relaxed rows (so `y` is a valid subgradient multiplier
    /// of the l1 violation), then `‖x − P(x − J̃ᵀ y)‖∞`. One Jacobian product; no
    /// factorization.
    fn certificate_with(&self, st: &State, mut y: Vec<f64>) -> IpmInfeasibility {
        let rs = &self.s.restoration;
        let threshold = self.sign_threshold();
        let mut violated_rows = 0usize;
        for &i in &st.rows {
            if self.c[i].abs() > threshold {
                violated_rows += 1;
                y[i] = self.c[i].signum();
            } else {
                y[i] = y[i].clamp(-1.0, 1.0);
            }
        }
        let r = self.jt_mul(&y);
        let mut stationarity = 0.0f64;
        for i in 0..self.n {
            let mut t = self.x[i] - r[i];
            if self.bounds.has_lo[i] {
                t = t.max(self.bounds.lo[i]);
            }
            if self.bounds.has_hi[i] {
                t = t.min(self.bounds.hi[i]);
            }
            stationarity = stationarity.max((self.x[i] - t).abs());
        }
        let violation_max = (0..self.m).fold(0.0f64, |a, i| a.max((self.c[i] / self.sc[i]).abs()));
        IpmInfeasibility {
            stationarity,
            stationarity_tol: rs.stationarity_tol,
            violation_l1: asum(&self.c),
            violation_max,
            violated_rows,
            sign_threshold: threshold,
        }
    }

    /// "locally infeasible" with the certificate's figures and the worst rows.
    fn infeasibility_message(&self, viol: f64, cert: &IpmInfeasibility) -> String {
        let mut worst: Vec<(usize, f64)> =
            self.c.iter().enumerate().map(|(i, &v)| (i, (v / self.sc[i]).abs())).collect();
        worst.sort_by(|a, b| b.1.total_cmp(&a.1));
        let list: Vec<String> =
            worst.iter().take(5).map(|(i, v)| format!("row {i}: {v:.3e}")).collect();
        format!(
            "the restoration phase stopped at a checked stationary point of the l1 constraint \
             violation (projected gradient {:.2e} <= {:.1e}; {} rows violated, l1 {:.3e} and \
             max {viol:.3e} scaled; largest unscaled residuals {})",
            cert.stationarity,
            cert.stationarity_tol,
            cert.violated_rows,
            cert.violation_l1,
            list.join(", ")
        )
    }
}
