//! Exact elimination of the transcription's QP to minimal stage coordinates, solved by the
//! Riccati interior-point method.
//!
//! The entry point here is [`OcpQpSolver`], a [`QpSolver`] for the QPs the SQP builds from an
//! [`super::EulerTranscription`] (same variables and rows, see [`super::layout`]).
//!
//! # Elimination (all steps exact, so the QP solution is unchanged)
//! With δ denoting QP steps, at every knot k:
//! - the loop rows `J_k δq_k = b` parameterize `δq_k = Z_k δy_k + p_k` (Z_k an orthonormal basis of
//!   the null space of the loop Jacobian, p_k the least-norm particular solution; nz = nv − n_c);
//! - the position integration gives `δv_{k+1}` from `δq_{k+1}, δq_k`, the velocity integration
//!   `δa_k` from `δv_{k+1}, δv_k`;
//! - the nv dynamics rows then determine `δy_{k+1}` and the loop forces `δλ_k` together
//!   (`[E_{y+} | ∂/∂λ]` is square and regular), from `(δy_k, δy_{k−1}, δu_k)`.
//!
//! What remains is an OCP-QP with state `X_k = (δy_k, δy_{k−1})` (2 nz), control `δu_k` (n_A), the
//! costs mapped through the affine maps, and every finite bound of the original variables as a
//! stage row. Its solution is mapped back to all variables, and the equality multipliers are
//! recovered from the stationarity of the original QP by a backward pass over the stages. For
//! RH5 (55 joints, 30 loop rows) the Riccati recursion works on 50 states instead of 25,000
//! coupled variables.
//!
//! Diagnostics: with the environment variable `HT_QP_TIMING` set, each solve prints the time of
//! the reduction, the interior-point solve and the recovery to stderr.

use super::layout::Layout;
use crate::qp::ocp_ipm::{solve_ocp_qp, IpmSettings, IpmStatus};
use crate::qp::ocp_qp::{OcpQp, OcpStage};
use crate::qp::{
    is_finite_bound, QpError, QpInfo, QpSettings, QpSolution, QpSolver, QpStatus, SparseQp,
};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::time::Instant;

/// Where a variable lives: (knot group, kind, index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Var {
    A(usize, usize),
    U(usize, usize),
    L(usize, usize),
    Q(usize, usize),
    V(usize, usize),
}

/// Which row: (stage, kind, index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Row {
    D(usize, usize),
    Vi(usize, usize),
    Qi(usize, usize),
    L(usize, usize),
}

/// The constraint blocks of one stage k (rows of stage k).
#[derive(Clone, Debug)]
struct StageBlocks {
    dq: DMatrix<f64>,
    dv: DMatrix<f64>,
    da: DMatrix<f64>,
    du: DMatrix<f64>,
    dl: DMatrix<f64>,
    va: DVector<f64>,
    vv1: DVector<f64>,
    vv0: DVector<f64>,
    qq1: DVector<f64>,
    qq0: DVector<f64>,
    qv1: DVector<f64>,
    lq: DMatrix<f64>,
    bd: DVector<f64>,
    bv: DVector<f64>,
    bq: DVector<f64>,
    bl: DVector<f64>,
}

impl StageBlocks {
    /// Sets every entry to zero (sizes unchanged).
    fn clear(&mut self) {
        for m in
            [&mut self.dq, &mut self.dv, &mut self.da, &mut self.du, &mut self.dl, &mut self.lq]
        {
            m.fill(0.0);
        }
        for v in [
            &mut self.va,
            &mut self.vv1,
            &mut self.vv0,
            &mut self.qq1,
            &mut self.qq0,
            &mut self.qv1,
            &mut self.bd,
            &mut self.bv,
            &mut self.bq,
            &mut self.bl,
        ] {
            v.fill(0.0);
        }
    }

    fn zeros(nv: usize, na: usize, nc: usize) -> Self {
        Self {
            dq: DMatrix::zeros(nv, nv),
            dv: DMatrix::zeros(nv, nv),
            da: DMatrix::zeros(nv, nv),
            du: DMatrix::zeros(nv, na),
            dl: DMatrix::zeros(nv, nc),
            va: DVector::zeros(nv),
            vv1: DVector::zeros(nv),
            vv0: DVector::zeros(nv),
            qq1: DVector::zeros(nv),
            qq0: DVector::zeros(nv),
            qv1: DVector::zeros(nv),
            lq: DMatrix::zeros(nc, nv),
            bd: DVector::zeros(nv),
            bv: DVector::zeros(nv),
            bq: DVector::zeros(nv),
            bl: DVector::zeros(nc),
        }
    }
}

