//! The SQP iteration.
//!
//! The entry point here is [`Solver`]: [`Solver::new`] fixes every pattern from the problem's
//! declarations, [`Solver::solve`] runs the iteration (see [`crate::sqp`] for the algorithm).

use super::assemble::QpAssembly;
use super::eval::Evaluator;
use super::hessian::QpHessian;
use super::kkt::{measures, violation, Measures};
use super::log::IterationLog;
use super::merit::Search;
use super::settings::{DualStep, Globalization, SqpSettings, StepBox};
use super::state::{Filter, ProgressCallback, QpFactory, Solver, StepWork};
use super::status::{IterationStats, SqpResult, SqpStatus, Timing};
use super::step::Step;
use super::work::Work;
use super::SqpError;
use crate::nlp::{first_non_finite, Nlp, NlpError};
use crate::qp::is_finite_bound;
use std::io::Write;
use std::time::Instant;

/// Smallest relative step box (see the step-box comment in `iterate`).
const MIN_RADIUS: f64 = 1e-4;

/// The best iterate seen so far.
struct Best {
    x: Vec<f64>,
    lam: Vec<f64>,
    z: Vec<f64>,
    c: Vec<f64>,
    f: f64,
    meas: Measures,
    iter: usize,
    score: f64,
}

impl Best {
    /// The current iterate of `w` (iteration `iter`, measures `meas`, score `score`).
    fn current(w: &Work, meas: Measures, iter: usize, score: f64) -> Self {
        Self {
            x: w.x.clone(),
            lam: w.lam.clone(),
            z: w.z.clone(),
            c: w.c.clone(),
            f: w.f,
            meas,
            iter,
            score,
        }
    }
}

/// The step of an iteration, accepted by the line search: from the elastic QP or not, its
/// length, whether it was a second-order correction, and (filter) whether it was an f-type
/// step.
#[derive(Clone, Copy)]
struct Accepted {
    elastic: bool,
    alpha: f64,
    soc: bool,
    f_type: bool,
}

/// Details of the step that produced the current iterate (for its log row).
#[derive(Default, Clone, Copy)]
struct StepInfo {
    step_norm: f64,
    alpha: f64,
    qp_iterations: u32,
    penalty: f64,
    regularization: f64,
    elastic: bool,
    soc: bool,
    trials: u32,
}

fn check_bounds(what: &'static str, lo: &[f64], hi: &[f64]) -> Result<(), NlpError> {
    for (i, (&l, &u)) in lo.iter().zip(hi).enumerate() {
        if l.is_nan() || u.is_nan() || l > u {
            return Err(NlpError::Bounds { what, index: i, lower: l, upper: u });
        }
    }
    Ok(())
}

