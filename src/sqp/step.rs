//! One SQP step: the QP subproblem (with its fallbacks) and the line search.
//!
//! The entry point here is `Solver::compute_step` (the line searches are in `merit.rs` and
//! `filter.rs`).
//!
//! QP fallbacks, in order: an unbounded QP (possible only with a singular PSD Hessian) gets a
//! larger shift `δ` and is solved again; a QP the backend fails on gets a larger shift once;
//! an infeasible QP (inconsistent linearization) is replaced by the elastic QP, whose penalty
//! `ν` grows while that reduces the linearized infeasibility.

use super::assemble::ElasticQp;
use super::kkt::{sanitize, violation};
use super::state::Solver;
use super::status::SqpStatus;
use crate::nlp::Nlp;
use crate::qp::{create_solver, is_finite_bound, QpStatus};
use std::time::Instant;

/// Result of [`Solver::compute_step`].
pub(crate) enum Step {
    /// `w.d`, `w.lam_qp`, `w.z_qp` hold the step and the new multipliers; `theta_lin` is the
    /// step's linearized l1 violation, `theta_inf` the smallest one the linearization allows
    /// (elastic mode; equal to `theta_lin` otherwise).
    Ready { elastic: bool, theta_lin: f64, theta_inf: f64 },
    /// The iteration cannot continue.
    Fail(SqpStatus),
}

impl Solver {
    fn solve_main_qp(&mut self) -> Result<QpStatus, SqpStatus> {
        let t = Instant::now();
        self.asm.refresh_scaled();
        if self.qp.is_none() {
            let s = match &self.qp_factory {
                Some(f) => f(&self.asm.scaled),
                None => create_solver(self.settings.backend, &self.asm.scaled, &self.settings.qp),
            };
            self.timing.qp_setup += t.elapsed().as_secs_f64();
            match s {
                Ok(s) => self.qp = Some(s),
                Err(e) => {
                    self.log.note(format_args!("QP setup failed: {e}"));
                    return Err(SqpStatus::QpFailed);
                }
            }
        } else {
            let r = self.qp.as_mut().map(|q| q.update_values(&self.asm.scaled));
            self.timing.qp_assembly += t.elapsed().as_secs_f64();
            if let Some(Err(e)) = r {
                self.log.note(format_args!("QP update failed: {e}"));
                return Err(SqpStatus::QpFailed);
            }
        }
        Ok(self.run_qp(false))
    }

    /// Solves the already-updated main (`elastic == false`) or elastic QP.
    pub(crate) fn run_qp(&mut self, elastic: bool) -> QpStatus {
        let remaining = self.settings.max_time - self.elapsed();
        let t = Instant::now();
        for ((zs, &z), &d) in self.tmp_n.iter_mut().zip(&self.w.z).zip(&self.asm.col_scale) {
            *zs = z * d;
        }
        let w = &self.w;
        let qp = if elastic {
            self.elastic.as_mut().and_then(|e| e.solver.as_mut())
        } else {
            self.qp.as_mut()
        };
        let Some(qp) = qp else { return QpStatus::NumericalError };
        if remaining.is_finite() {
            qp.set_time_limit(remaining.min(self.settings.qp.time_limit));
        }
        if !elastic {
            self.zero_n.fill(0.0);
            qp.warm_start(&self.zero_n, &w.lam, &self.tmp_n);
        }
        let st = qp.solve();
        let info = qp.info();
        self.step_work.qp_iterations += info.iterations;
        self.timing.qp_reduction += info.reduce_time + info.recover_time;
        self.ev.counts.qp_solves += 1;
        let seconds = t.elapsed().as_secs_f64();
        self.timing.qp_solve += seconds;
        self.timing.longest_qp_solve = self.timing.longest_qp_solve.max(seconds);
        st
    }

    fn qp_solution_finite(&self) -> bool {
        self.qp.as_ref().is_some_and(|q| {
            let s = q.solution();
            s.x.iter().chain(s.y).chain(s.z).all(|v| v.is_finite())
        })
    }

