//! The QP Hessian: where its values come from and how it is made positive definite.
//!
//! The entry point here is [`QpHessian`]. At setup it fixes the pattern of the QP's `P` (upper
//! triangle of the chosen Hessian, the full diagonal and, for an exact Hessian, the pattern of
//! `JᵀJ`) and the maps from the sources' entries into `P`; each iteration writes values through
//! those maps ([`QpHessian::evaluate`]) and [`QpHessian::convexify`] then makes `P` positive
//! definite.
//!
//! Clarabel and OSQP solve convex QPs only, so `P` must be positive semidefinite. An exact
//! (possibly indefinite) Lagrangian Hessian `H` is tested for positive definiteness with a sparse
//! `LDLᵀ` factorization (Clarabel's QDLDL; symbolic analysis once, numeric refactorization per
//! test; positive definite iff every pivot exceeds `pivot_tol · max(1, max|Hᵢᵢ|)`). If `H` fails:
//!
//! 1. **Augmented-Lagrangian convexification** (no change of the QP solution): with `A` the
//!    equality rows and the inequality rows active at `x` with a nonzero multiplier, and
//!    `t_A = (bound − g)_A`, the QP objective gets `½ ρ ‖J_A d − t_A‖²`, i.e. `P += ρ J_AᵀJ_A`
//!    and `q −= ρ J_Aᵀ t_A`. The term vanishes wherever the rows of `A` hold as equalities, so
//!    it leaves the QP's solution unchanged when `A` is its active set, and for a large enough
//!    `ρ` it makes `P` positive definite exactly when the Hessian reduced to the null space of
//!    `J_A` is (Debreu's lemma). This keeps Newton steps, and their quadratic convergence, on
//!    nonconvex problems whose second-order conditions hold. `ρ` runs from `rho_first` (or a
//!    tenth of the last successful `ρ`) by ×10 to `rho_max`.
//! 2. **Shift** `H + δI` following IPOPT's schedule (first `δ_first`, or `decrease · δ_last` if
//!    the last iteration needed one; then ×`first_increase` once and ×`increase` until the test
//!    passes). This handles Hessians that are indefinite on the null space, and singular ones.
//!
//! Gauss-Newton and damped BFGS Hessians are PSD by construction and skip the test (unless
//! [`crate::sqp::InertiaCheck::Always`]); if the QP is unbounded anyway, the solver raises `δ`
//! with [`QpHessian::force_shift`] and solves again.

use super::bfgs::Bfgs;
use super::eval::Evaluator;
use super::gauss_newton::GaussNewtonPlan;
use super::settings::{HessianMode, InertiaCheck, RegularizationSettings};
use super::SqpError;
use crate::nlp::{EvalError, HessianKind, LeastSquaresPattern, Nlp, SparsityPattern};
use crate::qp::CscMatrix;
use clarabel::algebra::CscMatrix as ClCsc;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettings};

/// Source of the curvature.
pub(crate) enum Source {
    /// The problem's `hessian_values`.
    Problem { kind: HessianKind, map: Vec<usize>, vals: Vec<f64> },
    /// Gauss-Newton from the problem's least-squares residuals.
    LeastSquares {
        plan: Box<GaussNewtonPlan>,
        map: Vec<usize>,
        weights: Vec<f64>,
        jac: Vec<f64>,
        vals: Vec<f64>,
    },
    /// Damped BFGS (dense `P`).
    Bfgs(Bfgs),
}

struct Convexifier {
    ldl: QDLDLFactorisation<f64>,
    all: Vec<usize>,
    work: Vec<f64>,
    /// Augmented-Lagrangian term (exact Hessians with `augmented_lagrangian`).
    aug: Option<Augment>,
}

struct Augment {
    /// `JᵀW_AJ` (absent without constraints).
    plan: Option<GaussNewtonPlan>,
    /// Slot in `P` of each entry of the plan's pattern.
    map: Vec<usize>,
    vals: Vec<f64>,
    /// `JᵀW_AJ + diag(active bounds)` in `P`'s slots.
    full: Vec<f64>,
}