/// Affine maps of one knot's variables in terms of `ξ = [X_k; u_k]`.
#[derive(Clone, Debug)]
struct KnotMap {
    /// `[δq_k; δv_k; δa_k; δu_k; δλ_k] = gamma ξ + gamma0` (knot N: `[δq_N; δv_N]`).
    gamma: DMatrix<f64>,
    gamma0: DVector<f64>,
    /// Normalization of each general row of the stage (original multiplier = scaled / scale).
    row_scales: Vec<f64>,
    /// `N_k = [E_{y+} | ∂/∂λ]` (stages k < N).
    n_mat: Option<DMatrix<f64>>,
}

impl KnotMap {
    /// Solves `N_kᵀ y = rhs`.
    fn n_lu_t_solve(&self, rhs: &DVector<f64>) -> Option<DVector<f64>> {
        self.n_mat.as_ref()?.transpose().lu().solve(rhs)
    }
}

/// The QP backend for transcription QPs.
pub struct OcpQpSolver {
    l: Layout,
    nz: usize,
    row_of: Vec<Row>,
    var_of: Vec<Var>,
    blocks: Vec<StageBlocks>,
    /// Per knot: the Hessian entries `(row, column, value)` of the knot group in local indices
    /// (`[q, v, a, u, λ]` order), both triangles, sorted by column. The cost Hessian of a knot
    /// is sparse (tracking in q, diagonal regularization), so `P Γ` is a sparse product.
    p_entries: Vec<Vec<(usize, usize, f64)>>,
    grad: Vec<DVector<f64>>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    qp_p: crate::qp::CscMatrix,
    qp_q: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    info: QpInfo,
    settings: IpmSettings,
}

fn local_index(l: &Layout, v: Var) -> (usize, usize) {
    let (nv, na) = (l.nv, l.na);
    match v {
        Var::Q(k, i) => (k, i),
        Var::V(k, i) => (k, nv + i),
        Var::A(k, i) => (k, 2 * nv + i),
        Var::U(k, i) => (k, 3 * nv + i),
        Var::L(k, i) => (k, 3 * nv + na + i),
    }
}

fn group_size(l: &Layout, k: usize) -> usize {
    if k < l.n {
        3 * l.nv + l.na + l.nc
    } else {
        2 * l.nv
    }
}

impl OcpQpSolver {
    /// A backend for the QPs of a transcription with `layout`; `qp` fixes the patterns.
    pub fn new(layout: &Layout, qp: &SparseQp) -> Result<Self, QpError> {
        let l = layout.clone();
        if qp.n() != l.num_variables() || qp.m() != l.num_constraints() {
            return Err(QpError::Dimension {
                what: "transcription QP (variables + rows)",
                expected: l.num_variables() + l.num_constraints(),
                got: qp.n() + qp.m(),
            });
        }
        let mut var_of = Vec::with_capacity(qp.n());
        for j in 0..qp.n() {
            let k = j / l.stage_vars;
            let o = j % l.stage_vars;
            var_of.push(if o < l.nv {
                Var::A(k, o)
            } else if o < l.nv + l.na {
                Var::U(k, o - l.nv)
            } else if o < l.nv + l.na + l.nc {
                Var::L(k, o - l.nv - l.na)
            } else if o < 2 * l.nv + l.na + l.nc {
                Var::Q(k + 1, o - l.nv - l.na - l.nc)
            } else {
                Var::V(k + 1, o - 2 * l.nv - l.na - l.nc)
            });
        }
        let mut row_of = Vec::with_capacity(qp.m());
        for r in 0..qp.m() {
            let k = r / l.stage_rows;
            let o = r % l.stage_rows;
            row_of.push(if o < l.nv {
                Row::D(k, o)
            } else if o < 2 * l.nv {
                Row::Vi(k, o - l.nv)
            } else if o < 3 * l.nv {
                Row::Qi(k, o - 2 * l.nv)
            } else {
                Row::L(k, o - 3 * l.nv)
            });
        }
        for (r, row) in row_of.iter().enumerate() {
            if qp.l[r] != qp.u[r] {
                return Err(QpError::Invalid {
                    what: "transcription QP",
                    detail: format!("row {r} ({row:?}) is not an equality"),
                });
            }
        }
        let nz = l.nv - l.nc;
        let mut s = Self {
            l: l.clone(),
            nz,
            row_of,
            var_of,
            blocks: (0..l.n).map(|_| StageBlocks::zeros(l.nv, l.na, l.nc)).collect(),
            p_entries: vec![Vec::new(); l.n + 1],
            grad: (0..=l.n).map(|k| DVector::zeros(group_size(&l, k))).collect(),
            lb: vec![0.0; qp.n()],
            ub: vec![0.0; qp.n()],
            qp_p: qp.P.clone(),
            qp_q: qp.q.clone(),
            x: vec![0.0; qp.n()],
            y: vec![0.0; qp.m()],
            z: vec![0.0; qp.n()],
            info: QpInfo::default(),
            settings: IpmSettings::default(),
        };
        s.load(qp)?;
        Ok(s)
    }