    fn take_solution(&mut self, elastic: bool) {
        let n = self.n;
        let m = self.m;
        let qp = if elastic {
            self.elastic.as_ref().and_then(|e| e.solver.as_ref())
        } else {
            self.qp.as_ref()
        };
        if let Some(qp) = qp {
            let s = qp.solution();
            self.asm.unscale(&s.x[..n], &s.z[..n], &mut self.w.d, &mut self.w.z_qp);
            self.w.lam_qp.copy_from_slice(&s.y[..m]);
        }
        sanitize(&mut self.w.lam_qp, &self.w.cl, &self.w.cu);
        sanitize(&mut self.w.z_qp, &self.w.xl, &self.w.xu);
    }

    /// Rows of the augmented-Lagrangian convexification: equalities, and inequalities that are
    /// active at `x` with a nonzero multiplier of the right sign; `target = bound − g`. Same for
    /// the variable bounds.
    fn active_set(&mut self) {
        let w = &mut self.w;
        let tol = self.settings.tol_primal.max(1e-8);
        for i in 0..self.m {
            let (l, u, c, lam) = (w.cl[i], w.cu[i], w.c[i], w.lam[i]);
            let upper = lam > 0.0 && is_finite_bound(u) && (u - c).abs() <= tol * u.abs().max(1.0);
            let (a, t) = if l == u || upper {
                (1.0, u - c)
            } else if lam < 0.0 && is_finite_bound(l) && (c - l).abs() <= tol * l.abs().max(1.0) {
                (1.0, l - c)
            } else {
                (0.0, 0.0)
            };
            w.active[i] = a;
            w.target[i] = t;
        }
        for j in 0..self.n {
            let (l, u, x, z) = (w.xl[j], w.xu[j], w.x[j], w.z[j]);
            let upper = z > 0.0 && is_finite_bound(u) && (u - x).abs() <= tol * u.abs().max(1.0);
            let (a, t) = if l == u || upper {
                (1.0, u - x)
            } else if z < 0.0 && is_finite_bound(l) && (x - l).abs() <= tol * l.abs().max(1.0) {
                (1.0, l - x)
            } else {
                (0.0, 0.0)
            };
            w.active_bounds[j] = a;
            w.bound_target[j] = t;
        }
    }

