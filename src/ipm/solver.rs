//! The interior-point iteration (see [`crate::ipm`] for the algorithm).
//!
//! The entry point here is [`Ipm`]. One solve is a [`Run`]: the problem's data, the current
//! primal-dual iterate, the filter and the statistics; its methods are the steps of the
//! iteration (measures, barrier update, inertia-corrected factorization, line search).

#![allow(clippy::needless_range_loop)] // index loops over several parallel vectors

use super::backend::{Inertia, KktBackend, KktDiagonal, KktPoint};
use super::filter::{Acceptance, Filter, LineSearchPoint};
use super::settings::{IpmSettings, MuStrategy};
use super::status::{IpmCounts, IpmInfeasibility, IpmIteration, IpmResult, IpmStatus, IpmTiming};
use super::IpmError;
use crate::nlp::{first_non_finite, Nlp, NlpError};
use std::io::Write;
use std::time::Instant;

/// Bounds at or beyond this magnitude are infinite.
const INF_BOUND: f64 = 1e20;

/// Interior-point solver; see the [module documentation](crate::ipm).
pub struct Ipm {
    settings: IpmSettings,
    out: Option<Box<dyn Write + Send>>,
}

impl Ipm {
    /// A solver with validated `settings`; the log goes to stdout when `print_level ≥ 1`.
    pub fn new(settings: IpmSettings) -> Result<Self, IpmError> {
        settings.validate()?;
        let out: Option<Box<dyn Write + Send>> =
            if settings.print_level > 0 { Some(Box::new(std::io::stdout())) } else { None };
        Ok(Self { settings, out })
    }

    /// Sends the iteration log to `out` (printed when `print_level ≥ 1`).
    pub fn set_log_writer(&mut self, out: Box<dyn Write + Send>) {
        self.out = Some(out);
    }

    /// The settings in use.
    pub fn settings(&self) -> &IpmSettings {
        &self.settings
    }

    /// Solves from the problem's [`Nlp::initial_point`].
    pub fn solve<P, B>(&mut self, nlp: &mut P, backend: &mut B) -> Result<IpmResult, IpmError>
    where
        P: Nlp + ?Sized,
        B: KktBackend<P>,
    {
        let mut x0 = vec![0.0; nlp.num_variables()];
        nlp.initial_point(&mut x0);
        self.solve_from(nlp, backend, &x0)
    }

    /// Solves from `x0` (moved inside the bounds). Errors are bad input only; how the solve
    /// ended is the result's status.
    pub fn solve_from<P, B>(
        &mut self,
        nlp: &mut P,
        backend: &mut B,
        x0: &[f64],
    ) -> Result<IpmResult, IpmError>
    where
        P: Nlp + ?Sized,
        B: KktBackend<P>,
    {
        self.solve_from_warm(nlp, backend, x0, None)
    }

    /// Solves from `x0` and, if given, the multipliers of a previous solve of a neighbouring
    /// problem (same variables and constraints; [`WarmDuals`]) instead of the least-squares
    /// constraint multipliers and [`IpmSettings::bound_mult_init`]. A warm start usually also
    /// wants a small [`IpmSettings::mu_init`] and [`IpmSettings::bound_push`] /
    /// [`IpmSettings::bound_frac`], so that the start stays near the previous solution.
    pub fn solve_from_warm<P, B>(
        &mut self,
        nlp: &mut P,
        backend: &mut B,
        x0: &[f64],
        duals: Option<&WarmDuals>,
    ) -> Result<IpmResult, IpmError>
    where
        P: Nlp + ?Sized,
        B: KktBackend<P>,
    {
        let settings = self.settings.clone();
        let out = if settings.print_level > 0 { self.out.as_mut() } else { None };
        let mut run = Run::new(nlp, backend, &settings, out, x0)?;
        if let Some(d) = duals {
            run.warm_duals(d)?;
        }
        Ok(run.run())
    }
}

/// Multipliers to start an interior-point solve from, unscaled and with the sign conventions of
/// [`IpmResult`] (whose `lambda` and `z` they usually are).
#[derive(Debug, Clone, PartialEq)]
pub struct WarmDuals {
    /// Constraint multipliers (length m; Lagrangian `f + λᵀg + zᵀx`).
    pub lambda: Vec<f64>,
    /// Net bound multipliers (length n; positive at the upper bound, negative at the lower).
    pub z: Vec<f64>,
}

/// Simple bounds after relaxation (`has_*` false where infinite).
pub(super) struct Bounds {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    pub has_lo: Vec<bool>,
    pub has_hi: Vec<bool>,
}

impl Bounds {
    /// Slacks `x − x_l` and `x_u − x` (1 where there is no bound).
    pub fn slacks(&self, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let sl = x
            .iter()
            .enumerate()
            .map(|(i, &v)| if self.has_lo[i] { v - self.lo[i] } else { 1.0 })
            .collect();
        let su = x
            .iter()
            .enumerate()
            .map(|(i, &v)| if self.has_hi[i] { self.hi[i] - v } else { 1.0 })
            .collect();
        (sl, su)
    }

    /// `−μ Σ ln(slack)` over the finite bounds.
    pub fn barrier(&self, mu: f64, sl: &[f64], su: &[f64]) -> f64 {
        let mut b = 0.0;
        for i in 0..sl.len() {
            if self.has_lo[i] {
                b -= mu * sl[i].ln();
            }
            if self.has_hi[i] {
                b -= mu * su[i].ln();
            }
        }
        b
    }

    /// Number of finite bounds.
    pub fn count(&self) -> usize {
        self.has_lo.iter().filter(|&&b| b).count() + self.has_hi.iter().filter(|&&b| b).count()
    }

    /// Largest `α ≤ 1` with `slack + α d_slack ≥ (1 − τ) slack` for `x + α dx`.
    pub fn max_step(&self, sl: &[f64], su: &[f64], dx: &[f64], tau: f64) -> f64 {
        let mut a = 1.0f64;
        for i in 0..dx.len() {
            if self.has_lo[i] && dx[i] < 0.0 {
                a = a.min(tau * sl[i] / -dx[i]);
            }
            if self.has_hi[i] && dx[i] > 0.0 {
                a = a.min(tau * su[i] / dx[i]);
            }
        }
        a
    }
}

/// Largest `α ≤ 1` with `v + α dv ≥ (1 − τ) v` (entries with `mask` false ignored).
pub(super) fn max_step_positive(v: &[f64], dv: &[f64], mask: &[bool], tau: f64) -> f64 {
    let mut a = 1.0f64;
    for i in 0..v.len() {
        if mask[i] && dv[i] < 0.0 {
            a = a.min(tau * v[i] / -dv[i]);
        }
    }
    a
}

