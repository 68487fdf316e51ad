//! The Clarabel backend.
//!
//! The entry point here is [`ClarabelQp`]. Clarabel solves `min ½xᵀPx + qᵀx` subject to
//! `A_c x + s = b, s ∈ K`; the two-sided rows of a [`SparseQp`] are mapped to cones once at setup:
//!
//! | rows                                   | cone          | row of `A_c` | `b`   |
//! |----------------------------------------|---------------|--------------|-------|
//! | equality rows `l_i = u_i`, fixed vars  | zero cone     | `a_i`        | `u_i` |
//! | finite upper bounds (rows, then vars)  | nonnegative   | `a_i`        | `u_i` |
//! | finite lower bounds (rows, then vars)  | nonnegative   | `-a_i`       | `-l_i`|
//!
//! Infinite sides produce no row. The map from each stored entry of `A_c` to its source entry
//! of `A` (with its sign) is built at setup, so [`QpSolver::update_values`] is `O(nnz)`; it passes
//! the new values to Clarabel's `update_P/q/A/b`, which reapply the setup's equilibration and
//! overwrite the KKT values in place, so the symbolic factorization is reused. Presolve is
//! disabled and structural zeros are kept because both would forbid these updates.
//!
//! Duals: Clarabel's `z ≥ 0` satisfies `P x + q + A_cᵀ z = 0`; the QP's `y_i` is the sum over the
//! cone rows of `i` of `±z` with the sign of the row above, which gives the convention of
//! [`crate::qp`].

use super::{
    BoundKind, ClarabelLinearSolver, CscMatrix, QpError, QpInfo, QpSettings, QpSolution, QpSolver,
    QpStatus, SparseQp, StackedMap,
};
use clarabel::algebra::CscMatrix as ClCsc;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use std::time::Instant;

/// Where a cone row of Clarabel comes from.
#[derive(Debug, Clone, Copy)]
enum RowSource {
    /// Row `i` of `A` with `b = sign * u_i` (sign +1) or `b = sign * l_i` (sign -1).
    Row { i: usize, upper: bool },
    /// Bound of variable `j`.
    Var { j: usize, upper: bool },
}

/// Clarabel interior-point backend (see the [module documentation](self)).
pub struct ClarabelQp {
    solver: DefaultSolver<f64>,
    n: usize,
    m: usize,
    row_kinds: Vec<BoundKind>,
    var_kinds: Vec<BoundKind>,
    rows: Vec<RowSource>,
    a_map: StackedMap,
    a_vals: Vec<f64>,
    b_vals: Vec<f64>,
    p_nnz: usize,
    a_nnz: usize,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    info: QpInfo,
}

fn clarabel_settings(s: &QpSettings) -> DefaultSettings<f64> {
    let c = &s.clarabel;
    DefaultSettings {
        max_iter: c.max_iter,
        time_limit: s.time_limit,
        verbose: s.verbose,
        tol_feas: c.tol_feas,
        tol_gap_abs: c.tol_gap_abs,
        tol_gap_rel: c.tol_gap_rel,
        equilibrate_enable: c.equilibrate,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        max_threads: c.max_threads,
        static_regularization_constant: c.static_regularization,
        iterative_refinement_max_iter: c.refinement_max_iter,
        direct_solve_method: match c.linear_solver {
            ClarabelLinearSolver::Auto => "auto",
            ClarabelLinearSolver::Qdldl => "qdldl",
            ClarabelLinearSolver::Faer => "faer",
        }
        .to_string(),
        ..DefaultSettings::default()
    }
}

fn to_clarabel(m: &CscMatrix) -> ClCsc<f64> {
    ClCsc::new(m.nrows, m.ncols, m.colptr.clone(), m.rowval.clone(), m.nzval.clone())
}

fn fill_b(rows: &[RowSource], qp: &SparseQp, out: &mut [f64]) {
    for (b, src) in out.iter_mut().zip(rows) {
        *b = match *src {
            RowSource::Row { i, upper: true } => qp.u[i],
            RowSource::Row { i, upper: false } => -qp.l[i],
            RowSource::Var { j, upper: true } => qp.ub[j],
            RowSource::Var { j, upper: false } => -qp.lb[j],
        };
    }
}

