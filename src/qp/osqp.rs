//! The OSQP backend (cargo feature `osqp`; building it needs `cmake`).
//!
//! The entry point here is [`OsqpQp`]. OSQP solves `min ½xᵀPx + qᵀx` subject to
//! `l_o ≤ A_o x ≤ u_o`; we stack `A_o = [A; I]` so that the variable bounds become the last `n`
//! rows, and infinite bounds are passed as `±1e30` (OSQP's infinity). The stacked pattern and the
//! map from its entries to those of `A` are built at setup; updates go through OSQP's
//! `osqp_update_data_mat` / `osqp_update_data_vec`, which keep the factorization's symbolic
//! analysis. OSQP's duals `y` already follow the convention of [`crate::qp`]: `y[..m]` are the row
//! multipliers and `y[m..]` the bound multipliers.
//!
//! Warm start: [`QpSolver::warm_start`] passes `(x, [y; z])` to OSQP before the next solve.

use super::{
    clarabel::check_kinds, BoundKind, CscMatrix, QpError, QpInfo, QpSettings, QpSolution, QpSolver,
    QpStatus, SparseQp, StackedMap,
};
use osqp::{CscMatrix as OCsc, Problem, Settings, Status};
use std::borrow::Cow;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// OSQP's infinity.
const OSQP_INF: f64 = 1e30;

/// OSQP ADMM backend (see the [module documentation](self)).
pub struct OsqpQp {
    prob: Problem,
    settings: Settings,
    n: usize,
    m: usize,
    row_kinds: Vec<BoundKind>,
    var_kinds: Vec<BoundKind>,
    a: CscMatrix,
    a_map: StackedMap,
    lo: Vec<f64>,
    hi: Vec<f64>,
    p_nnz: usize,
    a_nnz: usize,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    yw: Vec<f64>,
    info: QpInfo,
}

fn view(m: &CscMatrix) -> OCsc<'_> {
    OCsc {
        nrows: m.nrows,
        ncols: m.ncols,
        indptr: Cow::Borrowed(&m.colptr),
        indices: Cow::Borrowed(&m.rowval),
        data: Cow::Borrowed(&m.nzval),
    }
}

fn clip(v: f64) -> f64 {
    v.clamp(-OSQP_INF, OSQP_INF)
}

fn osqp_settings(s: &QpSettings) -> Settings {
    let o = &s.osqp;
    // OSQP 1.0 rejects a zero ("none") time limit: use a very long one instead.
    let time = Some(Duration::from_secs_f64(s.time_limit.clamp(1e-3, 1e9)));
    Settings::default()
        .verbose(s.verbose)
        .eps_abs(o.eps_abs)
        .eps_rel(o.eps_rel)
        .eps_prim_inf(o.eps_infeasible)
        .eps_dual_inf(o.eps_infeasible)
        .max_iter(o.max_iter)
        .polishing(o.polish)
        .adaptive_rho(o.adaptive_rho)
        .rho(o.rho)
        .scaling(if o.scaling == 0 { None } else { Some(o.scaling) })
        .warm_starting(true)
        .time_limit(time)
}

impl OsqpQp {
    fn fill_bounds(&mut self, qp: &SparseQp) {
        for i in 0..self.m {
            self.lo[i] = clip(qp.l[i]);
            self.hi[i] = clip(qp.u[i]);
        }
        for j in 0..self.n {
            self.lo[self.m + j] = clip(qp.lb[j]);
            self.hi[self.m + j] = clip(qp.ub[j]);
        }
    }