    /// Hessian values (at multipliers `w.lam`, or the last elastic step's `w.lam_el`),
    /// convexification and the QP's vectors at the current iterate.
    fn prepare_qp<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        extra_shifts: u32,
        elastic_lam: bool,
    ) -> Result<(), SqpStatus> {
        let t = Instant::now();
        let ev0 = self.ev.time;
        let w = &mut self.w;
        if let Err(e) = self.hess.evaluate(
            nlp,
            &mut self.ev,
            &w.x,
            if elastic_lam { &w.lam_el } else { &w.lam },
            &mut self.asm.qp.P,
        ) {
            self.log.note(format_args!("Hessian evaluation failed: {e}"));
            return Err(SqpStatus::NumericalError);
        }
        self.active_set();
        let reg = &self.settings.regularization;
        let w = &self.w;
        let mut ok =
            self.hess.convexify(&mut self.asm.qp.P, reg, &w.jac, &w.active, &w.active_bounds);
        for _ in 0..extra_shifts {
            ok = ok && self.hess.force_shift(&mut self.asm.qp.P, reg);
        }
        self.timing.hessian += t.elapsed().as_secs_f64() - (self.ev.time - ev0);
        if !ok {
            self.log
                .note(format_args!("no Hessian shift up to delta_max made it positive definite"));
            return Err(SqpStatus::NumericalError);
        }
        let t = Instant::now();
        let w = &self.w;
        self.asm.set_jacobian(&w.jac);
        let sb = self.radius;
        self.asm.set_vectors(&w.g, &w.c, &w.cl, &w.cu, &w.x, &w.xl, &w.xu, sb);
        if self.hess.rho > 0.0 {
            // q −= ρ J_Aᵀ t_A (augmented-Lagrangian term, see hessian.rs).
            for (t, (&a, &ti)) in self.tmp_m.iter_mut().zip(w.active.iter().zip(&w.target)) {
                *t = -self.hess.rho * a * ti;
            }
            self.asm.add_jac_t_to_q(&w.jac, &self.tmp_m);
            for (j, q) in self.asm.qp.q.iter_mut().enumerate() {
                *q -= self.hess.rho * w.active_bounds[j] * w.bound_target[j];
            }
        }
        self.timing.qp_assembly += t.elapsed().as_secs_f64();

        Ok(())
    }

    /// Computes the step at the current iterate (Hessian, QP, fallbacks).
    pub(crate) fn compute_step<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        extra_shifts: u32,
        force_elastic: bool,
    ) -> Step {
        if let Err(st) = self.prepare_qp(nlp, extra_shifts, false) {
            return Step::Fail(st);
        }
        if force_elastic && self.m > 0 {
            return self.elastic_step(nlp, extra_shifts);
        }
        let mut shifts = 0;
        let mut failures = 0;
        loop {
            let st = match self.solve_main_qp() {
                Ok(s) => s,
                Err(s) => return Step::Fail(s),
            };
            self.log.note(format_args!("QP status {st:?}"));
            match st {
                s if s.is_solved() => {
                    self.take_solution(false);
                    return Step::Ready { elastic: false, theta_lin: 0.0, theta_inf: 0.0 };
                }
                QpStatus::PrimalInfeasible => break,
                QpStatus::MaxTime => return Step::Fail(SqpStatus::TimeLimit),
                // An iteration-limited QP solution is still a usable (inexact) step: the line
                // search judges it. This matters for ADMM on degenerate QPs.
                QpStatus::MaxIterations if self.qp_solution_finite() => {
                    self.take_solution(false);
                    return Step::Ready { elastic: false, theta_lin: 0.0, theta_inf: 0.0 };
                }
                QpStatus::DualInfeasible if shifts < 6 => shifts += 1,
                _ if failures < 1 => failures += 1,
                _ => break,
            }
            let reg = &self.settings.regularization;
            if !self.hess.force_shift(&mut self.asm.qp.P, reg) {
                break;
            }
        }
        if self.m == 0 {
            return Step::Fail(SqpStatus::QpFailed);
        }
        self.elastic_step(nlp, extra_shifts)
    }

    /// The elastic step. After an elastic step the Hessian is rebuilt with that step's
    /// multipliers (`±ν` on violated rows): the elastic QP models the l1 penalty function, whose
    /// curvature includes the constraints' (`w.lam` is zero then, see `Solver::accept`).
    fn elastic_step<N: Nlp + ?Sized>(&mut self, nlp: &mut N, extra_shifts: u32) -> Step {
        if self.qp_factory.is_some() && !self.unstructured_elastic {
            self.log.notice(format_args!(
                "the QP is infeasible (the linearization is inconsistent) and its elastic form \
                 has no structured solver; the unreduced elastic QP is not attempted (minutes on \
                 a large problem: allowed with --qp sparse). The interior-point solver handles \
                 this case (--solver ipm)"
            ));
            return Step::Fail(SqpStatus::QpFailed);
        }
        if self.w.lam_el.iter().any(|&v| v != 0.0) {
            if let Err(st) = self.prepare_qp(nlp, extra_shifts, true) {
                return Step::Fail(st);
            }
        }
        let t = Instant::now();
        self.asm.refresh_scaled();
        if self.elastic.is_none() {
            self.elastic = Some(ElasticQp::new(&self.asm.scaled));
        }
        let Some(el) = self.elastic.as_mut() else { return Step::Fail(SqpStatus::QpFailed) };
        el.fill(&self.asm.scaled, self.nu);
        let r = match el.solver.as_mut() {
            Some(s) => s.update_values(&el.qp).map(|_| 0.0),
            None => {
                let ts = Instant::now();
                create_solver(self.settings.backend, &el.qp, &self.settings.qp).map(|s| {
                    el.solver = Some(s);
                    ts.elapsed().as_secs_f64()
                })
            }
        };
        match r {
            Ok(setup) => {
                self.timing.qp_setup += setup;
                self.timing.qp_assembly += t.elapsed().as_secs_f64() - setup;
            }
            Err(e) => {
                self.log.note(format_args!("elastic QP setup/update failed: {e}"));
                return Step::Fail(SqpStatus::QpFailed);
            }
        }
        let (theta1, _) = violation(&self.w.c, &self.w.cl, &self.w.cu);
        let fail = |st: QpStatus| {
            if st == QpStatus::MaxTime {
                SqpStatus::TimeLimit
            } else {
                SqpStatus::QpFailed
            }
        };
        // An iteration-limited solution is inexact but usable, as for the main QP.
        let usable = |st: QpStatus| st.is_solved() || st == QpStatus::MaxIterations;
        let st = self.run_qp(true);
        if !usable(st) {
            self.log.note(format_args!("elastic QP status {st:?}"));
            return Step::Fail(fail(st));
        }
        let slack = |s: &Self| match s.elastic.as_ref() {
            Some(e) => e.solver.as_ref().map_or(0.0, |q| e.slack_sum(q.solution().x)),
            None => 0.0,
        };
        let mut theta_lin = slack(self);
        self.take_solution(true);
        let pen = self.settings.penalty.clone();
        if theta_lin <= self.settings.tol_primal || self.nu >= pen.max {
            self.log
                .note(format_args!("elastic step: nu {:.3e}, linearized {theta_lin:.6e}", self.nu));
            return Step::Ready { elastic: true, theta_lin, theta_inf: theta_lin };
        }
        // Reference: the linearized violation with a penalty large enough to dominate the
        // objective model, `θ_∞` (the best the linearization allows within the step box).
        let gmax = self.w.g.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        let nu_inf = (1e3 * self.nu.max(gmax)).min(pen.max);
        let theta_inf = match self.solve_elastic_with(nu_inf) {
            Some(t) => t.min(theta_lin),
            None => theta_lin,
        };
        // Steering: raise ν until the step achieves a tenth of the achievable reduction.
        let target = theta1 - 0.1 * (theta1 - theta_inf).max(0.0);
        let mut nu = self.nu;
        while theta_lin > target && nu < nu_inf {
            nu = (nu * pen.elastic_increase).min(nu_inf);
            match self.solve_elastic_with(nu) {
                Some(t) => {
                    theta_lin = t;
                    self.nu = nu;
                    self.take_solution(true);
                }
                None => break,
            }
        }
        self.log.note(format_args!(
            "elastic step: nu {:.3e}, linearized {theta_lin:.6e}, best {theta_inf:.6e} ({:.2e} below current), current \
             {theta1:.6e}",
            self.nu,
            theta1 - theta_inf
        ));
        Step::Ready { elastic: true, theta_lin, theta_inf }
    }

    /// Re-solves the elastic QP with penalty `nu`; its linearized violation if usable.
    fn solve_elastic_with(&mut self, nu: f64) -> Option<f64> {
        let el = self.elastic.as_mut()?;
        el.set_penalty(nu);
        let upd = el.solver.as_mut().map(|s| s.update_vectors(&el.qp));
        if !matches!(upd, Some(Ok(()))) {
            return None;
        }
        let st = self.run_qp(true);
        if !(st.is_solved() || st == QpStatus::MaxIterations) {
            return None;
        }
        let e = self.elastic.as_ref()?;
        e.solver.as_ref().map(|q| e.slack_sum(q.solution().x))
    }
}