impl ClarabelQp {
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

pub(crate) fn check_kinds(
    what: &'static str,
    kinds: &[BoundKind],
    lo: &[f64],
    hi: &[f64],
) -> Result<(), QpError> {
    for (index, ((&k, &a), &b)) in kinds.iter().zip(lo).zip(hi).enumerate() {
        if a.is_nan() || b.is_nan() || a > b {
            return Err(QpError::Bounds { what, index, lower: a, upper: b });
        }
        let now = BoundKind::of(a, b);
        // Two finite bounds may round to equal values; that is still a valid two-sided row.
        if now != k && !(k == BoundKind::Both && now == BoundKind::Equal) {
            return Err(QpError::BoundStructureChanged {
                what,
                index,
                before: format!("{k:?}"),
                after: format!("{now:?}"),
            });
        }
    }
    Ok(())
}

impl ClarabelQp {
    /// Prints Clarabel's own timer tree of the last setup and solve to stdout (setup:
    /// equilibration, KKT initialization with the symbolic factorization; solve: numeric
    /// factorizations (`kkt update`), triangular solves (`kkt solve`), cone scaling). For
    /// benchmarks.
    pub fn print_timers(&self) {
        if let Some(t) = self.solver.timers.as_ref() {
            t.print();
        }
    }
}

/// The cone rows of a QP in Clarabel's order: the zero cone (equality rows, then fixed
/// variables), then the nonnegative cone (finite upper sides of rows, then of variables; then
/// finite lower sides, likewise).
struct ConeRows {
    rows: Vec<RowSource>,
    n_zero: usize,
    n_nonneg: usize,
}

impl ConeRows {
    fn of(row_kinds: &[BoundKind], var_kinds: &[BoundKind]) -> Self {
        let mut rows = Vec::new();
        for (i, k) in row_kinds.iter().enumerate() {
            if *k == BoundKind::Equal {
                rows.push(RowSource::Row { i, upper: true });
            }
        }
        for (j, k) in var_kinds.iter().enumerate() {
            if *k == BoundKind::Equal {
                rows.push(RowSource::Var { j, upper: true });
            }
        }
        let n_zero = rows.len();
        for (i, k) in row_kinds.iter().enumerate() {
            if k.has_upper() {
                rows.push(RowSource::Row { i, upper: true });
            }
        }
        for (j, k) in var_kinds.iter().enumerate() {
            if k.has_upper() {
                rows.push(RowSource::Var { j, upper: true });
            }
        }
        for (i, k) in row_kinds.iter().enumerate() {
            if k.has_lower() {
                rows.push(RowSource::Row { i, upper: false });
            }
        }
        for (j, k) in var_kinds.iter().enumerate() {
            if k.has_lower() {
                rows.push(RowSource::Var { j, upper: false });
            }
        }
        let n_nonneg = rows.len() - n_zero;
        Self { rows, n_zero, n_nonneg }
    }
}

/// The pattern of `A_c` (the cone rows `rows` over the QP's variables: each source row of `A`
/// or variable bound, with its sign) and the map from each of its entries to its source entry
/// of `A` (`usize::MAX` for a variable bound's 1).
#[allow(clippy::needless_range_loop)]
fn stacked_constraints(
    qp: &SparseQp,
    rows: &[RowSource],
) -> Result<(CscMatrix, StackedMap), QpError> {
    let (n, m) = (qp.n(), qp.m());
    // Target rows of each source row / variable (up to two each).
    let mut row_targets: Vec<[(usize, f64); 2]> = vec![[(usize::MAX, 0.0); 2]; m];
    let mut var_targets: Vec<[(usize, f64); 2]> = vec![[(usize::MAX, 0.0); 2]; n];
    for (r, src) in rows.iter().enumerate() {
        let (slot, sign) = match *src {
            RowSource::Row { i, upper } => (&mut row_targets[i], if upper { 1.0 } else { -1.0 }),
            RowSource::Var { j, upper } => (&mut var_targets[j], if upper { 1.0 } else { -1.0 }),
        };
        let k = usize::from(slot[0].0 != usize::MAX);
        slot[k] = (r, sign);
    }
    let mut ti = Vec::new();
    let mut tj = Vec::new();
    let mut tsrc = Vec::new();
    let mut tsign = Vec::new();
    for j in 0..n {
        for p in qp.A.colptr[j]..qp.A.colptr[j + 1] {
            for &(r, s) in &row_targets[qp.A.rowval[p]] {
                if r != usize::MAX {
                    ti.push(r);
                    tj.push(j);
                    tsrc.push(p);
                    tsign.push(s);
                }
            }
        }
        for &(r, s) in &var_targets[j] {
            if r != usize::MAX {
                ti.push(r);
                tj.push(j);
                tsrc.push(usize::MAX);
                tsign.push(s);
            }
        }
    }
    let (ac, map) = CscMatrix::from_triplets(rows.len(), n, &ti, &tj)?;
    let mut a_map = StackedMap { src: vec![usize::MAX; ac.nnz()], sign: vec![0.0; ac.nnz()] };
    for (k, &slot) in map.iter().enumerate() {
        a_map.src[slot] = tsrc[k];
        a_map.sign[slot] = tsign[k];
    }
    Ok((ac, a_map))
}

impl QpSolver for ClarabelQp {
    fn setup(qp: &SparseQp, settings: &QpSettings) -> Result<Self, QpError> {
        qp.check()?;
        settings.validate().map_err(|f| QpError::Backend {
            backend: "clarabel",
            detail: format!("bad setting {f}"),
        })?;
        let t0 = Instant::now();
        let n = qp.n();
        let m = qp.m();
        let row_kinds: Vec<BoundKind> =
            qp.l.iter().zip(&qp.u).map(|(&a, &b)| BoundKind::of(a, b)).collect();
        let var_kinds: Vec<BoundKind> =
            qp.lb.iter().zip(&qp.ub).map(|(&a, &b)| BoundKind::of(a, b)).collect();

        let ConeRows { rows, n_zero, n_nonneg } = ConeRows::of(&row_kinds, &var_kinds);
        let mc = rows.len();
        let (ac, a_map) = stacked_constraints(qp, &rows)?;
        let mut a_vals = a_map.sign.clone();
        a_map.apply(&qp.A.nzval, &mut a_vals);
        let ac = CscMatrix { nzval: a_vals.clone(), ..ac };

        let mut cones = Vec::new();
        if n_zero > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_zero));
        }
        if n_nonneg > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_nonneg));
        }
        let p = to_clarabel(&qp.P);
        let a = to_clarabel(&ac);
        let mut me_b = vec![0.0; mc];
        fill_b(&rows, qp, &mut me_b);
        let solver = DefaultSolver::new(&p, &qp.q, &a, &me_b, &cones, clarabel_settings(settings))
            .map_err(|e| QpError::Backend { backend: "clarabel", detail: e.to_string() })?;
        if !solver.is_data_update_allowed() {
            return Err(QpError::Backend {
                backend: "clarabel",
                detail: "data updates not allowed (presolve or zero dropping active)".into(),
            });
        }
        let setup_time = t0.elapsed().as_secs_f64();
        Ok(Self {
            solver,
            n,
            m,
            row_kinds,
            var_kinds,
            rows,
            a_map,
            a_vals,
            b_vals: me_b,
            p_nnz: qp.P.nnz(),
            a_nnz: qp.A.nnz(),
            x: vec![0.0; n],
            y: vec![0.0; m],
            z: vec![0.0; n],
            info: QpInfo { setup_time, ..QpInfo::default() },
        })
    }

    fn update_values(&mut self, qp: &SparseQp) -> Result<(), QpError> {
        self.check_structure(qp)?;
        self.a_map.apply(&qp.A.nzval, &mut self.a_vals);
        fill_b(&self.rows, qp, &mut self.b_vals);
        let err = |e: clarabel::solver::DataUpdateError| QpError::Backend {
            backend: "clarabel",
            detail: e.to_string(),
        };
        if self.p_nnz > 0 {
            self.solver.update_P(&qp.P.nzval).map_err(err)?;
        }
        if !self.a_vals.is_empty() {
            self.solver.update_A(&self.a_vals).map_err(err)?;
        }
        if self.n > 0 {
            self.solver.update_q(&qp.q).map_err(err)?;
        }
        if !self.b_vals.is_empty() {
            self.solver.update_b(&self.b_vals).map_err(err)?;
        }
        Ok(())
    }

    fn update_vectors(&mut self, qp: &SparseQp) -> Result<(), QpError> {
        self.check_structure(qp)?;
        fill_b(&self.rows, qp, &mut self.b_vals);
        let err = |e: clarabel::solver::DataUpdateError| QpError::Backend {
            backend: "clarabel",
            detail: e.to_string(),
        };
        if self.n > 0 {
            self.solver.update_q(&qp.q).map_err(err)?;
        }
        if !self.b_vals.is_empty() {
            self.solver.update_b(&self.b_vals).map_err(err)?;
        }
        Ok(())
    }

    fn solve(&mut self) -> QpStatus {
        self.solver.solve();
        let sol = &self.solver.solution;
        self.info.iterations = self.solver.info.iterations;
        self.info.solve_time = sol.solve_time;
        self.x.copy_from_slice(&sol.x);
        self.y.fill(0.0);
        self.z.fill(0.0);
        for (r, src) in self.rows.iter().enumerate() {
            let zr = sol.z[r];
            match *src {
                RowSource::Row { i, upper } => self.y[i] += if upper { zr } else { -zr },
                RowSource::Var { j, upper } => self.z[j] += if upper { zr } else { -zr },
            }
        }
        match sol.status {
            SolverStatus::Solved => QpStatus::Solved,
            SolverStatus::AlmostSolved => QpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::PrimalInfeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                QpStatus::DualInfeasible
            }
            SolverStatus::MaxIterations => QpStatus::MaxIterations,
            SolverStatus::MaxTime => QpStatus::MaxTime,
            _ => QpStatus::NumericalError,
        }
    }

    fn solution(&self) -> QpSolution<'_> {
        QpSolution { x: &self.x, y: &self.y, z: &self.z }
    }

    fn info(&self) -> QpInfo {
        self.info
    }

    fn set_time_limit(&mut self, seconds: f64) {
        let mut s = self.solver.settings().clone();
        s.time_limit = seconds.max(1e-3);
        // Only mutable settings change here, so this cannot fail validation.
        let _ = self.solver.update_settings(s);
    }

    fn name(&self) -> &'static str {
        "clarabel"
    }
}