    fn check_structure(&self, qp: &SparseQp) -> Result<(), QpError> {
        if qp.n() != self.n || qp.m() != self.m {
            return Err(QpError::Dimension {
                what: "QP (n + m)",
                expected: self.n + self.m,
                got: qp.n() + qp.m(),
            });
        }
        if qp.P.nnz() != self.p_nnz {
            return Err(QpError::PatternChanged {
                what: "P",
                expected: self.p_nnz,
                got: qp.P.nnz(),
            });
        }
        if qp.A.nnz() != self.a_nnz {
            return Err(QpError::PatternChanged {
                what: "A",
                expected: self.a_nnz,
                got: qp.A.nnz(),
            });
        }
        if qp.q.len() != self.n || qp.lb.len() != self.n || qp.ub.len() != self.n {
            return Err(QpError::Dimension { what: "q/lb/ub", expected: self.n, got: qp.q.len() });
        }
        if qp.l.len() != self.m || qp.u.len() != self.m {
            return Err(QpError::Dimension { what: "l/u", expected: self.m, got: qp.l.len() });
        }
        check_kinds("constraint row", &self.row_kinds, &qp.l, &qp.u)?;
        check_kinds("variable", &self.var_kinds, &qp.lb, &qp.ub)
    }
}

impl QpSolver for OsqpQp {
    fn setup(qp: &SparseQp, settings: &QpSettings) -> Result<Self, QpError> {
        qp.check()?;
        settings.validate().map_err(|f| QpError::Backend {
            backend: "osqp",
            detail: format!("bad setting {f}"),
        })?;
        let t0 = Instant::now();
        let n = qp.n();
        let m = qp.m();
        let mut ti = Vec::with_capacity(qp.A.nnz() + n);
        let mut tj = Vec::with_capacity(qp.A.nnz() + n);
        let mut tsrc = Vec::with_capacity(qp.A.nnz() + n);
        for j in 0..n {
            for p in qp.A.colptr[j]..qp.A.colptr[j + 1] {
                ti.push(qp.A.rowval[p]);
                tj.push(j);
                tsrc.push(p);
            }
            ti.push(m + j);
            tj.push(j);
            tsrc.push(usize::MAX);
        }
        let (mut a, map) = CscMatrix::from_triplets(m + n, n, &ti, &tj)?;
        let mut a_map = StackedMap { src: vec![usize::MAX; a.nnz()], sign: vec![1.0; a.nnz()] };
        for (k, &slot) in map.iter().enumerate() {
            a_map.src[slot] = tsrc[k];
        }
        a.nzval.fill(1.0);
        a_map.apply(&qp.A.nzval, &mut a.nzval);
        let row_kinds = qp.l.iter().zip(&qp.u).map(|(&l, &u)| BoundKind::of(l, u)).collect();
        let var_kinds = qp.lb.iter().zip(&qp.ub).map(|(&l, &u)| BoundKind::of(l, u)).collect();
        let mut lo = vec![0.0; m + n];
        let mut hi = vec![0.0; m + n];
        for i in 0..m {
            lo[i] = clip(qp.l[i]);
            hi[i] = clip(qp.u[i]);
        }
        for j in 0..n {
            lo[m + j] = clip(qp.lb[j]);
            hi[m + j] = clip(qp.ub[j]);
        }
        let s = osqp_settings(settings);
        let prob = catch_unwind(AssertUnwindSafe(|| {
            Problem::new(view(&qp.P), &qp.q, view(&a), &lo, &hi, &s)
        }))
        .map_err(|_| QpError::Backend { backend: "osqp", detail: "setup panicked".into() })?
        .map_err(|e| QpError::Backend { backend: "osqp", detail: e.to_string() })?;
        let setup_time = t0.elapsed().as_secs_f64();
        Ok(Self {
            prob,
            settings: s,
            n,
            m,
            row_kinds,
            var_kinds,
            a,
            a_map,
            lo,
            hi,
            p_nnz: qp.P.nnz(),
            a_nnz: qp.A.nnz(),
            x: vec![0.0; n],
            y: vec![0.0; m],
            z: vec![0.0; n],
            yw: vec![0.0; m + n],
            info: QpInfo { setup_time, ..QpInfo::default() },
        })
    }