    /// The interior-point settings of the reduced QPs (default [`IpmSettings::default`]): a
    /// real-time iteration bounds their `max_iter`.
    pub fn set_ipm_settings(&mut self, settings: IpmSettings) {
        self.settings = settings;
    }

    /// Copies the QP's values into the stage blocks, checking the structure.
    fn load(&mut self, qp: &SparseQp) -> Result<(), QpError> {
        let l = self.l.clone();
        for b in &mut self.blocks {
            b.clear();
        }
        let bad = |r: usize, c: usize| QpError::Invalid {
            what: "transcription QP",
            detail: format!("unexpected Jacobian entry at row {r}, column {c}"),
        };
        for c in 0..qp.n() {
            let var = self.var_of[c];
            for p in qp.A.colptr[c]..qp.A.colptr[c + 1] {
                let r = qp.A.rowval[p];
                let v = qp.A.nzval[p];
                match (self.row_of[r], var) {
                    (Row::D(k, i), Var::Q(kk, j)) if kk == k => self.blocks[k].dq[(i, j)] = v,
                    (Row::D(k, i), Var::V(kk, j)) if kk == k => self.blocks[k].dv[(i, j)] = v,
                    (Row::D(k, i), Var::A(kk, j)) if kk == k => self.blocks[k].da[(i, j)] = v,
                    (Row::D(k, i), Var::U(kk, j)) if kk == k => self.blocks[k].du[(i, j)] = v,
                    (Row::D(k, i), Var::L(kk, j)) if kk == k => self.blocks[k].dl[(i, j)] = v,
                    (Row::Vi(k, i), Var::A(kk, j)) if kk == k && i == j => self.blocks[k].va[i] = v,
                    (Row::Vi(k, i), Var::V(kk, j)) if kk == k + 1 && i == j => {
                        self.blocks[k].vv1[i] = v
                    }
                    (Row::Vi(k, i), Var::V(kk, j)) if kk == k && i == j => {
                        self.blocks[k].vv0[i] = v
                    }
                    (Row::Qi(k, i), Var::Q(kk, j)) if kk == k + 1 && i == j => {
                        self.blocks[k].qq1[i] = v
                    }
                    (Row::Qi(k, i), Var::Q(kk, j)) if kk == k && i == j => {
                        self.blocks[k].qq0[i] = v
                    }
                    (Row::Qi(k, i), Var::V(kk, j)) if kk == k + 1 && i == j => {
                        self.blocks[k].qv1[i] = v
                    }
                    (Row::L(k, i), Var::Q(kk, j)) if kk == k + 1 => self.blocks[k].lq[(i, j)] = v,
                    _ if v == 0.0 => {}
                    _ => return Err(bad(r, c)),
                }
            }
        }
        for (r, row) in self.row_of.iter().enumerate() {
            let b = qp.l[r];
            match *row {
                Row::D(k, i) => self.blocks[k].bd[i] = b,
                Row::Vi(k, i) => self.blocks[k].bv[i] = b,
                Row::Qi(k, i) => self.blocks[k].bq[i] = b,
                Row::L(k, i) => self.blocks[k].bl[i] = b,
            }
        }
        for e in &mut self.p_entries {
            e.clear();
        }
        for c in 0..qp.n() {
            let (kc, jc) = local_index(&l, self.var_of[c]);
            for p in qp.P.colptr[c]..qp.P.colptr[c + 1] {
                let r = qp.P.rowval[p];
                let (kr, jr) = local_index(&l, self.var_of[r]);
                let v = qp.P.nzval[p];
                if v == 0.0 {
                    continue;
                }
                if kr != kc {
                    return Err(QpError::Invalid {
                        what: "transcription QP",
                        detail: format!("Hessian entry ({r}, {c}) couples two knots"),
                    });
                }
                self.p_entries[kc].push((jr, jc, v));
                if jr != jc {
                    self.p_entries[kc].push((jc, jr, v));
                }
            }
        }
        for e in &mut self.p_entries {
            e.sort_unstable_by_key(|&(r, c, _)| (c, r));
        }
        for g in &mut self.grad {
            g.fill(0.0);
        }
        for c in 0..qp.n() {
            let (k, j) = local_index(&l, self.var_of[c]);
            self.grad[k][j] = qp.q[c];
        }
        self.lb.copy_from_slice(&qp.lb);
        self.ub.copy_from_slice(&qp.ub);
        self.qp_p.nzval.copy_from_slice(&qp.P.nzval);
        self.qp_q.copy_from_slice(&qp.q);
        Ok(())
    }
}