pub(crate) struct QpHessian {
    pub(crate) source: Source,
    /// Slot in `P.nzval` of each diagonal entry.
    pub(crate) diag: Vec<usize>,
    convex: Option<Convexifier>,
    /// `δ` currently added to `P`.
    pub(crate) delta: f64,
    delta_last: f64,
    /// `ρ` of the augmented-Lagrangian term in the current `P` (0 = none).
    pub(crate) rho: f64,
    rho_last: f64,
}

impl QpHessian {
    /// Chooses the source for `mode` and builds the pattern of `P` (values zero).
    pub(crate) fn new<N: Nlp + ?Sized>(
        nlp: &N,
        mode: HessianMode,
        reg: &RegularizationSettings,
        bfgs_max: usize,
        jac: &SparsityPattern,
    ) -> Result<(Self, CscMatrix), SqpError> {
        let check = reg.inertia_check;
        let m = nlp.num_constraints();
        let n = nlp.num_variables();
        let problem = nlp.hessian_pattern();
        let ls = nlp.least_squares_pattern();
        let mode = match mode {
            HessianMode::Auto if problem.is_some() => HessianMode::Problem,
            HessianMode::Auto if ls.is_some() => HessianMode::LeastSquares,
            HessianMode::Auto => HessianMode::Bfgs,
            m => m,
        };
        let upper = |pat: &SparsityPattern| {
            CscMatrix::upper_from_triplets(n, &pat.rows, &pat.cols, true)
                .map_err(|e| SqpError::Pattern { what: "Hessian", detail: e.to_string() })
        };
        let exact = mode == HessianMode::Problem
            && matches!(problem, Some((HessianKind::Lagrangian, _)))
            && check != InertiaCheck::Never;
        let aug_plan = if exact && reg.augmented_lagrangian && m > 0 {
            let ls = LeastSquaresPattern { n_residuals: m, jacobian: jac.clone() };
            Some(GaussNewtonPlan::new(&ls, n)?)
        } else {
            None
        };
        // Pattern of P: the source's entries, then (exact Hessian) those of JᵀJ, plus diagonal.
        let with_aug = |pat: &SparsityPattern| -> Result<_, SqpError> {
            let mut all = pat.clone();
            let extra = aug_plan.as_ref().map(|pl| pl.pattern()).unwrap_or_default();
            all.rows.extend_from_slice(&extra.rows);
            all.cols.extend_from_slice(&extra.cols);
            let (p, mut map, diag) = upper(&all)?;
            let aug_map = map.split_off(pat.len());
            Ok((p, map, diag, aug_map))
        };
        let (source, p, diag, aug_map) = match mode {
            HessianMode::Problem => {
                let (kind, pat) = problem.ok_or(SqpError::MissingHessian("hessian_pattern"))?;
                pat.check("Hessian", n, n)?;
                let (p, map, diag, aug_map) = with_aug(&pat)?;
                (Source::Problem { kind, map, vals: vec![0.0; pat.len()] }, p, diag, aug_map)
            }
            HessianMode::LeastSquares => {
                let ls = ls.ok_or(SqpError::MissingHessian("least_squares_pattern"))?;
                let plan = GaussNewtonPlan::new(&ls, n)?;
                let pat = plan.pattern();
                let (p, map, diag) = upper(&pat)?;
                let src = Source::LeastSquares {
                    map,
                    weights: vec![0.0; ls.n_residuals],
                    jac: vec![0.0; ls.jacobian.len()],
                    vals: vec![0.0; plan.nnz()],
                    plan: Box::new(plan),
                };
                (src, p, diag, Vec::new())
            }
            HessianMode::Bfgs | HessianMode::Auto => {
                if n > bfgs_max {
                    return Err(SqpError::BfgsTooLarge { n, max: bfgs_max });
                }
                let (p, _, diag) = upper(&SparsityPattern::dense_lower(n))?;
                (Source::Bfgs(Bfgs::new(n)), p, diag, Vec::new())
            }
        };
        let needs_check = match check {
            InertiaCheck::Always => true,
            InertiaCheck::Never => false,
            InertiaCheck::Auto => {
                matches!(source, Source::Problem { kind: HessianKind::Lagrangian, .. })
            }
        };
        let convex = if needs_check && n > 0 {
            let m = ClCsc::new(n, n, p.colptr.clone(), p.rowval.clone(), vec![1.0; p.nnz()]);
            let opts =
                QDLDLSettings { logical: true, regularize_enable: false, ..Default::default() };
            let ldl = QDLDLFactorisation::new(&m, Some(opts)).map_err(|e| SqpError::Pattern {
                what: "Hessian (LDL analysis)",
                detail: e.to_string(),
            })?;
            let aug = (exact && reg.augmented_lagrangian).then(|| Augment {
                vals: vec![0.0; aug_plan.as_ref().map_or(0, |pl| pl.nnz())],
                full: vec![0.0; p.nnz()],
                map: aug_map,
                plan: aug_plan,
            });
            Some(Convexifier { ldl, all: (0..p.nnz()).collect(), work: vec![0.0; p.nnz()], aug })
        } else {
            None
        };
        let h = Self { source, diag, convex, delta: 0.0, delta_last: 0.0, rho: 0.0, rho_last: 0.0 };
        Ok((h, p))
    }