    fn update_values(&mut self, qp: &SparseQp) -> Result<(), QpError> {
        self.check_structure(qp)?;
        self.a_map.apply(&qp.A.nzval, &mut self.a.nzval);
        self.fill_bounds(qp);
        let (prob, a) = (&mut self.prob, &self.a);
        catch_unwind(AssertUnwindSafe(|| {
            if !qp.P.nzval.is_empty() {
                prob.update_P(view(&qp.P));
            }
            prob.update_A(view(a));
        }))
        .map_err(|_| QpError::Backend { backend: "osqp", detail: "matrix update failed".into() })?;
        self.update_vectors_unchecked(qp)
    }

    fn update_vectors(&mut self, qp: &SparseQp) -> Result<(), QpError> {
        self.check_structure(qp)?;
        self.fill_bounds(qp);
        self.update_vectors_unchecked(qp)
    }

    fn solve(&mut self) -> QpStatus {
        let (n, m) = (self.n, self.m);
        let (x, y, z) = (&mut self.x, &mut self.y, &mut self.z);
        let prob = &mut self.prob;
        let res = catch_unwind(AssertUnwindSafe(|| {
            let status = prob.solve();
            let iters = status.iter();
            let time = status.solve_time().as_secs_f64() + status.polish_time().as_secs_f64();
            let (qs, sol) = match &status {
                Status::Solved(s) => (QpStatus::Solved, Some(s.clone())),
                Status::SolvedInaccurate(s) => (QpStatus::AlmostSolved, Some(s.clone())),
                Status::MaxIterationsReached(s) => (QpStatus::MaxIterations, Some(s.clone())),
                Status::TimeLimitReached(s) => (QpStatus::MaxTime, Some(s.clone())),
                Status::PrimalInfeasible(_) | Status::PrimalInfeasibleInaccurate(_) => {
                    (QpStatus::PrimalInfeasible, None)
                }
                Status::DualInfeasible(_) | Status::DualInfeasibleInaccurate(_) => {
                    (QpStatus::DualInfeasible, None)
                }
                _ => (QpStatus::NumericalError, None),
            };
            if let Some(s) = sol {
                x.copy_from_slice(&s.x()[..n]);
                let ys = s.y();
                y.copy_from_slice(&ys[..m]);
                z.copy_from_slice(&ys[m..m + n]);
            }
            (qs, iters, time)
        }));
        match res {
            Ok((qs, iters, time)) => {
                self.info.iterations = iters;
                self.info.solve_time = time;
                qs
            }
            Err(_) => QpStatus::NumericalError,
        }
    }

    fn solution(&self) -> QpSolution<'_> {
        QpSolution { x: &self.x, y: &self.y, z: &self.z }
    }

    fn info(&self) -> QpInfo {
        self.info
    }

    fn warm_start(&mut self, x: &[f64], y: &[f64], z: &[f64]) {
        if x.len() != self.n || y.len() != self.m || z.len() != self.n {
            return;
        }
        self.yw[..self.m].copy_from_slice(y);
        self.yw[self.m..].copy_from_slice(z);
        let (prob, yw) = (&mut self.prob, &self.yw);
        let _ = catch_unwind(AssertUnwindSafe(|| prob.warm_start(x, yw)));
    }

    fn set_time_limit(&mut self, seconds: f64) {
        let t = Duration::from_secs_f64(seconds.clamp(1e-3, 1e9));
        self.settings = self.settings.clone().time_limit(Some(t));
        let (prob, s) = (&mut self.prob, &self.settings);
        let _ = catch_unwind(AssertUnwindSafe(|| prob.update_settings(s)));
    }

    fn name(&self) -> &'static str {
        "osqp"
    }
}

impl OsqpQp {
    fn update_vectors_unchecked(&mut self, qp: &SparseQp) -> Result<(), QpError> {
        let (prob, lo, hi) = (&mut self.prob, &self.lo, &self.hi);
        catch_unwind(AssertUnwindSafe(|| {
            prob.update_lin_cost(&qp.q);
            prob.update_bounds(lo, hi);
        }))
        .map_err(|_| QpError::Backend { backend: "osqp", detail: "vector update failed".into() })
    }
}