/// `P M` for `P` given by its entries `(row, column, value)` (rows of `P` = rows of `M`).
fn sparse_mul(p: &[(usize, usize, f64)], m: &DMatrix<f64>) -> DMatrix<f64> {
    let (rows, cols) = m.shape();
    let mut out = DMatrix::zeros(rows, cols);
    for j in 0..cols {
        let mj = &m.as_slice()[j * rows..(j + 1) * rows];
        let oj = &mut out.as_mut_slice()[j * rows..(j + 1) * rows];
        for &(r, c, v) in p {
            oj[r] += v * mj[c];
        }
    }
    out
}

/// `diag(d) m` (rows of `m` scaled by `d`).
fn diag_mul(d: &DVector<f64>, m: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = m.clone();
    for mut c in out.column_iter_mut() {
        c.component_mul_assign(d);
    }
    out
}

/// An orthonormal basis of the null space of `a` (rows × nv, full row rank) and the least-norm
/// solution of `a p = b`.
fn null_space(a: &DMatrix<f64>, b: &DVector<f64>) -> Option<(DMatrix<f64>, DVector<f64>)> {
    let (m, n) = a.shape();
    if m == 0 {
        return Some((DMatrix::identity(n, n), DVector::zeros(n)));
    }
    let qr = a.transpose().qr();
    let mut qt = DMatrix::identity(n, n);
    qr.q_tr_mul(&mut qt);
    let q = qt.transpose();
    let r = qr.r();
    // a p = b with p = Y w: Rᵀ w = b.
    let w = r.transpose().solve_lower_triangular(b)?;
    let y = q.columns(0, m).into_owned();
    Some((q.columns(m, n - m).into_owned(), y * w))
}