impl Solver {
    /// Validates `settings` and fixes the QP patterns from `nlp`'s declarations (Jacobian,
    /// Hessian or least-squares pattern). No callback is evaluated here.
    pub fn new<N: Nlp + ?Sized>(nlp: &N, settings: SqpSettings) -> Result<Self, SqpError> {
        settings.validate()?;
        let n = nlp.num_variables();
        let m = nlp.num_constraints();
        let jp = nlp.jacobian_pattern();
        jp.check("Jacobian", m, n)?;
        let (hess, p) = QpHessian::new(
            nlp,
            settings.hessian,
            &settings.regularization,
            settings.bfgs_max_variables,
            &jp,
        )?;
        let mut asm = QpAssembly::new(m, p, &jp)?;
        if settings.variable_scaling && nlp.variable_scales(&mut asm.col_scale) {
            if let Some(i) = asm.col_scale.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(NlpError::Scale { index: i, value: asm.col_scale[i] }.into());
            }
        } else {
            asm.col_scale.fill(1.0);
        }
        let out: Option<Box<dyn Write + Send>> =
            if settings.print_level > 0 { Some(Box::new(std::io::stdout())) } else { None };
        let log = IterationLog::new(out, settings.print_level);
        Ok(Self {
            n,
            m,
            hess,
            asm,
            qp: None,
            elastic: None,
            ev: Evaluator::new(n, m, jp.rows.clone()),
            w: Work::new(n, m, jp.len()),
            tmp_n: vec![0.0; n],
            tmp_m: vec![0.0; m],
            zero_n: vec![0.0; n],
            nu: settings.penalty.initial,
            radius: settings.step_bound,
            filter: Filter::default(),
            timing: Timing::default(),
            log,
            step_work: StepWork::default(),
            callback: None,
            qp_factory: None,
            qp_factory_name: None,
            unstructured_elastic: false,
            start: Instant::now(),
            finite_kinds: Vec::new(),
            settings,
        })
    }

    /// Sends the iteration log to `out` (printed when `print_level >= 1`; stdout by default).
    pub fn set_log_writer(&mut self, out: Box<dyn Write + Send>) {
        self.log.set_writer(out);
    }

    /// Sets the print level (0 quiet, 1 iteration log, 2 details).
    pub fn set_print_level(&mut self, level: u8) {
        self.settings.print_level = level.min(2);
        self.log.set_level(self.settings.print_level);
    }

    /// Uses `factory` (a backend called `name` in the log) to build the backend of the main QP
    /// instead of the settings' backend. The elastic QP has no structured form: with a factory it
    /// is not solved (it would go to the settings' backend on the unreduced QP, minutes on a
    /// large problem), and an iteration that needs it ends the solve with
    /// [`SqpStatus::QpFailed`](super::SqpStatus::QpFailed) and a message, unless
    /// [`Solver::allow_unstructured_elastic`] allows it.
    pub fn set_qp_factory(&mut self, name: &'static str, factory: QpFactory) {
        self.qp_factory = Some(factory);
        self.qp_factory_name = Some(name);
    }

    /// With a [`Solver::set_qp_factory`] backend: let the elastic QP go to the settings'
    /// (unstructured) backend. Default `false`.
    pub fn allow_unstructured_elastic(&mut self, allow: bool) {
        self.unstructured_elastic = allow;
    }

    /// Installs a progress callback (see [`ProgressCallback`]).
    pub fn set_progress_callback(&mut self, cb: ProgressCallback) {
        self.callback = Some(cb);
    }

    /// The settings in use.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }

    /// Solves from the problem's [`Nlp::initial_point`].
    pub fn solve<N: Nlp + ?Sized>(&mut self, nlp: &mut N) -> Result<SqpResult, SqpError> {
        let mut x0 = vec![0.0; self.n];
        nlp.initial_point(&mut x0);
        self.solve_from(nlp, &x0)
    }

    /// Solves from `x0` (projected onto the variable bounds). Errors are bad input only (sizes,
    /// bounds, non-finite `x0`); how the solve ended is the result's status.
    #[allow(clippy::needless_range_loop)]
    pub fn solve_from<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        x0: &[f64],
    ) -> Result<SqpResult, SqpError> {
        let (n, m) = (self.n, self.m);
        if nlp.num_variables() != n || nlp.num_constraints() != m {
            return Err(SqpError::ProblemChanged);
        }
        if x0.len() != n {
            return Err(SqpError::Dimension { what: "x0", expected: n, got: x0.len() });
        }
        if let Some(i) = first_non_finite(x0) {
            return Err(NlpError::InitialPoint(i).into());
        }
        self.start = Instant::now();
        self.timing = Timing::default();
        self.ev.reset();
        let w = &mut self.w;
        nlp.variable_bounds(&mut w.xl, &mut w.xu);
        nlp.constraint_bounds(&mut w.cl_raw, &mut w.cu_raw);
        check_bounds("variable", &w.xl, &w.xu)?;
        check_bounds("constraint", &w.cl_raw, &w.cu_raw)?;
        let kinds: Vec<(bool, bool)> = w
            .xl
            .iter()
            .zip(&w.xu)
            .chain(w.cl_raw.iter().zip(&w.cu_raw))
            .map(|(&l, &u)| (is_finite_bound(l), if l == u { true } else { is_finite_bound(u) }))
            .collect();
        if kinds != self.finite_kinds {
            self.qp = None;
            self.elastic = None;
            self.finite_kinds = kinds;
        }
        let (kp, kf) = (self.settings.bound_push, self.settings.bound_frac);
        for j in 0..n {
            let (l, u) = (w.xl[j], w.xu[j]);
            let width =
                if is_finite_bound(l) && is_finite_bound(u) { u - l } else { f64::INFINITY };
            let lo =
                if is_finite_bound(l) { l + (kp * l.abs().max(1.0)).min(kf * width) } else { l };
            let hi =
                if is_finite_bound(u) { u - (kp * u.abs().max(1.0)).min(kf * width) } else { u };
            w.x[j] = if lo <= hi { x0[j].clamp(lo, hi) } else { x0[j].clamp(l, u) };
        }
        w.lam.fill(0.0);
        w.lam_el.fill(0.0);
        w.z.fill(0.0);
        self.nu = self.settings.penalty.initial;
        self.radius = self.initial_radius();
        self.hess.bfgs_reset();
        let backend = match self.qp_factory_name {
            Some(name) if self.unstructured_elastic => {
                format!("{name} (elastic QPs: {})", self.settings.backend.name())
            }
            Some(name) => format!("{name} (no elastic QPs)"),
            None => self.settings.backend.name().to_string(),
        };
        self.log.header(n, m, &backend, self.hess.describe());

        let w = &mut self.w;
        let first = self
            .ev
            .functions(nlp, &w.x, &mut w.c)
            .and_then(|f| self.ev.derivatives(nlp, &w.x, &mut w.g, &mut w.jac).map(|_| f));
        match first {
            Ok(f) => w.f = f,
            Err(e) => {
                self.log.note(format_args!("evaluation at the starting point failed: {e}"));
                return Ok(self.start_failure());
            }
        }
        if self.settings.scaling {
            let s = &self.settings;
            self.ev.set_scaling(
                s.scaling_max_gradient,
                s.scaling_min_factor,
                &mut w.f,
                &mut w.c,
                &mut w.g,
                &mut w.jac,
            );
        }
        for i in 0..m {
            w.cl[i] = w.cl_raw[i] * self.ev.con_scale[i];
            w.cu[i] = w.cu_raw[i] * self.ev.con_scale[i];
        }
        let (theta0, theta0_max) = violation(&w.c, &w.cl, &w.cu);
        self.filter.reset(theta0, theta0_max, &self.settings.filter);
        Ok(self.iterate(nlp))
    }

    /// The relative step box at the start (`+inf` without a box).
    fn initial_radius(&self) -> f64 {
        match self.settings.step_box {
            StepBox::Off => f64::INFINITY,
            StepBox::Adaptive | StepBox::Fixed => self.settings.step_bound,
        }
    }

    fn tolerances(&self) -> (f64, f64, f64) {
        let s = &self.settings;
        (s.tol_primal, s.tol_dual, s.tol_compl)
    }

    fn current_measures(&mut self) -> Measures {
        let w = &mut self.w;
        w.glag.copy_from_slice(&w.g);
        self.asm.jac_t_mul_add(&w.jac, &w.lam, &mut w.glag);
        for (gl, &zj) in w.glag.iter_mut().zip(&w.z) {
            *gl += zj;
        }
        measures(&w.glag, &w.c, &w.cl, &w.cu, &w.x, &w.xl, &w.xu, &w.lam, &w.z)
    }

    /// The SQP iteration: measure and log the iterate, keep the best, stop
    /// ([`Solver::termination`]) or find a step ([`Solver::find_step`]), update the filter and
    /// the step box, accept.
    fn iterate<N: Nlp + ?Sized>(&mut self, nlp: &mut N) -> SqpResult {
        let (tp, td, tc) = self.tolerances();
        let mut stats: Vec<IterationStats> = Vec::new();
        let mut best: Option<Best> = None;
        let mut acceptable = 0usize;
        let mut iter = 0usize;
        let mut info = StepInfo::default();
        let status = loop {
            let meas = self.current_measures();
            let row = self.log_row(iter, meas, &info);
            stats.push(row);
            let score = meas.score(tp, td, tc);
            if best.as_ref().is_none_or(|b| score <= b.score) {
                best = Some(Best::current(&self.w, meas, iter, score));
            }
            // The last iteration's duration, to stop before one that would not end within the
            // time limit (a QP of the structured backend cannot be interrupted).
            let last_iteration = match (stats.iter().rev().nth(1), stats.last()) {
                (Some(a), Some(b)) => b.time - a.time,
                _ => 0.0,
            };
            if let Some(status) = self.termination(meas, &row, last_iteration, &mut acceptable) {
                break status;
            }
            let best_acceptable = best.as_ref().is_some_and(|b| self.is_acceptable(b.meas));
            self.step_work = StepWork::default();
            let step = match self.find_step(nlp, best_acceptable) {
                Ok(step) => step,
                Err(status) => break status,
            };
            if self.settings.globalization == Globalization::Filter {
                self.update_filter(step.elastic, step.f_type);
            }
            self.update_step_box(step.alpha);
            info = StepInfo {
                step_norm: self.w.d.iter().fold(0.0f64, |a, v| a.max(v.abs())),
                alpha: step.alpha,
                qp_iterations: self.step_work.qp_iterations,
                penalty: self.nu,
                regularization: self.hess.delta,
                elastic: step.elastic,
                soc: step.soc,
                trials: self.step_work.trials,
            };
            if self.accept(nlp, step.elastic, step.alpha).is_err() {
                break SqpStatus::NumericalError;
            }
            iter += 1;
        };
        // A locally infeasible solve returns where the violation is stationary (the last
        // iterate), not the iterate with the best KKT score.
        let best = if status == SqpStatus::LocallyInfeasible {
            let meas = self.current_measures();
            Some(Best::current(&self.w, meas, iter, meas.score(tp, td, tc)))
        } else {
            best
        };
        self.finish(status, best, stats, iter)
    }

    /// The log row of iterate `iter` with measures `meas`, produced by the step `info`;
    /// written to the log.
    fn log_row(&mut self, iter: usize, meas: Measures, info: &StepInfo) -> IterationStats {
        let row = IterationStats {
            iter,
            objective: self.w.f / self.ev.obj_scale,
            inf_pr: meas.inf_pr,
            inf_du: meas.inf_du,
            inf_co: meas.inf_co,
            step_norm: info.step_norm,
            alpha: info.alpha,
            qp_iterations: info.qp_iterations,
            penalty: info.penalty,
            regularization: info.regularization,
            elastic: info.elastic,
            soc: info.soc,
            trials: info.trials,
            time: self.elapsed(),
        };
        self.log.row(&row);
        row
    }

    /// Are `meas` within the acceptable tolerances?
    fn is_acceptable(&self, meas: Measures) -> bool {
        let s = &self.settings;
        meas.within(s.acceptable_tol_primal, s.acceptable_tol_dual, s.acceptable_tol_compl)
    }

    /// Why the solve stops at the current iterate (measures `meas`, log row `row`), if it does:
    /// converged, acceptable for `acceptable_iter` consecutive iterates (`acceptable` counts
    /// them), the iteration limit, the time limit (before an iteration predicted by the last
    /// one's duration `last_iteration` not to end within it), or the progress callback.
    fn termination(
        &mut self,
        meas: Measures,
        row: &IterationStats,
        last_iteration: f64,
        acceptable: &mut usize,
    ) -> Option<SqpStatus> {
        let (tp, td, tc) = self.tolerances();
        if meas.within(tp, td, tc) {
            return Some(SqpStatus::Solved);
        }
        if self.is_acceptable(meas) {
            *acceptable += 1;
            if *acceptable >= self.settings.acceptable_iter {
                return Some(SqpStatus::AcceptableSolved);
            }
        } else {
            *acceptable = 0;
        }
        if row.iter >= self.settings.max_iter {
            return Some(SqpStatus::MaxIterations);
        }
        if self.elapsed() + last_iteration >= self.settings.max_time {
            return Some(SqpStatus::TimeLimit);
        }
        if let Some(cb) = self.callback.as_mut() {
            if cb(row).is_break() {
                return Some(SqpStatus::UserStop);
            }
        }
        None
    }

    /// The step at the current iterate, with retries after a failed line search: first (if
    /// infeasible) the elastic QP (with the filter: the restoration phase), then larger Hessian
    /// shifts. `best_acceptable`: the best iterate so far is acceptable (a QP or line-search
    /// failure then ends the solve as acceptable). The error is how the solve ends.
    fn find_step<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        best_acceptable: bool,
    ) -> Result<Accepted, SqpStatus> {
        let tp = self.settings.tol_primal;
        let filter = self.settings.globalization == Globalization::Filter;
        let mut ls_failures = 0u32;
        let mut force_elastic = false;
        loop {
            let want_elastic = force_elastic || (filter && self.filter.restoration);
            let (elastic, theta_lin, theta_inf) =
                match self.compute_step(nlp, 2 * ls_failures, want_elastic) {
                    Step::Ready { elastic, theta_lin, theta_inf } => {
                        (elastic, theta_lin, theta_inf)
                    }
                    Step::Fail(SqpStatus::QpFailed) if best_acceptable => {
                        return Err(SqpStatus::AcceptableSolved)
                    }
                    Step::Fail(st) => return Err(st),
                };
            let (theta1, theta_max) = violation(&self.w.c, &self.w.cl, &self.w.cu);
            // Local infeasibility: the linearization cannot reduce the violation, measured
            // per unit of the (relative) step box so that a small box does not fake it.
            if elastic
                && theta_max > tp
                && (theta1 - theta_inf) / self.radius.min(1.0)
                    <= self.settings.tol_infeasibility * theta1.max(1.0)
            {
                return Err(SqpStatus::LocallyInfeasible);
            }
            let search = if filter && !elastic {
                self.filter_search(nlp)
            } else {
                self.line_search(nlp, elastic, theta_lin)
            };
            match search {
                Search::Accepted { alpha, soc, f_type } => {
                    return Ok(Accepted { elastic, alpha, soc, f_type })
                }
                Search::Failed { nonfinite: true } => return Err(SqpStatus::NumericalError),
                Search::Failed { .. } if elastic && theta_max > tp => {
                    return Err(SqpStatus::LocallyInfeasible)
                }
                Search::Failed { .. } if !elastic && theta_max > tp && self.m > 0 => {
                    self.log.note(format_args!(
                        "line search failed; retry with the elastic QP{}",
                        if filter { " (restoration)" } else { "" }
                    ));
                    force_elastic = true;
                }
                Search::Failed { .. } => {
                    ls_failures += 1;
                    self.hess.bfgs_reset();
                    self.log.note(format_args!("line search failed; retry {ls_failures}"));
                    if ls_failures > 3 {
                        return Err(if best_acceptable {
                            SqpStatus::AcceptableSolved
                        } else {
                            SqpStatus::LineSearchFailed
                        });
                    }
                }
            }
        }
    }

    /// Step box: after a shortened step (`alpha < 1`) the next QP may move at most twice as far
    /// (in relative terms) as this step did, so that a linearization that is poor far away
    /// makes the next QP infeasible (elastic) rather than produce another huge step; after a
    /// full step the box doubles, up to `step_bound`. It never shrinks below MIN_RADIUS, so
    /// that progress (and infeasibility detection) cannot stall on it.
    fn update_step_box(&mut self, alpha: f64) {
        if self.settings.step_box != StepBox::Adaptive {
            return;
        }
        let rel = (0..self.n).fold(0.0f64, |a, j| {
            a.max((self.w.xt[j] - self.w.x[j]).abs() / self.w.x[j].abs().max(1.0))
        });
        let bound = self.settings.step_bound;
        self.radius = if alpha < 1.0 {
            (2.0 * rel).max(MIN_RADIUS)
        } else {
            (2.0 * self.radius.max(rel)).min(bound)
        }
        .min(bound);
    }

    /// Moves to the accepted trial point and evaluates derivatives there.
    ///
    /// After an elastic step the constraint multipliers are reset to zero: the elastic QP's
    /// multipliers are `±ν` on violated rows (the subgradient of the penalty), poor estimates
    /// whose curvature terms would dominate the next Hessian (IPOPT likewise resets them after
    /// restoration).
    ///
    /// With [`DualStep::Primal`] the multipliers move by the step length `alpha` towards the
    /// QP's (bound multipliers whose bound is no longer active drop to zero).
    fn accept<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        elastic: bool,
        alpha: f64,
    ) -> Result<(), ()> {
        let bfgs = self.hess.is_bfgs();
        let a = if self.settings.dual_step == DualStep::Primal { alpha } else { 1.0 };
        let w = &mut self.w;
        if elastic {
            w.lam.fill(0.0);
            w.lam_el.copy_from_slice(&w.lam_qp);
        } else {
            for (l, &lq) in w.lam.iter_mut().zip(&w.lam_qp) {
                *l += a * (lq - *l);
            }
            w.lam_el.fill(0.0);
        }
        for (z, &zq) in w.z.iter_mut().zip(&w.z_qp) {
            *z += a * (zq - *z);
        }
        if bfgs {
            w.glag_old.copy_from_slice(&w.g);
            self.asm.jac_t_mul_add(&w.jac, &w.lam, &mut w.glag_old);
        }
        std::mem::swap(&mut w.x_old, &mut w.x);
        std::mem::swap(&mut w.x, &mut w.xt);
        std::mem::swap(&mut w.c, &mut w.ct);
        w.f = w.ft;
        if let Err(e) = self.ev.derivatives(nlp, &w.x, &mut w.g, &mut w.jac) {
            self.log.note(format_args!("derivative evaluation failed: {e}"));
            return Err(());
        }
        if bfgs {
            w.glag.copy_from_slice(&w.g);
            self.asm.jac_t_mul_add(&w.jac, &w.lam, &mut w.glag);
            for j in 0..self.n {
                self.tmp_n[j] = w.x[j] - w.x_old[j];
                w.glag[j] -= w.glag_old[j];
            }
            self.hess.bfgs_update(&self.tmp_n, &w.glag);
        }
        Ok(())
    }

    fn start_failure(&mut self) -> SqpResult {
        let nan = Measures { inf_pr: f64::NAN, inf_du: f64::NAN, inf_co: f64::NAN };
        let best = Best {
            c: vec![f64::NAN; self.m],
            f: f64::NAN,
            ..Best::current(&self.w, nan, 0, f64::INFINITY)
        };
        self.finish(SqpStatus::NumericalError, Some(best), Vec::new(), 0)
    }

    fn finish(
        &mut self,
        status: SqpStatus,
        best: Option<Best>,
        stats: Vec<IterationStats>,
        iterations: usize,
    ) -> SqpResult {
        let w = &self.w;
        let best = best
            .unwrap_or_else(|| Best::current(w, Measures::default(), iterations, f64::INFINITY));
        let (lambda, z) = self.ev.unscale_multipliers(&best.lam, &best.z);
        let mut viol = 0.0f64;
        for i in 0..self.m {
            let ci = best.c[i] / self.ev.con_scale[i];
            viol = viol.max((w.cl_raw[i] - ci).max(ci - w.cu_raw[i]).max(0.0));
        }
        if best.c.iter().any(|v| v.is_nan()) {
            viol = f64::NAN;
        }
        self.timing.total = self.elapsed();
        self.timing.evaluation = self.ev.time;
        let result = SqpResult {
            status,
            x: best.x,
            lambda,
            z,
            objective: best.f / self.ev.obj_scale,
            constraint_violation: viol,
            inf_pr: best.meas.inf_pr,
            inf_du: best.meas.inf_du,
            inf_co: best.meas.inf_co,
            iterations,
            best_iteration: best.iter,
            stats,
            timing: self.timing,
            counts: self.ev.counts,
            objective_scale: self.ev.obj_scale,
        };
        self.log.summary(&result);
        result
    }
}
