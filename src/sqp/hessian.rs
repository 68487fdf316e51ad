//! The QP Hessian: where its values come from and how it is made positive definite.
//!
//! The entry point here is [`QpHessian`]. At setup it fixes the pattern of the QP's `P` (upper
//! triangle of the chosen Hessian plus the full diagonal) and the map from the source's entries
//! into `P`; each iteration writes values through that map ([`QpHessian::evaluate`]) and then
//! [`QpHessian::convexify`] adds `δ I`:
//!
//! Clarabel and OSQP solve convex QPs only, so `P` must be positive semidefinite. For an exact
//! (possibly indefinite) Lagrangian Hessian we test `H + δ I` for positive definiteness with a
//! sparse `LDLᵀ` factorization (Clarabel's QDLDL; symbolic analysis once, numeric refactorization
//! per test; positive definite iff every pivot of `D` exceeds `pivot_tol · max(1, max|Hᵢᵢ|)`)
//! and raise `δ` by IPOPT's schedule (first `δ = 0`; then `δ_first`, or `decrease · δ_last` if the
//! last iteration needed one; then ×`first_increase`/×`increase` until the test passes). This is
//! inertia-free convexification of the full Hessian: it also regularizes a singular Hessian.
//! Gauss-Newton and damped BFGS Hessians are PSD by construction and skip the test (unless
//! [`crate::sqp::InertiaCheck::Always`]); if the QP is unbounded anyway, the solver raises `δ`
//! with [`QpHessian::force_shift`] and solves again.

use super::bfgs::Bfgs;
use super::eval::Evaluator;
use super::settings::{HessianMode, InertiaCheck, RegularizationSettings};
use super::SqpError;
use crate::nlp::{EvalError, GaussNewtonPlan, HessianKind, Nlp, SparsityPattern};
use crate::qp::CscMatrix;
use clarabel::algebra::CscMatrix as ClCsc;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettings};

/// Source of the curvature.
pub(crate) enum Source {
    /// The problem's `hessian_values`.
    Problem { kind: HessianKind, map: Vec<usize>, vals: Vec<f64> },
    /// Gauss-Newton from the problem's least-squares residuals.
    LeastSquares {
        plan: GaussNewtonPlan,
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
}

pub(crate) struct QpHessian {
    pub(crate) source: Source,
    /// Slot in `P.nzval` of each diagonal entry.
    pub(crate) diag: Vec<usize>,
    convex: Option<Convexifier>,
    /// `δ` currently added to `P`.
    pub(crate) delta: f64,
    delta_last: f64,
}

impl QpHessian {
    /// Chooses the source for `mode` and builds the pattern of `P` (values zero).
    pub(crate) fn new<N: Nlp + ?Sized>(
        nlp: &N,
        mode: HessianMode,
        check: InertiaCheck,
        bfgs_max: usize,
    ) -> Result<(Self, CscMatrix), SqpError> {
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
        let (source, p, diag) = match mode {
            HessianMode::Problem => {
                let (kind, pat) = problem.ok_or(SqpError::MissingHessian("hessian_pattern"))?;
                pat.check("Hessian", n, n)?;
                let (p, map, diag) = upper(&pat)?;
                (Source::Problem { kind, map, vals: vec![0.0; pat.len()] }, p, diag)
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
                    plan,
                };
                (src, p, diag)
            }
            HessianMode::Bfgs | HessianMode::Auto => {
                if n > bfgs_max {
                    return Err(SqpError::BfgsTooLarge { n, max: bfgs_max });
                }
                let (p, _, diag) = upper(&SparsityPattern::dense_lower(n))?;
                (Source::Bfgs(Bfgs::new(n)), p, diag)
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
            Some(Convexifier { ldl, all: (0..p.nnz()).collect(), work: vec![0.0; p.nnz()] })
        } else {
            None
        };
        Ok((Self { source, diag, convex, delta: 0.0, delta_last: 0.0 }, p))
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

    /// Adds `δ I` to `p` with `δ` from the schedule in the module documentation. Returns `false`
    /// if no `δ <= delta_max` makes the test pass.
    pub(crate) fn convexify(&mut self, p: &mut CscMatrix, reg: &RegularizationSettings) -> bool {
        let floor = reg.delta_floor;
        let Some(cv) = self.convex.as_mut() else {
            self.apply(p, floor);
            return true;
        };
        let scale = self.diag.iter().fold(1.0f64, |a, &d| a.max(p.nzval[d].abs()));
        let mut test = |delta: f64| -> bool {
            cv.work.copy_from_slice(&p.nzval);
            for &d in &self.diag {
                cv.work[d] += delta;
            }
            cv.ldl.update_values(&cv.all, &cv.work);
            if cv.ldl.refactor().is_err() {
                return false;
            }
            let tol = reg.pivot_tol * scale;
            cv.ldl.D.iter().all(|&v| v.is_finite() && v > tol)
        };
        let chosen = if test(floor) {
            Some(0.0)
        } else {
            let mut delta = if self.delta_last == 0.0 {
                reg.delta_first
            } else {
                (reg.decrease * self.delta_last).max(reg.delta_min)
            };
            loop {
                if test(floor + delta) {
                    break Some(delta);
                }
                delta *= if self.delta_last == 0.0 { reg.first_increase } else { reg.increase };
                if delta > reg.delta_max {
                    break None;
                }
            }
        };
        match chosen {
            Some(delta) => {
                self.delta_last = delta;
                self.apply(p, floor + delta);
                true
            }
            None => false,
        }
    }

    fn apply(&mut self, p: &mut CscMatrix, delta: f64) {
        let add = delta - self.delta;
        if add != 0.0 {
            for &d in &self.diag {
                p.nzval[d] += add;
            }
        }
        self.delta = delta;
    }

    /// Raises the shift to at least `max(10 δ, delta_first)`; `false` beyond `delta_max`.
    pub(crate) fn force_shift(&mut self, p: &mut CscMatrix, reg: &RegularizationSettings) -> bool {
        let target = (10.0 * self.delta).max(reg.delta_first);
        if target > reg.delta_max {
            return false;
        }
        self.delta_last = self.delta_last.max(target);
        self.apply(p, target);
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