impl OcpQpSolver {
    /// Builds the reduced OCP-QP; returns it with the per-knot affine maps.
    fn reduce(&self) -> Result<(OcpQp, Vec<KnotMap>), QpError> {
        let l = &self.l;
        let (nv, na, nc, nz, n) = (l.nv, l.na, l.nc, self.nz, l.n);
        let nx = 2 * nz;
        let err = |k: usize, what: &str| QpError::Backend {
            backend: "riccati",
            detail: format!("stage {k}: {what}"),
        };
        // Null spaces Z_k and particular solutions p_k for k = 0..N (Z_0 = 0, p_0 = 0).
        let spaces: Vec<(DMatrix<f64>, DVector<f64>)> = (0..=n)
            .into_par_iter()
            .map(|k| {
                if k == 0 {
                    return Ok((DMatrix::zeros(nv, nz), DVector::zeros(nv)));
                }
                let b = &self.blocks[k - 1];
                null_space(&b.lq, &b.bl).ok_or_else(|| err(k, "loop Jacobian rank deficient"))
            })
            .collect::<Result<_, QpError>>()?;
        let (zs, ps): (Vec<DMatrix<f64>>, Vec<DVector<f64>>) = spaces.into_iter().unzip();
        let div = |a: &DVector<f64>, b: &DVector<f64>| a.component_div(b);
        // Every knot's maps depend on the null spaces only: built in parallel.
        let knot = |k: usize| -> Result<(OcpStage, KnotMap), QpError> {
            // β: δv_k = β1 δq_k + β0 δq_{k−1} + βc (from Q rows of stage k−1; zero for k = 0).
            let (b1, b0, bc) = if k >= 1 {
                let bq = &self.blocks[k - 1];
                (-div(&bq.qq1, &bq.qv1), -div(&bq.qq0, &bq.qv1), div(&bq.bq, &bq.qv1))
            } else {
                (DVector::zeros(nv), DVector::zeros(nv), DVector::zeros(nv))
            };
            let zk = &zs[k];
            let zm = if k >= 1 { &zs[k - 1] } else { &zs[0] };
            let pm = if k >= 1 { ps[k - 1].clone() } else { DVector::zeros(nv) };
            // δv_k in terms of X_k = (y_k, y_{k−1}).
            let mut gv = DMatrix::zeros(nv, nx);
            gv.view_mut((0, 0), (nv, nz)).copy_from(&(diag_mul(&b1, zk)));
            gv.view_mut((0, nz), (nv, nz)).copy_from(&(diag_mul(&b0, zm)));
            let gv0 = b1.component_mul(&ps[k]) + b0.component_mul(&pm) + &bc;
            if k == n {
                // Terminal knot: [δq_N; δv_N] in terms of X_N.
                let mut gamma = DMatrix::zeros(2 * nv, nx);
                gamma.view_mut((0, 0), (nv, nz)).copy_from(zk);
                gamma.view_mut((nv, 0), (nv, nx)).copy_from(&gv);
                let mut gamma0 = DVector::zeros(2 * nv);
                gamma0.rows_mut(0, nv).copy_from(&ps[k]);
                gamma0.rows_mut(nv, nv).copy_from(&gv0);
                let map = KnotMap { gamma, gamma0, row_scales: Vec::new(), n_mat: None };
                return Ok((OcpStage::zeros(nx, 0, 0, 0), map));
            }
            let b = &self.blocks[k];
            let zp = &zs[k + 1];
            let a1 = -div(&b.qq1, &b.qv1);
            let a0 = -div(&b.qq0, &b.qv1);
            let ac = div(&b.bq, &b.qv1);
            let g1 = -div(&b.vv1, &b.va);
            let g0 = -div(&b.vv0, &b.va);
            let gc = div(&b.bv, &b.va);
            // δa_k = diag(g1 a1) Z_{k+1} y_{k+1} + [diag(g1 a0 + g0 b1)] Z_k y_k
            //        + diag(g0 b0) Z_{k−1} y_{k−1} + const.
            let ca1 = g1.component_mul(&a1);
            let cy = g1.component_mul(&a0) + g0.component_mul(&b1);
            let cym = g0.component_mul(&b0);
            let a_const = g1
                .component_mul(&(a1.component_mul(&ps[k + 1]) + a0.component_mul(&ps[k]) + &ac))
                + g0.component_mul(&gv0)
                + &gc;
            let ay1 = diag_mul(&ca1, zp);
            let ay = diag_mul(&cy, zk);
            let aym = diag_mul(&cym, zm);
            // Dynamics rows: E_{y+} y_{k+1} + E_y y_k + E_{y−} y_{k−1} + Du u + Dl λ + e = 0.
            let ey1 = &b.da * &ay1;
            let ey = &b.dq * zk + &b.dv * diag_mul(&b1, zk) + &b.da * &ay;
            let eym = &b.dv * diag_mul(&b0, zm) + &b.da * &aym;
            let e = &b.dq * &ps[k] + &b.dv * &gv0 + &b.da * &a_const - &b.bd;
            let mut nmat = DMatrix::zeros(nv, nv);
            nmat.view_mut((0, 0), (nv, nz)).copy_from(&ey1);
            nmat.view_mut((0, nz), (nv, nc)).copy_from(&b.dl);
            let nmat_keep = nmat.clone();
            let lu = nmat.lu();
            let mut rhs_x = DMatrix::zeros(nv, nx);
            rhs_x.view_mut((0, 0), (nv, nz)).copy_from(&ey);
            rhs_x.view_mut((0, nz), (nv, nz)).copy_from(&eym);
            let fx = -lu
                .solve(&rhs_x)
                .ok_or_else(|| err(k, "dynamics rows singular in (y_{k+1}, λ_k)"))?;
            let fu = -lu.solve(&b.du).ok_or_else(|| err(k, "dynamics rows singular"))?;
            let f0 = -lu.solve(&e).ok_or_else(|| err(k, "dynamics rows singular"))?;
            // Dynamics of the reduced state.
            let mut st = OcpStage::zeros(nx, na, nx, 0);
            st.a.view_mut((0, 0), (nz, nx)).copy_from(&fx.rows(0, nz));
            st.a.view_mut((nz, 0), (nz, nz)).copy_from(&DMatrix::identity(nz, nz));
            st.b.view_mut((0, 0), (nz, na)).copy_from(&fu.rows(0, nz));
            st.b_vec.rows_mut(0, nz).copy_from(&f0.rows(0, nz));
            // Affine map of [δq_k; δv_k; δa_k; δu_k; δλ_k] in ξ = [X_k; u_k].
            let nxi = nx + na;
            let gs = group_size(l, k);
            let mut gamma = DMatrix::zeros(gs, nxi);
            let mut gamma0 = DVector::zeros(gs);
            gamma.view_mut((0, 0), (nv, nz)).copy_from(zk);
            gamma0.rows_mut(0, nv).copy_from(&ps[k]);
            gamma.view_mut((nv, 0), (nv, nx)).copy_from(&gv);
            gamma0.rows_mut(nv, nv).copy_from(&gv0);
            // δa: ay1 (y_{k+1} = fx_top X + fu_top u + f0_top) + ay y_k + aym y_{k−1}.
            let mut ga = DMatrix::zeros(nv, nxi);
            ga.view_mut((0, 0), (nv, nx)).copy_from(&(&ay1 * fx.rows(0, nz)));
            ga.view_mut((0, nx), (nv, na)).copy_from(&(&ay1 * fu.rows(0, nz)));
            let mut add = ga.view_mut((0, 0), (nv, nz)).into_owned();
            add += &ay;
            ga.view_mut((0, 0), (nv, nz)).copy_from(&add);
            let mut add = ga.view_mut((0, nz), (nv, nz)).into_owned();
            add += &aym;
            ga.view_mut((0, nz), (nv, nz)).copy_from(&add);
            gamma.view_mut((2 * nv, 0), (nv, nxi)).copy_from(&ga);
            gamma0.rows_mut(2 * nv, nv).copy_from(&(&ay1 * f0.rows(0, nz) + &a_const));
            gamma.view_mut((3 * nv, nx), (na, na)).copy_from(&DMatrix::identity(na, na));
            if nc > 0 {
                gamma.view_mut((3 * nv + na, 0), (nc, nx)).copy_from(&fx.rows(nz, nc));
                gamma.view_mut((3 * nv + na, nx), (nc, na)).copy_from(&fu.rows(nz, nc));
                gamma0.rows_mut(3 * nv + na, nc).copy_from(&f0.rows(nz, nc));
            }
            Ok((st, KnotMap { gamma, gamma0, row_scales: Vec::new(), n_mat: Some(nmat_keep) }))
        };
        let (mut stages, mut maps): (Vec<OcpStage>, Vec<KnotMap>) =
            (0..=n).into_par_iter().map(knot).collect::<Result<Vec<_>, _>>()?.into_iter().unzip();
        // Costs and bounds through the maps (per knot, in parallel).
        stages.par_iter_mut().zip(maps.par_iter_mut()).enumerate().for_each(|(k, (st, m))| {
            let p = &self.p_entries[k];
            let g = &self.grad[k];
            let (gam, gam0) = (&m.gamma, &m.gamma0);
            let pg = sparse_mul(p, gam);
            // Γᵀ (P Γ) as a blocked product (nalgebra's `tr_mul` works by dot products).
            let h = gam.transpose() * &pg;
            let mut pg0 = g.clone();
            for &(r, c, v) in p {
                pg0[r] += v * gam0[c];
            }
            let lin = gam.tr_mul(&pg0);
            let nxi = gam.ncols();
            let nuk = nxi - nx;
            st.q_mat = h.view((0, 0), (nx, nx)).into_owned();
            st.s_mat = h.view((nx, 0), (nuk, nx)).into_owned();
            st.r_mat = h.view((nx, nx), (nuk, nuk)).into_owned();
            st.q_vec = lin.rows(0, nx).into_owned();
            st.r_vec = lin.rows(nx, nuk).into_owned();
            // Bounds: u boxes directly, every other finite bound as a general row.
            let mut rows: Vec<(usize, usize)> = Vec::new(); // (local index, global variable)
            for (local, global) in self.knot_variables(k) {
                if !(is_finite_bound(self.lb[global]) || is_finite_bound(self.ub[global])) {
                    continue;
                }
                if let Some(a) =
                    (k < n).then(|| local.checked_sub(3 * nv)).flatten().filter(|&a| a < na)
                {
                    st.lbu[a] = self.lb[global];
                    st.ubu[a] = self.ub[global];
                } else {
                    rows.push((local, global));
                }
            }
            let ng = rows.len();
            st.c = DMatrix::zeros(ng, nx);
            st.d = DMatrix::zeros(ng, nuk);
            st.lg = DVector::zeros(ng);
            st.ug = DVector::zeros(ng);
            let mut scales = Vec::with_capacity(ng);
            for (r, &(local, global)) in rows.iter().enumerate() {
                // Each row is normalized (max entry 1): the maps carry 1/dt² factors.
                let row = gam.row(local);
                let sc = row.amax().max(f64::MIN_POSITIVE);
                st.c.row_mut(r).copy_from(&(gam.view((local, 0), (1, nx)) / sc));
                if nuk > 0 {
                    st.d.row_mut(r).copy_from(&(gam.view((local, nx), (1, nuk)) / sc));
                }
                let lo = if is_finite_bound(self.lb[global]) {
                    self.lb[global]
                } else {
                    f64::NEG_INFINITY
                };
                let hi =
                    if is_finite_bound(self.ub[global]) { self.ub[global] } else { f64::INFINITY };
                st.lg[r] = (lo - gam0[local]) / sc;
                st.ug[r] = (hi - gam0[local]) / sc;
                scales.push(sc);
            }
            m.row_scales = scales;
        });
        let x0 = DVector::zeros(nx);
        Ok((OcpQp { stages, x0 }, maps))
    }