/// Why a step could not be computed.
#[derive(Debug)]
pub(super) enum StepError {
    /// The wall-time limit passed inside the linear algebra.
    TimeLimit,
    /// Anything else (the message says what).
    Failed(String),
}

impl From<super::backend::KktError> for StepError {
    fn from(e: super::backend::KktError) -> Self {
        match e {
            super::backend::KktError::TimeLimit => Self::TimeLimit,
            e => Self::Failed(e.to_string()),
        }
    }
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TimeLimit => write!(f, "wall-time limit reached"),
            Self::Failed(m) => write!(f, "{m}"),
        }
    }
}

/// A successful factorization: its primal shift, curvature weight and duration.
pub(super) struct Factorization {
    pub delta: f64,
    pub beta: f64,
    pub seconds: f64,
}

/// KKT measures of an iterate (scaled unless marked).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Measures {
    pub inf_pr: f64,
    pub inf_du: f64,
    pub compl0: f64,
    pub e0: f64,
    pub e_mu: f64,
    pub inf_pr_unscaled: f64,
    pub inf_du_unscaled: f64,
    pub compl_unscaled: f64,
}

/// The best iterate seen (returned unless the solve succeeds).
struct Best {
    x: Vec<f64>,
    lam: Vec<f64>,
    zl: Vec<f64>,
    zu: Vec<f64>,
    f: f64,
    meas: Measures,
    score: (bool, f64),
}

/// A Newton direction: primal, multiplier and bound-multiplier parts.
pub(super) struct Direction {
    pub dx: Vec<f64>,
    pub dlam: Vec<f64>,
    pub dzl: Vec<f64>,
    pub dzu: Vec<f64>,
}

/// How a line search ended.
enum Search {
    /// A trial point was accepted (and is now the iterate).
    Accepted,
    /// No acceptable step length above `α_min`: restoration.
    Failed,
    /// The wall-time limit was reached during the search.
    TimeLimit,
}

/// One solve.
pub(super) struct Run<'a, P: ?Sized, B> {
    pub nlp: &'a mut P,
    pub backend: &'a mut B,
    pub s: &'a IpmSettings,
    out: Option<&'a mut Box<dyn Write + Send>>,
    pub n: usize,
    pub m: usize,
    jrows: Vec<usize>,
    jcols: Vec<usize>,
    pub bounds: Bounds,
    g_target: Vec<f64>,
    /// Objective scale.
    pub sf: f64,
    /// Constraint row scales.
    pub sc: Vec<f64>,
    /// Current iterate and its values (scaled problem).
    pub x: Vec<f64>,
    pub f: f64,
    pub c: Vec<f64>,
    pub grad: Vec<f64>,
    pub jac: Vec<f64>,
    pub lam: Vec<f64>,
    pub zl: Vec<f64>,
    pub zu: Vec<f64>,
    pub mu: f64,
    pub tau: f64,
    pub filter: Filter,
    /// Last nonzero primal shift.
    pub delta_w_last: f64,
    /// Adaptive μ: in the monotone fallback until the barrier problem is solved.
    monotone_fallback: bool,
    /// Adaptive μ: reference KKT errors of the last iterations (progress test).
    e0_history: Vec<f64>,
    pub timing: IpmTiming,
    pub counts: IpmCounts,
    pub stats: Vec<IpmIteration>,
    pub start: Instant,
    pub iter: usize,
    acceptable_count: usize,
    best: Option<Best>,
    /// Log details of the step that produced the current iterate.
    pub last_step: IpmIteration,
    /// The checked infeasibility certificate, once the restoration phase found one.
    pub infeasibility: Option<IpmInfeasibility>,
}

/// `‖v‖∞`.
pub(super) fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// `‖v‖₁`.
pub(super) fn asum(v: &[f64]) -> f64 {
    v.iter().map(|x| x.abs()).sum()
}