    /// Short name of the source for logs.
    pub(crate) fn describe(&self) -> &'static str {
        match self.source {
            Source::Problem { kind: HessianKind::Lagrangian, .. } => "exact",
            Source::Problem { kind: HessianKind::GaussNewton, .. } => "gauss-newton (problem)",
            Source::LeastSquares { .. } => "gauss-newton (least squares)",
            Source::Bfgs(_) => "bfgs",
        }
    }

    /// Writes the Hessian at `x` (scaled multipliers `lam`) into `p.nzval`, without shift.
    pub(crate) fn evaluate<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        ev: &mut Evaluator,
        x: &[f64],
        lam: &[f64],
        p: &mut CscMatrix,
    ) -> Result<(), EvalError> {
        self.delta = 0.0;
        self.rho = 0.0;
        match &mut self.source {
            Source::Problem { map, vals, .. } => {
                ev.hessian(nlp, x, lam, vals)?;
                p.scatter(map, vals);
            }
            Source::LeastSquares { plan, map, weights, jac, vals } => {
                ev.least_squares(nlp, x, weights, jac)?;
                plan.values(ev.obj_scale, weights, jac, vals);
                p.scatter(map, vals);
            }
            Source::Bfgs(b) => b.write_upper(&mut p.nzval),
        }
        Ok(())
    }

    /// Makes `p` (holding the source's values) positive definite as described in the module
    /// documentation. `jac` are the current Jacobian values, `active[i]` is 1 for the rows of
    /// `A` and `active_bounds[j]` 1 for the active bounds (0 otherwise). Returns `false` if no
    /// `δ <= delta_max` makes the test pass. Afterwards [`QpHessian::rho`] says whether the
    /// augmented term was used (then the caller must add `−ρ J_Aᵀ t_A` to `q`, and
    /// `−ρ t_j` for active bounds).
    ///
    /// Long: one loop of the shift schedule whose steps share the factorization state.
    pub(crate) fn convexify(
        &mut self,
        p: &mut CscMatrix,
        reg: &RegularizationSettings,
        jac: &[f64],
        active: &[f64],
        active_bounds: &[f64],
    ) -> bool {
        let floor = reg.delta_floor;
        let Some(cv) = self.convex.as_mut() else {
            apply(p, &self.diag, &mut self.delta, floor, 0.0, None);
            return true;
        };
        let scale = self.diag.iter().fold(1.0f64, |a, &d| a.max(p.nzval[d].abs()));
        let diag = &self.diag;
        let (ldl, all, work) = (&mut cv.ldl, &cv.all, &mut cv.work);
        let mut test = |p: &CscMatrix, rho: f64, delta: f64, aug: Option<&[f64]>| -> bool {
            work.copy_from_slice(&p.nzval);
            if let Some(g) = aug {
                for (w, &v) in work.iter_mut().zip(g) {
                    *w += rho * v;
                }
            }
            for &d in diag {
                work[d] += delta;
            }
            ldl.update_values(all, work);
            if ldl.refactor().is_err() {
                return false;
            }
            // Pivots are compared with the magnitude of the matrix actually factored.
            let tol = reg.pivot_tol * diag.iter().fold(scale, |a, &d| a.max(work[d].abs()));
            ldl.D.iter().all(|&v| v.is_finite() && v > tol)
        };
        if test(p, 0.0, floor, None) {
            self.delta_last = 0.0;
            self.rho = 0.0;
            apply(p, diag, &mut self.delta, floor, 0.0, None);
            return true;
        }
        // 1. Augmented-Lagrangian term on the active rows and bounds.
        let any_active = active.iter().any(|&a| a > 0.0) || active_bounds.iter().any(|&a| a > 0.0);
        let mut rho_fb = 0.0;
        if let (Some(aug), true) = (cv.aug.as_mut(), any_active) {
            aug.full.fill(0.0);
            if let Some(plan) = aug.plan.as_mut() {
                plan.values(1.0, active, jac, &mut aug.vals);
                for (&slot, &v) in aug.map.iter().zip(&aug.vals) {
                    aug.full[slot] += v;
                }
            }
            for (&d, &a) in diag.iter().zip(active_bounds) {
                aug.full[d] += a;
            }
            let mut rho = if self.rho_last > 0.0 {
                (0.1 * self.rho_last).max(reg.rho_first)
            } else {
                reg.rho_first
            };
            while rho <= reg.rho_max {
                if test(p, rho, floor, Some(&aug.full)) {
                    self.rho_last = rho;
                    self.delta_last = 0.0;
                    self.rho = rho;
                    apply(p, diag, &mut self.delta, floor, rho, Some(&aug.full));
                    return true;
                }
                rho *= 10.0;
            }
            // The Hessian is indefinite on the null space of J_A. Keep a moderate ρ on the
            // active bounds only (those directions stay fixed in the QP), so that δ need not
            // correct their curvature; the shift itself must then convexify the rest.
            if active_bounds.iter().any(|&a| a > 0.0) {
                aug.full.fill(0.0);
                for (&d, &a) in diag.iter().zip(active_bounds) {
                    aug.full[d] = a;
                }
                rho_fb = (100.0 * scale).min(reg.rho_max);
            }
        }
        let aug_fb = cv.aug.as_ref().map(|a| a.full.as_slice()).filter(|_| rho_fb > 0.0);
        // 2. Shift.
        let mut delta = if self.delta_last == 0.0 {
            reg.delta_first
        } else {
            (reg.decrease * self.delta_last).max(reg.delta_min)
        };
        let mut first = self.delta_last == 0.0;
        loop {
            if test(p, rho_fb, floor + delta, aug_fb) {
                self.delta_last = delta;
                self.rho = if aug_fb.is_some() { rho_fb } else { 0.0 };
                apply(p, diag, &mut self.delta, floor + delta, rho_fb, aug_fb);
                return true;
            }
            delta *= if first { reg.first_increase } else { reg.increase };
            first = false;
            if delta > reg.delta_max {
                return false;
            }
        }
    }

    /// Raises the shift to at least `max(10 δ, delta_first)`; `false` beyond `delta_max`.
    pub(crate) fn force_shift(&mut self, p: &mut CscMatrix, reg: &RegularizationSettings) -> bool {
        let target = (10.0 * self.delta).max(reg.delta_first);
        if target > reg.delta_max {
            return false;
        }
        self.delta_last = self.delta_last.max(target);
        apply(p, &self.diag, &mut self.delta, target, 0.0, None);
        true
    }

    /// BFGS update (no-op for other sources).
    pub(crate) fn bfgs_update(&mut self, s: &[f64], y: &[f64]) {
        if let Source::Bfgs(b) = &mut self.source {
            b.update(s, y);
        }
    }

    /// BFGS reset (no-op for other sources).
    pub(crate) fn bfgs_reset(&mut self) {
        if let Source::Bfgs(b) = &mut self.source {
            b.reset();
        }
    }

    /// True if the source is BFGS.
    pub(crate) fn is_bfgs(&self) -> bool {
        matches!(self.source, Source::Bfgs(_))
    }
}

/// Adds `rho * aug` and moves the diagonal shift from `*current` to `delta`.
fn apply(
    p: &mut CscMatrix,
    diag: &[usize],
    current: &mut f64,
    delta: f64,
    rho: f64,
    aug: Option<&[f64]>,
) {
    if let Some(g) = aug {
        for (v, &a) in p.nzval.iter_mut().zip(g) {
            *v += rho * a;
        }
    }
    let add = delta - *current;
    if add != 0.0 {
        for &d in diag {
            p.nzval[d] += add;
        }
    }
    *current = delta;
}