    /// `(local index in the knot group, global variable)` of knot k's variables.
    fn knot_variables(&self, k: usize) -> Vec<(usize, usize)> {
        let l = &self.l;
        let mut out = Vec::new();
        if k >= 1 {
            for i in 0..l.nv {
                out.push((i, l.q(k) + i));
                out.push((l.nv + i, l.v(k) + i));
            }
        }
        if k < l.n {
            for i in 0..l.nv {
                out.push((2 * l.nv + i, l.a(k) + i));
            }
            for i in 0..l.na {
                out.push((3 * l.nv + i, l.u(k) + i));
            }
            for i in 0..l.nc {
                out.push((3 * l.nv + l.na + i, l.lambda(k) + i));
            }
        }
        out
    }

    /// Maps a reduced solution back: primal steps, bound multipliers, equality multipliers.
    fn recover(
        &mut self,
        qp: &OcpQp,
        maps: &[KnotMap],
        sol: &crate::qp::ocp_qp::OcpSolution,
    ) -> Result<(), QpError> {
        let l = self.l.clone();
        let n = l.n;
        let (nv, na, nc) = (l.nv, l.na, l.nc);
        self.z.fill(0.0);
        for (k, map) in maps.iter().enumerate().take(n + 1) {
            let mut xi = sol.x[k].clone();
            if k < n {
                xi = DVector::from_iterator(
                    xi.len() + na,
                    xi.iter().copied().chain(sol.u[k].iter().copied()),
                );
            }
            let g = &map.gamma * &xi + &map.gamma0;
            for (local, global) in self.knot_variables(k) {
                self.x[global] = g[local];
            }
            // Bound multipliers.
            if k < n {
                for a in 0..na {
                    self.z[l.u(k) + a] = sol.z_u[k][a];
                }
            }
            let mut r = 0;
            for (local, global) in self.knot_variables(k) {
                if !(is_finite_bound(self.lb[global]) || is_finite_bound(self.ub[global])) {
                    continue;
                }
                let is_u = k < n && local >= 3 * nv && local < 3 * nv + na;
                if !is_u {
                    self.z[global] = sol.z_g[k][r] / maps[k].row_scales[r];
                    r += 1;
                }
            }
            let _ = qp;
        }
        // w = P x + q + z; the multipliers solve Aᵀ y = −w. They are taken stage by stage from
        // the reduced problem's costates (no recursion, which would be unstable): the dynamics
        // rows satisfy N_kᵀ y_D = −[π^y_{k+1}; w_λ] (N_k = [E_{y+} | ∂/∂λ], the matrix that gave
        // y_{k+1} and λ_k), then the stationarity in a_k gives y_V, in v_{k+1} gives y_Q, and in
        // q_{k+1} gives y_L (least squares, consistent).
        let mut w = self.qp_q.clone();
        self.qp_p.sym_upper_mul_add(&self.x, &mut w);
        for (wi, zi) in w.iter_mut().zip(&self.z) {
            *wi += zi;
        }
        let nz = self.nz;
        let mut yd = Vec::with_capacity(n);
        let mut yv = Vec::with_capacity(n);
        for k in 0..n {
            let b = &self.blocks[k];
            let wl = DVector::from_fn(nc, |i, _| w[l.lambda(k) + i]);
            let mut rhs = DVector::zeros(nv);
            rhs.rows_mut(0, nz).copy_from(&(-sol.pi[k].rows(0, nz)));
            rhs.rows_mut(nz, nc).copy_from(&(-wl));
            let y = maps[k].n_lu_t_solve(&rhs).ok_or_else(|| QpError::Backend {
                backend: "riccati",
                detail: format!("stage {k}: multiplier system singular"),
            })?;
            let wa = DVector::from_fn(nv, |i, _| w[l.a(k) + i]);
            let v = (-wa - b.da.tr_mul(&y)).component_div(&b.va);
            yd.push(y);
            yv.push(v);
        }
        let mut yq = Vec::with_capacity(n);
        for k in 0..n {
            let b = &self.blocks[k];
            let mut rho =
                DVector::from_fn(nv, |i, _| -w[l.v(k + 1) + i]) - b.vv1.component_mul(&yv[k]);
            if k + 1 < n {
                let bn = &self.blocks[k + 1];
                rho -= bn.vv0.component_mul(&yv[k + 1]) + bn.dv.tr_mul(&yd[k + 1]);
            }
            yq.push(rho.component_div(&b.qv1));
        }
        for k in 0..n {
            let b = &self.blocks[k];
            let mut rho =
                DVector::from_fn(nv, |i, _| -w[l.q(k + 1) + i]) - b.qq1.component_mul(&yq[k]);
            if k + 1 < n {
                let bn = &self.blocks[k + 1];
                rho -= bn.qq0.component_mul(&yq[k + 1]) + bn.dq.tr_mul(&yd[k + 1]);
            }
            let yl = if nc > 0 {
                let lq = &b.lq;
                (lq * lq.transpose()).cholesky().map(|c| c.solve(&(lq * &rho))).ok_or_else(
                    || QpError::Backend {
                        backend: "riccati",
                        detail: format!("stage {k}: loop rows rank deficient"),
                    },
                )?
            } else {
                DVector::zeros(0)
            };
            let r0 = l.dyn_row(k);
            for i in 0..nv {
                self.y[r0 + i] = yd[k][i];
                self.y[r0 + nv + i] = yv[k][i];
                self.y[r0 + 2 * nv + i] = yq[k][i];
            }
            for i in 0..nc {
                self.y[r0 + 3 * nv + i] = yl[i];
            }
        }
        Ok(())
    }
}