impl<'a, P, B> Run<'a, P, B>
where
    P: Nlp + ?Sized,
    B: KktBackend<P>,
{
    /// Long: checks the declarations, then fills the run state's fields in dependency order.
    fn new(
        nlp: &'a mut P,
        backend: &'a mut B,
        s: &'a IpmSettings,
        out: Option<&'a mut Box<dyn Write + Send>>,
        x0: &[f64],
    ) -> Result<Self, IpmError> {
        let n = nlp.num_variables();
        let m = nlp.num_constraints();
        if x0.len() != n {
            return Err(IpmError::Start(format!("x0 has {} entries, expected {n}", x0.len())));
        }
        if let Some(i) = first_non_finite(x0) {
            return Err(NlpError::InitialPoint(i).into());
        }
        let jp = nlp.jacobian_pattern();
        jp.check("Jacobian", m, n)?;
        let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
        nlp.variable_bounds(&mut lo, &mut hi);
        let (mut gl, mut gu) = (vec![0.0; m], vec![0.0; m]);
        nlp.constraint_bounds(&mut gl, &mut gu);
        for (i, (&l, &u)) in lo.iter().zip(&hi).enumerate() {
            if l.is_nan() || u.is_nan() || l > u {
                return Err(
                    NlpError::Bounds { what: "variable", index: i, lower: l, upper: u }.into()
                );
            }
        }
        for (i, (&l, &u)) in gl.iter().zip(&gu).enumerate() {
            if l != u || !l.is_finite() {
                return Err(IpmError::Inequality { row: i, lower: l, upper: u });
            }
        }
        let has_lo: Vec<bool> = lo.iter().map(|&v| v > -INF_BOUND).collect();
        let has_hi: Vec<bool> = hi.iter().map(|&v| v < INF_BOUND).collect();
        let relax = s.bound_relax_factor;
        for i in 0..n {
            if has_lo[i] {
                lo[i] -= relax * lo[i].abs().max(1.0);
            }
            if has_hi[i] {
                hi[i] += relax * hi[i].abs().max(1.0);
            }
        }
        let bounds = Bounds { lo, hi, has_lo, has_hi };
        let x = push_inside(&bounds, x0, s.bound_push, s.bound_frac);
        let mut run = Self {
            nlp,
            backend,
            s,
            out,
            n,
            m,
            jrows: jp.rows,
            jcols: jp.cols,
            bounds,
            g_target: gl,
            sf: 1.0,
            sc: vec![1.0; m],
            x,
            f: 0.0,
            c: vec![0.0; m],
            grad: vec![0.0; n],
            jac: Vec::new(),
            lam: vec![0.0; m],
            zl: vec![0.0; n],
            zu: vec![0.0; n],
            mu: s.mu_init,
            tau: s.tau_min.max(1.0 - s.mu_init),
            filter: Filter::default(),
            delta_w_last: 0.0,
            monotone_fallback: false,
            e0_history: Vec::new(),
            timing: IpmTiming::default(),
            counts: IpmCounts::default(),
            stats: Vec::new(),
            start: Instant::now(),
            iter: 0,
            acceptable_count: 0,
            best: None,
            last_step: IpmIteration {
                iter: 0,
                objective: 0.0,
                inf_pr: 0.0,
                inf_du: 0.0,
                mu: s.mu_init,
                step_norm: 0.0,
                regularization: 0.0,
                alpha_dual: 0.0,
                alpha_primal: 0.0,
                trials: 0,
                restoration: false,
                soc: false,
                curvature: 1.0,
                time: 0.0,
            },
            infeasibility: None,
        };
        run.jac = vec![0.0; run.jrows.len()];
        run.start_point()?;
        Ok(run)
    }

    /// Evaluates the start, sets the scaling, the bound multipliers, the least-squares
    /// multipliers and the filter.
    fn start_point(&mut self) -> Result<(), IpmError> {
        let x = self.x.clone();
        let f = self.nlp.objective(&x).map_err(|e| IpmError::Start(e.to_string()))?;
        let mut c = vec![0.0; self.m];
        self.nlp.constraints(&x, &mut c).map_err(|e| IpmError::Start(e.to_string()))?;
        self.nlp.gradient(&x, &mut self.grad).map_err(|e| IpmError::Start(e.to_string()))?;
        self.nlp.jacobian_values(&x, &mut self.jac).map_err(|e| IpmError::Start(e.to_string()))?;
        self.counts.functions += 1;
        self.counts.derivatives += 1;
        if !f.is_finite()
            || first_non_finite(&c).is_some()
            || first_non_finite(&self.grad).is_some()
            || first_non_finite(&self.jac).is_some()
        {
            return Err(IpmError::Start("non-finite value at the starting point".into()));
        }
        if self.s.scaling {
            let gmax = amax(&self.grad);
            self.sf = scale_factor(gmax, self.s.scaling_max_gradient, self.s.scaling_min_factor);
            let mut rmax = vec![0.0f64; self.m];
            for (e, &r) in self.jrows.iter().enumerate() {
                rmax[r] = rmax[r].max(self.jac[e].abs());
            }
            for (sc, r) in self.sc.iter_mut().zip(&rmax) {
                *sc = scale_factor(*r, self.s.scaling_max_gradient, self.s.scaling_min_factor);
            }
        }
        self.f = self.sf * f;
        for i in 0..self.m {
            self.c[i] = self.sc[i] * (c[i] - self.g_target[i]);
        }
        self.scale_derivatives();
        for i in 0..self.n {
            self.zl[i] = if self.bounds.has_lo[i] { self.s.bound_mult_init } else { 0.0 };
            self.zu[i] = if self.bounds.has_hi[i] { self.s.bound_mult_init } else { 0.0 };
        }
        self.lam = match self.least_squares_multipliers() {
            Ok(l) if amax(&l) <= self.s.lambda_init_max => l,
            _ => vec![0.0; self.m],
        };
        self.filter = Filter::new(&self.s.line_search, asum(&self.c));
        Ok(())
    }

    /// Replaces the start's multipliers by `d` (scaled like the problem): `λ̃ = λ s_f / s_c`;
    /// a bound multiplier is the warm one's side (`−z` at the lower bound, `z` at the upper),
    /// at least `μ / slack`, so that every complementarity product starts at `μ` or above.
    fn warm_duals(&mut self, d: &WarmDuals) -> Result<(), IpmError> {
        if d.lambda.len() != self.m || d.z.len() != self.n {
            return Err(IpmError::Start(format!(
                "warm multipliers have {} constraint and {} bound entries, expected {} and {}",
                d.lambda.len(),
                d.z.len(),
                self.m,
                self.n
            )));
        }
        if first_non_finite(&d.lambda).is_some() || first_non_finite(&d.z).is_some() {
            return Err(IpmError::Start("non-finite warm multipliers".into()));
        }
        for i in 0..self.m {
            self.lam[i] = d.lambda[i] * self.sf / self.sc[i];
        }
        let mu = self.mu;
        for i in 0..self.n {
            let z = d.z[i] * self.sf;
            if self.bounds.has_lo[i] {
                let slack = (self.x[i] - self.bounds.lo[i]).max(f64::MIN_POSITIVE);
                self.zl[i] = (-z).max(mu / slack);
            }
            if self.bounds.has_hi[i] {
                let slack = (self.bounds.hi[i] - self.x[i]).max(f64::MIN_POSITIVE);
                self.zu[i] = z.max(mu / slack);
            }
        }
        Ok(())
    }

    /// Scales `grad` and `jac` (just evaluated, unscaled) in place.
    fn scale_derivatives(&mut self) {
        for g in &mut self.grad {
            *g *= self.sf;
        }
        for (e, &r) in self.jrows.iter().enumerate() {
            self.jac[e] *= self.sc[r];
        }
    }

    /// `J̃ᵀ v`.
    pub fn jt_mul(&self, v: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        for (e, (&r, &c)) in self.jrows.iter().zip(&self.jcols).enumerate() {
            out[c] += self.jac[e] * v[r];
        }
        out
    }

    /// The variables that appear (structurally) in at least one of the rows marked in `rows`.
    pub fn columns_of_rows(&self, rows: &[bool]) -> Vec<bool> {
        let mut out = vec![false; self.n];
        for (&r, &c) in self.jrows.iter().zip(&self.jcols) {
            if rows[r] {
                out[c] = true;
            }
        }
        out
    }

    /// Multipliers for the problem's unscaled constraints, scaled objective (for the Hessian).
    pub fn hessian_multipliers(&self, lam: &[f64]) -> Vec<f64> {
        lam.iter().zip(&self.sc).map(|(l, s)| l * s).collect()
    }

    pub fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Least-squares multipliers `argmin ‖∇f − z_l + z_u + Jᵀλ‖` (in the backend's metric).
    fn least_squares_multipliers(&mut self) -> Result<Vec<f64>, StepError> {
        let t = Instant::now();
        let hm = vec![0.0; self.m];
        let point = KktPoint {
            x: &self.x,
            jacobian: &self.jac,
            obj_factor: 0.0,
            lambda: &hm,
            hessian: false,
        };
        self.backend.update(self.nlp, &point)?;
        self.timing.kkt_update += t.elapsed().as_secs_f64();
        let ones = vec![1.0; self.n];
        let t = Instant::now();
        let inertia = self.backend.factor(&KktDiagonal {
            sigma: &ones,
            delta_w: 0.0,
            rows: None,
            curvature: 1.0,
        })?;
        self.counts.factorizations += 1;
        self.timing.factorization += t.elapsed().as_secs_f64();
        if inertia != Inertia::Correct {
            return Err(StepError::Failed("least-squares system has the wrong inertia".into()));
        }
        let rx: Vec<f64> = (0..self.n).map(|i| self.grad[i] - self.zl[i] + self.zu[i]).collect();
        let rc = vec![0.0; self.m];
        let (_, lam) = self.solve_kkt(&rx, &rc)?;
        Ok(lam)
    }

    /// One back-substitution.
    pub fn solve_kkt(&mut self, rx: &[f64], rc: &[f64]) -> Result<(Vec<f64>, Vec<f64>), StepError> {
        let t = Instant::now();
        let mut dx = vec![0.0; self.n];
        let mut dl = vec![0.0; self.m];
        self.backend.solve(self.nlp, rx, rc, &mut dx, &mut dl)?;
        self.counts.solves += 1;
        let el = t.elapsed().as_secs_f64();
        self.timing.solve += el;
        if first_non_finite(&dx).is_some() || first_non_finite(&dl).is_some() {
            return Err(StepError::Failed("non-finite KKT solution".into()));
        }
        Ok((dx, dl))
    }

    /// Factors with inertia correction: first the exact Hessian, then (with
    /// `curvature_fallback`) blends toward the backend's convex model (`β` = 1/4, then 0), then
    /// IPOPT's `δ_w` schedule. Returns the factorization's `δ_w`, `β` and duration.
    pub fn factor_corrected(
        &mut self,
        sigma: &[f64],
        rows: Option<&[f64]>,
    ) -> Result<Factorization, StepError> {
        let t = Instant::now();
        let rg = &self.s.regularization;
        let fallback = self.s.curvature_fallback && self.backend.has_convex_model();
        let betas: &[f64] = if fallback { &[1.0, 0.25, 0.0] } else { &[1.0] };
        let mut bi = 0;
        let mut delta = 0.0;
        let mut rows_dc: Option<Vec<f64>> = None;
        loop {
            let beta = betas[bi];
            let r = rows_dc.as_deref().or(rows);
            let inertia = self.backend.factor(&KktDiagonal {
                sigma,
                delta_w: delta,
                rows: r,
                curvature: beta,
            })?;
            self.counts.factorizations += 1;
            let detail = match inertia {
                Inertia::Correct => break,
                Inertia::Singular if rows_dc.is_none() => {
                    // δ_c = 1e-8 μ^(1/4) on the relaxable rows, δ_w unchanged.
                    let dc = 1e-8 * self.mu.powf(0.25);
                    let relax = self.backend.relaxable_rows();
                    if !relax.iter().any(|&b| b) {
                        return Err(StepError::Failed(
                            "the constraint Jacobian is rank deficient".into(),
                        ));
                    }
                    let mut d = rows.map_or_else(|| vec![0.0; self.m], |r| r.to_vec());
                    for (di, &ok) in d.iter_mut().zip(&relax) {
                        if ok {
                            *di += dc;
                        }
                    }
                    rows_dc = Some(d);
                    continue;
                }
                Inertia::Singular => "singular with delta_c".to_string(),
                Inertia::Wrong { detail } => detail,
            };
            if self.s.print_level >= 2 {
                let line =
                    format!("      inertia wrong at beta {beta}, delta_w {delta:.1e}: {detail}");
                self.log(&line);
            }
            if delta == 0.0 && bi + 1 < betas.len() {
                bi += 1;
                continue;
            }
            delta = if delta == 0.0 {
                if self.delta_w_last == 0.0 {
                    rg.delta_w_first
                } else {
                    (rg.kappa_w_minus * self.delta_w_last).max(rg.delta_w_min)
                }
            } else if self.delta_w_last == 0.0 {
                delta * rg.kappa_w_plus_first
            } else {
                delta * rg.kappa_w_plus
            };
            if delta > rg.delta_w_max {
                return Err(StepError::Failed(format!("inertia correction failed ({detail})")));
            }
        }
        if delta > 0.0 {
            self.delta_w_last = delta;
        }
        let seconds = t.elapsed().as_secs_f64();
        self.timing.factorization += seconds;
        Ok(Factorization { delta, beta: betas[bi], seconds })
    }

    /// Evaluates the scaled objective and constraints at a trial point (`None` on failure).
    pub fn eval_fc(&mut self, x: &[f64]) -> Option<(f64, Vec<f64>)> {
        let t = Instant::now();
        self.counts.functions += 1;
        let f = self.nlp.objective(x).ok()?;
        let mut c = vec![0.0; self.m];
        let ok = self.nlp.constraints(x, &mut c).is_ok();
        self.timing.evaluation += t.elapsed().as_secs_f64();
        if !ok || !f.is_finite() || first_non_finite(&c).is_some() {
            return None;
        }
        for i in 0..self.m {
            c[i] = self.sc[i] * (c[i] - self.g_target[i]);
        }
        Some((self.sf * f, c))
    }

    /// Evaluates the derivatives at the current iterate (after a trial point was accepted).
    pub fn eval_derivatives(&mut self) -> Result<(), StepError> {
        let t = Instant::now();
        self.counts.derivatives += 1;
        let x = self.x.clone();
        self.nlp.gradient(&x, &mut self.grad).map_err(|e| StepError::Failed(e.to_string()))?;
        self.nlp
            .jacobian_values(&x, &mut self.jac)
            .map_err(|e| StepError::Failed(e.to_string()))?;
        self.timing.evaluation += t.elapsed().as_secs_f64();
        if first_non_finite(&self.grad).is_some() || first_non_finite(&self.jac).is_some() {
            return Err(StepError::Failed("non-finite derivative at an accepted point".into()));
        }
        self.scale_derivatives();
        Ok(())
    }

    /// KKT measures of the current iterate for barrier parameter `mu`.
    pub fn measures(&self, mu: f64) -> Measures {
        let (sl, su) = self.bounds.slacks(&self.x);
        let jtl = self.jt_mul(&self.lam);
        let mut inf_du = 0.0f64;
        for i in 0..self.n {
            inf_du = inf_du.max((self.grad[i] + jtl[i] - self.zl[i] + self.zu[i]).abs());
        }
        let inf_pr = amax(&self.c);
        let (mut compl_mu, mut compl0) = (0.0f64, 0.0f64);
        for i in 0..self.n {
            if self.bounds.has_lo[i] {
                compl_mu = compl_mu.max((sl[i] * self.zl[i] - mu).abs());
                compl0 = compl0.max(sl[i] * self.zl[i]);
            }
            if self.bounds.has_hi[i] {
                compl_mu = compl_mu.max((su[i] * self.zu[i] - mu).abs());
                compl0 = compl0.max(su[i] * self.zu[i]);
            }
        }
        let nb = self.bounds.count();
        let zsum = asum(&self.zl) + asum(&self.zu);
        let smax = 100.0f64;
        let s_d = (smax.max((asum(&self.lam) + zsum) / (self.m + nb).max(1) as f64)) / smax;
        let s_c = (smax.max(zsum / nb.max(1) as f64)) / smax;
        let mut pr_unscaled = 0.0f64;
        for i in 0..self.m {
            pr_unscaled = pr_unscaled.max(self.c[i].abs() / self.sc[i]);
        }
        Measures {
            inf_pr,
            inf_du,
            compl0,
            e0: (inf_du / s_d).max(inf_pr).max(compl0 / s_c),
            e_mu: (inf_du / s_d).max(inf_pr).max(compl_mu / s_c),
            inf_pr_unscaled: pr_unscaled,
            inf_du_unscaled: inf_du / self.sf,
            compl_unscaled: compl0 / self.sf,
        }
    }

    /// Logs one line-search trial (print level 2).
    pub fn log_trial(&mut self, alpha: f64, theta: f64, phi: f64, accepted: Option<Acceptance>) {
        if self.s.print_level >= 2 {
            let line = format!(
                "        trial alpha {alpha:.3e}: theta {theta:.3e} phi {phi:.6e} {accepted:?}"
            );
            self.log(&line);
        }
    }

    /// Writes a line to the log.
    pub fn log(&mut self, line: &str) {
        if let Some(out) = self.out.as_mut() {
            let _ = writeln!(out, "{line}");
        }
    }

    fn log_header(&mut self) {
        if self.s.print_level == 0 {
            return;
        }
        let head = format!(
            "interior point ({} KKT backend): {} variables, {} equality constraints, {} bounds",
            self.backend.name(),
            self.n,
            self.m,
            self.bounds.count()
        );
        self.log(&head);
        self.log(
            "iter    objective    inf_pr   inf_du  lg(mu)   ||d||  lg(rg) beta alpha_du alpha_pr ls    time",
        );
    }

    /// Records the current iterate (statistics, log, best iterate).
    pub fn record(&mut self, meas: &Measures) {
        let mut row = self.last_step;
        row.iter = self.iter;
        row.objective = self.f / self.sf;
        row.inf_pr = meas.inf_pr;
        row.inf_du = meas.inf_du;
        row.mu = self.mu;
        row.time = self.elapsed();
        self.stats.push(row);
        if self.s.print_level > 0 {
            let lg = |v: f64| if v > 0.0 { format!("{:6.2}", v.log10()) } else { "     -".into() };
            let tag = if row.restoration {
                "r"
            } else if row.soc {
                "s"
            } else {
                " "
            };
            let line = format!(
                "{:4}{} {:13.7e} {:8.2e} {:8.2e} {} {:8.2e} {} {:4.2} {:8.2e} {:8.2e} {:2} {:7.2}",
                row.iter,
                tag,
                row.objective,
                row.inf_pr,
                row.inf_du,
                lg(row.mu),
                row.step_norm,
                lg(row.regularization),
                row.curvature,
                row.alpha_dual,
                row.alpha_primal,
                row.trials,
                row.time
            );
            self.log(&line);
        }
        let score = (meas.inf_pr_unscaled > 1e-6 && meas.inf_pr > self.s.acceptable_tol, meas.e0);
        let better = match &self.best {
            None => true,
            Some(b) => {
                if score.0 == b.score.0 {
                    if score.0 {
                        meas.inf_pr < b.meas.inf_pr
                    } else {
                        score.1 < b.score.1
                    }
                } else {
                    !score.0
                }
            }
        };
        if better {
            self.best = Some(Best {
                x: self.x.clone(),
                lam: self.lam.clone(),
                zl: self.zl.clone(),
                zu: self.zu.clone(),
                f: self.f,
                meas: *meas,
                score,
            });
        }
    }

    fn converged(&self, meas: &Measures) -> bool {
        meas.e0 <= self.s.tol
            && meas.inf_pr_unscaled <= self.s.constr_viol_tol
            && meas.inf_du_unscaled <= self.s.dual_inf_tol
            && meas.compl_unscaled <= self.s.compl_inf_tol
    }

    /// The iteration.
    fn run(&mut self) -> IpmResult {
        self.log_header();
        if self.s.max_time.is_finite() {
            let deadline = self.start + std::time::Duration::from_secs_f64(self.s.max_time);
            self.backend.set_deadline(Some(deadline));
        }
        loop {
            let meas = self.measures(self.mu);
            self.record(&meas);
            if self.converged(&meas) {
                return self.finish(IpmStatus::Solved, "converged to tolerance".into(), true);
            }
            if meas.e0 <= self.s.acceptable_tol {
                self.acceptable_count += 1;
                if self.acceptable_count >= self.s.acceptable_iter {
                    let msg = format!(
                        "KKT error below acceptable_tol for {} iterates",
                        self.acceptable_count
                    );
                    return self.finish(IpmStatus::Acceptable, msg, true);
                }
            } else {
                self.acceptable_count = 0;
            }
            if self.iter >= self.s.max_iter {
                let msg = format!("iteration limit {} reached", self.s.max_iter);
                return self.finish(IpmStatus::MaxIterations, msg, false);
            }
            if self.elapsed() >= self.s.max_time {
                return self.time_limit("before iteration");
            }
            match self.iteration(&meas) {
                Ok(Search::Accepted) => {}
                Ok(Search::TimeLimit) => return self.time_limit("in the line search"),
                Ok(Search::Failed) => {
                    let start = self.elapsed();
                    match self.restore() {
                        Ok(super::restoration::Restored::Returned) => {}
                        Ok(super::restoration::Restored::Infeasible(msg, certificate)) => {
                            self.infeasibility = Some(certificate);
                            return self.finish(IpmStatus::LocallyInfeasible, msg, true);
                        }
                        Ok(super::restoration::Restored::TimeLimit) => {
                            let msg = format!("in the restoration phase (started at {start:.2} s)");
                            return self.time_limit(&msg);
                        }
                        Ok(super::restoration::Restored::Failed(msg)) => {
                            return self.finish(IpmStatus::RestorationFailed, msg, false)
                        }
                        Err(StepError::TimeLimit) => {
                            return self.time_limit("in the restoration phase's linear algebra")
                        }
                        Err(StepError::Failed(msg)) => {
                            return self.finish(IpmStatus::NumericalError, msg, false)
                        }
                    }
                }
                Err(StepError::TimeLimit) => return self.time_limit("in the linear algebra"),
                Err(StepError::Failed(msg)) => {
                    return self.finish(IpmStatus::NumericalError, msg, false)
                }
            }
            self.iter += 1;
        }
    }

    fn time_limit(&mut self, when: &str) -> IpmResult {
        let msg = format!(
            "wall-time limit {:.3} s reached {when} after {} iterations (mu {:.1e})",
            self.s.max_time, self.iter, self.mu
        );
        self.finish(IpmStatus::TimeLimit, msg, false)
    }

    /// Barrier update, then one Newton step with line search.
    fn iteration(&mut self, meas: &Measures) -> Result<Search, StepError> {
        self.update_barrier(meas)?;
        let t_update = Instant::now();
        let hm = self.hessian_multipliers(&self.lam);
        let point = KktPoint {
            x: &self.x,
            jacobian: &self.jac,
            obj_factor: self.sf,
            lambda: &hm,
            hessian: true,
        };
        self.backend.update(self.nlp, &point)?;
        self.timing.kkt_update += t_update.elapsed().as_secs_f64();
        let (sl, su) = self.bounds.slacks(&self.x);
        let sigma: Vec<f64> =
            (0..self.n).map(|i| self.zl[i] / sl[i] + self.zu[i] / su[i]).collect();
        let fac = self.factor_corrected(&sigma, None)?;
        let t_solve = Instant::now();
        if self.s.mu_strategy == MuStrategy::Adaptive && !self.monotone_fallback {
            self.probe_mu(&sl, &su)?;
        }
        let dir = self.newton_direction(self.mu, &sl, &su)?;
        self.note_linear_solve(fac.seconds + t_solve.elapsed().as_secs_f64());
        self.last_step.regularization = fac.delta;
        self.last_step.curvature = fac.beta;
        self.line_search(&dir, &sl, &su)
    }

    /// Records the duration of one linear solve (factorizations + first back-substitution).
    pub fn note_linear_solve(&mut self, seconds: f64) {
        self.timing.longest_linear_solve = self.timing.longest_linear_solve.max(seconds);
    }

    /// The right-hand side `r_x = ∇f + Jᵀλ − μ/s_l + μ/s_u` of barrier parameter `mu`.
    fn barrier_rhs(&self, mu: f64, sl: &[f64], su: &[f64]) -> Vec<f64> {
        let jtl = self.jt_mul(&self.lam);
        (0..self.n)
            .map(|i| {
                let mut r = self.grad[i] + jtl[i];
                if self.bounds.has_lo[i] {
                    r -= mu / sl[i];
                }
                if self.bounds.has_hi[i] {
                    r += mu / su[i];
                }
                r
            })
            .collect()
    }

    /// The bound-multiplier steps for primal step `dx` at barrier parameter `mu`.
    fn bound_steps(&self, mu: f64, sl: &[f64], su: &[f64], dx: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut dzl = vec![0.0; self.n];
        let mut dzu = vec![0.0; self.n];
        for i in 0..self.n {
            if self.bounds.has_lo[i] {
                dzl[i] = mu / sl[i] - self.zl[i] - self.zl[i] / sl[i] * dx[i];
            }
            if self.bounds.has_hi[i] {
                dzu[i] = mu / su[i] - self.zu[i] + self.zu[i] / su[i] * dx[i];
            }
        }
        (dzl, dzu)
    }

    /// The Newton direction of the barrier problem with parameter `mu` (last factorization).
    fn newton_direction(
        &mut self,
        mu: f64,
        sl: &[f64],
        su: &[f64],
    ) -> Result<Direction, StepError> {
        let rx = self.barrier_rhs(mu, sl, su);
        let rc = self.c.clone();
        let (dx, dlam) = self.solve_kkt(&rx, &rc)?;
        let (dzl, dzu) = self.bound_steps(mu, sl, su, &dx);
        Ok(Direction { dx, dlam, dzl, dzu })
    }

    /// Monotone: decrease μ while the barrier problem is solved. Adaptive: Mehrotra's probing
    /// rule (needs a factorization at the current point: done here for the affine step).
    fn update_barrier(&mut self, meas: &Measures) -> Result<(), StepError> {
        let floor = self.s.mu_floor(self.sf);
        let monotone = self.s.mu_strategy == MuStrategy::Monotone || self.monotone_fallback;
        if monotone {
            let mut e_mu = meas.e_mu;
            let mut changed = false;
            while e_mu <= self.s.kappa_eps * self.mu && self.mu > floor {
                self.mu = monotone_next(self.s, self.mu, self.sf);
                changed = true;
                e_mu = self.measures(self.mu).e_mu;
            }
            if changed {
                self.tau = self.s.tau_min.max(1.0 - self.mu);
                self.filter.reset();
                if self.monotone_fallback {
                    // Barrier problem solved: back to the adaptive rule.
                    self.monotone_fallback = false;
                    self.e0_history.clear();
                }
            }
        }
        if self.s.mu_strategy == MuStrategy::Adaptive && !self.monotone_fallback {
            self.adaptive_mu(meas)?;
        }
        Ok(())
    }

    /// Mehrotra's probing rule with the progress safeguard (see [`crate::ipm`]).
    fn adaptive_mu(&mut self, meas: &Measures) -> Result<(), StepError> {
        // Progress test: the KKT error must fall below 0.9999 of the largest of the last 4.
        let reference = self.e0_history.iter().fold(0.0f64, |a, &b| a.max(b));
        if self.e0_history.len() >= 4 && meas.e0 > 0.9999 * reference {
            self.monotone_fallback = true;
            let nb = self.bounds.count().max(1) as f64;
            let (sl, su) = self.bounds.slacks(&self.x);
            let avg = self.complementarity_sum(&sl, &su) / nb;
            self.mu = (0.8 * avg).max(self.s.mu_floor(self.sf));
            self.tau = self.s.tau_min.max(1.0 - self.mu);
            self.filter.reset();
            self.e0_history.clear();
            return Ok(());
        }
        self.e0_history.push(meas.e0);
        if self.e0_history.len() > 4 {
            self.e0_history.remove(0);
        }
        // The probing step itself needs the factorization: `probe_mu` sets μ in `iteration`.
        Ok(())
    }

    /// Mehrotra's probing rule: the affine-scaling step (μ = 0) with the current
    /// factorization gives `μ_aff`; `μ = (μ_aff / μ_avg)³ μ_avg`, at least the floor.
    fn probe_mu(&mut self, sl: &[f64], su: &[f64]) -> Result<(), StepError> {
        let nb = self.bounds.count();
        if nb == 0 {
            self.mu = self.s.mu_floor(self.sf);
            return Ok(());
        }
        let aff = self.newton_direction(0.0, sl, su)?;
        let ap = self.bounds.max_step(sl, su, &aff.dx, 1.0);
        let ad = max_step_positive(&self.zl, &aff.dzl, &self.bounds.has_lo, 1.0)
            .min(max_step_positive(&self.zu, &aff.dzu, &self.bounds.has_hi, 1.0));
        let avg = self.complementarity_sum(sl, su) / nb as f64;
        let mut aff_sum = 0.0;
        for i in 0..self.n {
            if self.bounds.has_lo[i] {
                aff_sum += (sl[i] + ap * aff.dx[i]) * (self.zl[i] + ad * aff.dzl[i]);
            }
            if self.bounds.has_hi[i] {
                aff_sum += (su[i] - ap * aff.dx[i]) * (self.zu[i] + ad * aff.dzu[i]);
            }
        }
        let mu_aff = (aff_sum / nb as f64).max(0.0);
        let sigma = (mu_aff / avg).powi(3).min(1.0);
        let mu = (sigma * avg).max(self.s.mu_floor(self.sf));
        if mu != self.mu {
            self.mu = mu;
            self.tau = self.s.tau_min.max(1.0 - mu);
            self.filter.reset();
        }
        Ok(())
    }

    /// `Σ s z` over the finite bounds.
    fn complementarity_sum(&self, sl: &[f64], su: &[f64]) -> f64 {
        let mut s = 0.0;
        for i in 0..self.n {
            if self.bounds.has_lo[i] {
                s += sl[i] * self.zl[i];
            }
            if self.bounds.has_hi[i] {
                s += su[i] * self.zu[i];
            }
        }
        s
    }

    /// The line search along `dir` (filter, second-order corrections).
    fn line_search(
        &mut self,
        dir: &Direction,
        sl: &[f64],
        su: &[f64],
    ) -> Result<Search, StepError> {
        let ls = self.s.line_search.clone();
        let tau = self.tau;
        let alpha_max = self.bounds.max_step(sl, su, &dir.dx, tau);
        let zmask_l = self.bounds.has_lo.clone();
        let zmask_u = self.bounds.has_hi.clone();
        let alpha_z = max_step_positive(&self.zl, &dir.dzl, &zmask_l, tau)
            .min(max_step_positive(&self.zu, &dir.dzu, &zmask_u, tau));
        let rx = self.barrier_rhs(self.mu, sl, su);
        let jtl = self.jt_mul(&self.lam);
        // ∇φ_μ = r_x − Jᵀλ.
        let slope: f64 = (0..self.n).map(|i| (rx[i] - jtl[i]) * dir.dx[i]).sum();
        let cur = LineSearchPoint {
            theta: asum(&self.c),
            phi: self.f + self.bounds.barrier(self.mu, sl, su),
            slope,
        };
        let alpha_min = self.filter.min_step(&ls, &cur);
        let tiny =
            (0..self.n).map(|i| dir.dx[i].abs() / (1.0 + self.x[i].abs())).fold(0.0f64, f64::max)
                < 10.0 * f64::EPSILON;
        if self.s.print_level >= 2 {
            let line = format!(
                "      line search: alpha_max {alpha_max:.3e} alpha_z {alpha_z:.3e} alpha_min \
                 {alpha_min:.3e} theta {:.3e} phi {:.6e} slope {:.3e} |dx| {:.3e} at {}",
                cur.theta,
                cur.phi,
                cur.slope,
                amax(&dir.dx),
                (0..self.n)
                    .max_by(|&a, &b| dir.dx[a].abs().total_cmp(&dir.dx[b].abs()))
                    .unwrap_or(0)
            );
            self.log(&line);
        }
        let mut alpha = alpha_max;
        let mut trials = 0u32;
        loop {
            if alpha < alpha_min && !tiny {
                self.last_step.trials = trials;
                return Ok(Search::Failed);
            }
            if self.elapsed() >= self.s.max_time {
                return Ok(Search::TimeLimit);
            }
            trials += 1;
            let xt: Vec<f64> = (0..self.n).map(|i| self.x[i] + alpha * dir.dx[i]).collect();
            if let Some((ft, ct)) = self.eval_fc(&xt) {
                let (slt, sut) = self.bounds.slacks(&xt);
                let theta_t = asum(&ct);
                let phi_t = ft + self.bounds.barrier(self.mu, &slt, &sut);
                let accepted = if tiny {
                    Some(Acceptance::Decrease)
                } else {
                    self.filter.accepts_trial(&ls, &cur, alpha, alpha, theta_t, phi_t)
                };
                self.log_trial(alpha, theta_t, phi_t, accepted);
                if let Some(acc) = accepted {
                    self.accept(&cur, acc, xt, ft, ct, dir, alpha, alpha_z, trials, false)?;
                    return Ok(Search::Accepted);
                }
                if trials == 1 && theta_t >= cur.theta && ls.max_soc > 0 {
                    if let Some(found) = self.second_order_correction(&cur, alpha, &ct, sl, su)? {
                        let (xs, fs, cs, sdir, alpha_s, alpha_zs, acc) = found;
                        self.accept(&cur, acc, xs, fs, cs, &sdir, alpha_s, alpha_zs, trials, true)?;
                        return Ok(Search::Accepted);
                    }
                }
            }
            alpha *= ls.alpha_red;
        }
    }

    /// Up to `max_soc` second-order corrections after the rejected first trial with values `ct`.
    #[allow(clippy::type_complexity)]
    fn second_order_correction(
        &mut self,
        cur: &LineSearchPoint,
        alpha0: f64,
        ct: &[f64],
        sl: &[f64],
        su: &[f64],
    ) -> Result<Option<(Vec<f64>, f64, Vec<f64>, Direction, f64, f64, Acceptance)>, StepError> {
        let ls = self.s.line_search.clone();
        let rx = self.barrier_rhs(self.mu, sl, su);
        let mut c_soc: Vec<f64> = (0..self.m).map(|i| alpha0 * self.c[i] + ct[i]).collect();
        let mut theta_old = cur.theta;
        let mut alpha_prev = alpha0;
        for _ in 0..ls.max_soc {
            let (dx, dlam) = self.solve_kkt(&rx, &c_soc)?;
            let (dzl, dzu) = self.bound_steps(self.mu, sl, su, &dx);
            let alpha_s = self.bounds.max_step(sl, su, &dx, self.tau);
            let xs: Vec<f64> = (0..self.n).map(|i| self.x[i] + alpha_s * dx[i]).collect();
            let Some((fs, cs)) = self.eval_fc(&xs) else {
                return Ok(None);
            };
            let (sls, sus) = self.bounds.slacks(&xs);
            let theta_s = asum(&cs);
            let phi_s = fs + self.bounds.barrier(self.mu, &sls, &sus);
            if let Some(acc) = self.filter.accepts_trial(&ls, cur, alpha0, alpha0, theta_s, phi_s) {
                let alpha_z = max_step_positive(&self.zl, &dzl, &self.bounds.has_lo, self.tau)
                    .min(max_step_positive(&self.zu, &dzu, &self.bounds.has_hi, self.tau));
                let dir = Direction { dx, dlam, dzl, dzu };
                return Ok(Some((xs, fs, cs, dir, alpha_s, alpha_z, acc)));
            }
            if theta_s > ls.kappa_soc * theta_old {
                return Ok(None);
            }
            theta_old = theta_s;
            for i in 0..self.m {
                c_soc[i] = alpha_s * c_soc[i] + cs[i];
            }
            alpha_prev = alpha_s;
        }
        let _ = alpha_prev;
        Ok(None)
    }

    /// Makes the trial point the iterate.
    #[allow(clippy::too_many_arguments)]
    fn accept(
        &mut self,
        cur: &LineSearchPoint,
        acc: Acceptance,
        xt: Vec<f64>,
        ft: f64,
        ct: Vec<f64>,
        dir: &Direction,
        alpha: f64,
        alpha_z: f64,
        trials: u32,
        soc: bool,
    ) -> Result<(), StepError> {
        if acc != Acceptance::Armijo {
            self.filter.augment(&self.s.line_search, cur.theta, cur.phi);
        }
        self.x = xt;
        self.f = ft;
        self.c = ct;
        for i in 0..self.m {
            self.lam[i] += alpha * dir.dlam[i];
        }
        for i in 0..self.n {
            self.zl[i] += alpha_z * dir.dzl[i];
            self.zu[i] += alpha_z * dir.dzu[i];
        }
        self.safeguard_bound_multipliers();
        self.last_step.step_norm = amax(&dir.dx);
        self.last_step.alpha_primal = alpha;
        self.last_step.alpha_dual = alpha_z;
        self.last_step.trials = trials;
        self.last_step.soc = soc;
        self.last_step.restoration = false;
        self.eval_derivatives()
    }

    /// Keeps `z` within `[μ / (κ_Σ s), κ_Σ μ / s]` (IPOPT).
    pub fn safeguard_bound_multipliers(&mut self) {
        let (sl, su) = self.bounds.slacks(&self.x);
        let k = self.s.kappa_sigma;
        for i in 0..self.n {
            if self.bounds.has_lo[i] {
                self.zl[i] = self.zl[i].min(k * self.mu / sl[i]).max(self.mu / (k * sl[i]));
            }
            if self.bounds.has_hi[i] {
                self.zu[i] = self.zu[i].min(k * self.mu / su[i]).max(self.mu / (k * su[i]));
            }
        }
    }

    /// Recomputes the least-squares multipliers (after the restoration phase).
    pub fn reset_multipliers(&mut self) {
        self.lam = match self.least_squares_multipliers() {
            Ok(l) if amax(&l) <= self.s.lambda_init_max => l,
            _ => vec![0.0; self.m],
        };
    }

    /// The result with the last iterate (`last`) or the best one.
    fn finish(&mut self, status: IpmStatus, message: String, last: bool) -> IpmResult {
        self.timing.total = self.elapsed();
        let (x, lam, zl, zu, f, meas) = match (&self.best, last) {
            (Some(b), false) => {
                (b.x.clone(), b.lam.clone(), b.zl.clone(), b.zu.clone(), b.f, b.meas)
            }
            _ => (
                self.x.clone(),
                self.lam.clone(),
                self.zl.clone(),
                self.zu.clone(),
                self.f,
                self.measures(0.0),
            ),
        };
        if self.s.print_level > 0 {
            let line = format!(
                "interior point: {} after {} iterations ({:.2} s): {message}",
                status.name(),
                self.iter,
                self.timing.total
            );
            self.log(&line);
        }
        let lambda = lam.iter().zip(&self.sc).map(|(l, s)| l * s / self.sf).collect();
        let z = zu.iter().zip(&zl).map(|(u, l)| (u - l) / self.sf).collect();
        IpmResult {
            status,
            message,
            x,
            lambda,
            z,
            objective: f / self.sf,
            constraint_violation: meas.inf_pr_unscaled,
            inf_pr: meas.inf_pr,
            inf_du: meas.inf_du,
            inf_co: meas.compl0,
            iterations: self.iter,
            stats: std::mem::take(&mut self.stats),
            timing: self.timing,
            counts: self.counts,
            objective_scale: self.sf,
            infeasibility: if status == IpmStatus::LocallyInfeasible {
                self.infeasibility
            } else {
                None
            },
        }
    }
}

/// The monotone rule's next μ.
pub(super) fn monotone_next(s: &IpmSettings, mu: f64, sf: f64) -> f64 {
    s.mu_floor(sf).max((s.kappa_mu * mu).min(mu.powf(s.theta_mu)))
}

/// `min(1, target / gmax)`, at least `min_factor`.
fn scale_factor(gmax: f64, target: f64, min_factor: f64) -> f64 {
    if gmax > target {
        (target / gmax).max(min_factor)
    } else {
        1.0
    }
}

/// `x0` moved at least `min(push · max(1, |bound|), frac · (x_u − x_l))` inside the bounds.
fn push_inside(b: &Bounds, x0: &[f64], push: f64, frac: f64) -> Vec<f64> {
    x0.iter()
        .enumerate()
        .map(|(i, &v)| {
            let (lo, hi) = (b.lo[i], b.hi[i]);
            match (b.has_lo[i], b.has_hi[i]) {
                (true, true) => {
                    let w = hi - lo;
                    let pl = (push * lo.abs().max(1.0)).min(frac * w);
                    let pu = (push * hi.abs().max(1.0)).min(frac * w);
                    v.max(lo + pl).min(hi - pu)
                }
                (true, false) => v.max(lo + push * lo.abs().max(1.0)),
                (false, true) => v.min(hi - push * hi.abs().max(1.0)),
                (false, false) => v,
            }
        })
        .collect()
}