impl QpSolver for OcpQpSolver {
    fn setup(_qp: &SparseQp, _settings: &QpSettings) -> Result<Self, QpError>
    where
        Self: Sized,
    {
        Err(QpError::Backend {
            backend: "riccati",
            detail: "needs the transcription's layout: build it with OcpQpSolver::new".into(),
        })
    }

    fn update_values(&mut self, qp: &SparseQp) -> Result<(), QpError> {
        self.load(qp)
    }

    fn solve(&mut self) -> QpStatus {
        let t = Instant::now();
        let result = self.reduce().and_then(|(qp, maps)| {
            let t1 = Instant::now();
            let (sol, status, _info) = solve_ocp_qp(&qp, &self.settings);
            let t2 = Instant::now();
            self.info.iterations = sol.iterations as u32;
            self.recover(&qp, &maps, &sol)?;
            if std::env::var("HT_QP_TIMING").is_ok() {
                eprintln!(
                    "riccati backend: reduce {:.3} s, ipm {:.3} s, recover {:.3} s",
                    (t1 - t).as_secs_f64(),
                    (t2 - t1).as_secs_f64(),
                    t2.elapsed().as_secs_f64()
                );
            }
            Ok(status)
        });
        self.info.solve_time = t.elapsed().as_secs_f64();
        match result {
            Ok(IpmStatus::Solved) => QpStatus::Solved,
            Ok(IpmStatus::MaxIterations) => QpStatus::MaxIterations,
            Ok(IpmStatus::NumericalError) | Err(_) => QpStatus::NumericalError,
        }
    }

    fn solution(&self) -> QpSolution<'_> {
        QpSolution { x: &self.x, y: &self.y, z: &self.z }
    }

    fn info(&self) -> QpInfo {
        self.info
    }

    fn name(&self) -> &'static str {
        "riccati"
    }
}
