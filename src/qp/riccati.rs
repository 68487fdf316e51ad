//! Square-root Riccati factorization and solves for the Newton systems of the OCP interior-point
//! method ([`super::ocp_ipm`]).
//!
//! The entry point here is [`Riccati`]: [`Riccati::factorize`] once per interior-point iteration,
//! then any number of [`Riccati::solve`] calls (predictor, corrector, refinement sweeps).
//!
//! Stage k works in `ξ_k = [u_k; x_k]`. With `V_{k+1} = L_{k+1} L_{k+1}ᵀ`, the stage matrix
//!
//! ```text
//!   M_k = [[R, S], [Sᵀ, Q]] + G_kᵀ Σ_k G_k + T_kᵀ T_k,    T_k = L_{k+1}ᵀ [B A]
//! ```
//!
//! is factored in place by Cholesky, `M_k = [[Lr, 0], [Ls, Lv]] [[Lr, 0], [Ls, Lv]]ᵀ`; `Lv` is
//! the factor `L_k` of the next cost-to-go Hessian, so `V_k` stays positive semidefinite in
//! floating point and neither `V_k` nor the feedback `K_k = −Lr⁻ᵀ Lsᵀ` is ever formed. Barrier
//! rows with few nonzeros (box bounds) are added entry by entry; the other rows enter as one
//! product `WᵀW` with `W = Σ^{1/2} G`. Both `WᵀW` and `T_kᵀ T_k` are formed on the lower
//! triangle only (faer's triangular matmul) and factored by faer's Cholesky. The dynamics
//! `[B A]` are split ([`StageDynamics`]) into selection rows (the shifted states of the reduced
//! transcription: `x_{k+1}` copies part of `x_k`) and dense rows, so `T_k` and the products with
//! `[B A]` cost only the dense rows.

use super::ocp_qp::OcpQp;
use faer::{Accum, MatMut, MatRef, Par};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::cell::Cell;
use std::time::Instant;

/// What the Riccati recursion did on the calling thread since the last
/// [`reset_riccati_counters`]: a profile of the interior point's linear algebra (the bench
/// `benches/mpc.rs` turns it into GFLOP/s).
///
/// Flops count one multiply-add as 2 and follow the kernels as executed on the actual stage
/// dimensions (the dense rows of `[B A]` and of the inequalities, the selection rows, the
/// sparse bound rows): per stage `2·nx⁺·n_d·d` for `T = Lᵀ[B A]`, `nx⁺·d(d+1)` for `TᵀT`,
/// `n_w·d(d+1)` for `WᵀW`, `d³/3` for the Cholesky factorization (d = nu + nx, nx⁺ the next
/// state, n_d the dense dynamics rows, n_w the groups of dense inequality rows,
/// `StageRows::dense_groups`), and the triangular and
/// dynamics products of each solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RiccatiCounters {
    /// Factorizations (one per interior-point iteration, plus the start).
    pub factorizations: u64,
    /// Solves with a factorization (predictor, corrector, refinement sweeps).
    pub solves: u64,
    /// Floating-point operations of the factorizations.
    pub factorization_flops: f64,
    /// Floating-point operations of the solves.
    pub solve_flops: f64,
    /// Wall time in the factorizations (s).
    pub factorization_time: f64,
    /// Wall time in the solves (s).
    pub solve_time: f64,
    /// Flops per second of the fastest factorization (the least disturbed on a loaded machine).
    pub fastest_factorization_rate: f64,
}

impl RiccatiCounters {
    /// The counters of `self` and `other` together (the counts, flops and times summed, the
    /// fastest rate the larger): the work of two threads.
    pub fn merge(&self, other: &Self) -> Self {
        Self {
            factorizations: self.factorizations + other.factorizations,
            solves: self.solves + other.solves,
            factorization_flops: self.factorization_flops + other.factorization_flops,
            solve_flops: self.solve_flops + other.solve_flops,
            factorization_time: self.factorization_time + other.factorization_time,
            solve_time: self.solve_time + other.solve_time,
            fastest_factorization_rate: self
                .fastest_factorization_rate
                .max(other.fastest_factorization_rate),
        }
    }

    /// All flops per second of wall time in the recursion (0 before any work).
    pub fn flops_per_second(&self) -> f64 {
        let t = self.factorization_time + self.solve_time;
        if t > 0.0 {
            (self.factorization_flops + self.solve_flops) / t
        } else {
            0.0
        }
    }
}

thread_local! {
    static COUNTERS: Cell<RiccatiCounters> = const { Cell::new(RiccatiCounters {
        factorizations: 0,
        solves: 0,
        factorization_flops: 0.0,
        solve_flops: 0.0,
        factorization_time: 0.0,
        solve_time: 0.0,
        fastest_factorization_rate: 0.0,
    }) };
}

/// The Riccati counters of the calling thread.
pub fn riccati_counters() -> RiccatiCounters {
    COUNTERS.with(Cell::get)
}

/// Sets the calling thread's Riccati counters to zero.
pub fn reset_riccati_counters() {
    COUNTERS.with(|c| c.set(RiccatiCounters::default()));
}

fn count(update: impl FnOnce(&mut RiccatiCounters)) {
    COUNTERS.with(|c| {
        let mut v = c.get();
        update(&mut v);
        c.set(v);
    });
}

/// Inequality rows of one stage in the stage variables `ξ = [u; x]`, split by structure.
#[derive(Clone, Debug)]
pub(crate) struct StageRows {
    /// Rows with few nonzeros (box bounds, finite-difference rows): (row index among the stage's
    /// inequalities, its nonzeros as (column in ξ, value)).
    pub sparse: Vec<(usize, Vec<(usize, f64)>)>,
    /// Indices of the other rows.
    pub dense: Vec<usize>,
    /// Coefficients of the other rows (`dense.len()` × (nu + nx)).
    pub g_dense: DMatrix<f64>,
    /// First column in which a dense row has a nonzero (the rows of state bounds leave the
    /// controls' columns empty): `WᵀW` is formed on the trailing columns only.
    pub dense_col0: usize,
    /// The dense rows grouped by coefficients: consecutive entries of `dense` whose rows are
    /// equal up to sign (the upper and lower bound of one general row) share a group, given as
    /// its first position in `dense` and its length. A group enters `WᵀW` once, as
    /// `(Σ σ) g gᵀ`, so a two-sided bound costs the product one row, not two.
    pub dense_groups: Vec<(usize, usize)>,
    /// Number of rows.
    pub rows: usize,
}

impl StageRows {
    /// The rows of a stage with `sparse_rows` (rows 0.. of the stage, each with its nonzeros)
    /// followed by `n_general` rows `offset..` whose coefficient in column j is `coef(i, j)`,
    /// split by structure: rows with at most `max(2, cols / 8)` nonzeros are kept
    /// sparse.
    pub fn from_parts(
        sparse_rows: Vec<Vec<(usize, f64)>>,
        n_general: usize,
        offset: usize,
        cols: usize,
        coef: impl Fn(usize, usize) -> f64,
    ) -> Self {
        let limit = (cols / 8).max(2);
        let mut sparse: Vec<(usize, Vec<(usize, f64)>)> =
            sparse_rows.into_iter().enumerate().filter(|(_, r)| !r.is_empty()).collect();
        let mut dense = Vec::new();
        // Each general row once: its coefficients into a row buffer, then either its nonzeros
        // (a sparse row) or the whole row (a dense one, copied into `g_dense` below).
        let mut dense_values: Vec<f64> = Vec::new();
        let mut row = vec![0.0; cols];
        for i in 0..n_general {
            for (j, v) in row.iter_mut().enumerate() {
                *v = coef(i, j);
            }
            let nnz = row.iter().filter(|&&v| v != 0.0).count();
            if nnz <= limit {
                if nnz > 0 {
                    let nz = row.iter().enumerate().filter(|(_, &v)| v != 0.0);
                    sparse.push((offset + i, nz.map(|(j, &v)| (j, v)).collect()));
                }
            } else {
                dense.push(i);
                dense_values.extend_from_slice(&row);
            }
        }
        let g_dense = DMatrix::from_fn(dense.len(), cols, |i, j| dense_values[i * cols + j]);
        let dense_col0 = (0..cols).find(|&j| g_dense.column(j).iter().any(|&v| v != 0.0));
        let dense_col0 = dense_col0.unwrap_or(cols);
        let dense = dense.into_iter().map(|i| offset + i).collect();
        let dense_groups = Self::groups(&g_dense);
        Self { sparse, dense, g_dense, dense_col0, dense_groups, rows: offset + n_general }
    }

    /// Consecutive rows of `g` equal up to sign, as (first row, length) ([`Self::dense_groups`]).
    fn groups(g: &DMatrix<f64>) -> Vec<(usize, usize)> {
        let same =
            |a: usize, b: usize, sign: f64| (0..g.ncols()).all(|j| g[(a, j)] == sign * g[(b, j)]);
        let mut groups: Vec<(usize, usize)> = Vec::with_capacity(g.nrows());
        for i in 0..g.nrows() {
            match groups.last_mut() {
                Some((first, len)) if same(i, *first, 1.0) || same(i, *first, -1.0) => *len += 1,
                _ => groups.push((i, 1)),
            }
        }
        groups
    }

    /// `G [u; x]` (`u` empty on the last stage).
    pub fn mul(&self, u: &DVector<f64>, x: &DVector<f64>) -> DVector<f64> {
        let mut out = DVector::zeros(self.rows);
        let nu = u.len();
        for (r, row) in &self.sparse {
            out[*r] = row.iter().map(|&(j, v)| v * if j < nu { u[j] } else { x[j - nu] }).sum();
        }
        if !self.dense.is_empty() {
            let gd = &self.g_dense;
            let nd = self.dense.len();
            let mut t = DVector::zeros(nd);
            if nu > self.dense_col0 {
                t.gemv(1.0, &gd.columns(0, nu), u, 0.0);
            }
            t.gemv(1.0, &gd.columns(nu, x.len()), x, 1.0);
            for (i, &r) in self.dense.iter().enumerate() {
                out[r] = t[i];
            }
        }
        out
    }

    /// `(Guᵀ z, Gxᵀ z)` for a stage with `nu` controls and `nx` states.
    pub fn tr_mul(&self, z: &DVector<f64>, nu: usize, nx: usize) -> (DVector<f64>, DVector<f64>) {
        let mut ou = DVector::zeros(nu);
        let mut ox = DVector::zeros(nx);
        for (r, row) in &self.sparse {
            let zr = z[*r];
            for &(j, v) in row {
                if j < nu {
                    ou[j] += v * zr;
                } else {
                    ox[j - nu] += v * zr;
                }
            }
        }
        if !self.dense.is_empty() {
            let zd = DVector::from_fn(self.dense.len(), |i, _| z[self.dense[i]]);
            let gd = &self.g_dense;
            let r = gd.nrows();
            let a = gd.as_slice();
            for j in self.dense_col0.min(nu)..nu {
                ou[j] += dot(&a[j * r..(j + 1) * r], zd.as_slice());
            }
            for j in 0..nx {
                ox[j] += dot(&a[(nu + j) * r..(nu + j + 1) * r], zd.as_slice());
            }
        }
        (ou, ox)
    }
}

/// The dynamics matrix `[B A]` of one stage (rows: next state, columns: `ξ = [u; x]`), split
/// into selection rows (a single entry 1: the next state copies a current one, as the shifted
/// states of a multistep integrator do) and the other rows, kept dense.
#[derive(Clone, Debug)]
pub(crate) struct StageDynamics {
    /// (row, column) of every selection row.
    sel: Vec<(usize, usize)>,
    /// Indices of the dense rows.
    dense_rows: Vec<usize>,
    /// The dense rows (`dense_rows.len()` × (nu + nx)).
    dense: DMatrix<f64>,
    rows: usize,
}

impl StageDynamics {
    /// Splits `ba` (nx_next × (nu + nx)).
    pub fn new(ba: &DMatrix<f64>) -> Self {
        let mut sel = Vec::new();
        let mut dense_rows = Vec::new();
        for r in 0..ba.nrows() {
            let mut nz = (0..ba.ncols()).filter(|&j| ba[(r, j)] != 0.0);
            match (nz.next(), nz.next()) {
                (Some(j), None) if ba[(r, j)] == 1.0 => sel.push((r, j)),
                _ => dense_rows.push(r),
            }
        }
        let dense = DMatrix::from_fn(dense_rows.len(), ba.ncols(), |i, j| ba[(dense_rows[i], j)]);
        Self { sel, dense_rows, dense, rows: ba.nrows() }
    }

    /// Number of selection rows.
    #[cfg(test)]
    pub fn selection_rows(&self) -> usize {
        self.sel.len()
    }

    /// `out = [B A] ξ + c`.
    pub fn mul_add(&self, xi: &[f64], c: &[f64], out: &mut [f64]) {
        out.copy_from_slice(c);
        let (nd, d) = self.dense.shape();
        let a = self.dense.as_slice();
        let mut t = vec![0.0; nd];
        for (j, &x) in xi.iter().enumerate().take(d) {
            if x != 0.0 {
                for (ti, aij) in t.iter_mut().zip(&a[j * nd..(j + 1) * nd]) {
                    *ti += aij * x;
                }
            }
        }
        for (i, &r) in self.dense_rows.iter().enumerate() {
            out[r] += t[i];
        }
        for &(r, j) in &self.sel {
            out[r] += xi[j];
        }
    }

    /// `out += [B A]ᵀ w`.
    pub fn tr_mul_add(&self, w: &[f64], out: &mut [f64]) {
        let nd = self.dense_rows.len();
        if nd > 0 {
            let wd: Vec<f64> = self.dense_rows.iter().map(|&r| w[r]).collect();
            let a = self.dense.as_slice();
            for (j, o) in out.iter_mut().enumerate().take(self.dense.ncols()) {
                *o += dot(&a[j * nd..(j + 1) * nd], &wd);
            }
        }
        for &(r, j) in &self.sel {
            out[j] += w[r];
        }
    }

    /// `T = Lᵀ [B A]` for the lower-triangular `l` (rows × rows): the dense rows by one matrix
    /// product, each selection row (r, j) adds row r of `L` to column j.
    fn lt_mul(&self, l: MatRef<'_, f64>, t: &mut DMatrix<f64>, scratch: &mut DMatrix<f64>) {
        let nd = self.dense_rows.len();
        let nx = self.rows;
        if scratch.shape() != (nd, nx) {
            *scratch = DMatrix::zeros(nd, nx);
        }
        for (i, &r) in self.dense_rows.iter().enumerate() {
            for c in 0..nx {
                scratch[(i, c)] = if c <= r { l[(r, c)] } else { 0.0 };
            }
        }
        faer::linalg::matmul::matmul(
            view_mut(t),
            Accum::Replace,
            view(scratch).transpose(),
            view(&self.dense),
            1.0,
            Par::Seq,
        );
        for &(r, j) in &self.sel {
            for c in 0..=r {
                t[(c, j)] += l[(r, c)];
            }
        }
    }
}

/// Riccati factorization workspace of one [`OcpQp`] (sizes fixed at construction).
pub(crate) struct Riccati {
    nu: Vec<usize>,
    nx: Vec<usize>,
    /// Stage matrices; after [`Riccati::factorize`] their lower Cholesky factors.
    m: Vec<DMatrix<f64>>,
    /// `[[R, S], [Sᵀ, Q]]` per stage (symmetrized).
    h: Vec<DMatrix<f64>>,
    /// `[B A]` per stage k < N.
    ba: Vec<StageDynamics>,
    /// Rows of `L_{k+1}` for the dense rows of `[B A]` (scratch of the factorization).
    l_rows: DMatrix<f64>,
    /// `L_{k+1}ᵀ [B A]` per stage k < N.
    t: Vec<DMatrix<f64>>,
    /// `Σ^{1/2} G` of the dense rows per stage, from their first nonzero column
    /// ([`StageRows::dense_col0`]) on.
    w: Vec<DMatrix<f64>>,
    /// Copy of a stage matrix for a retry with a diagonal shift.
    backup: Vec<f64>,
    /// Scratch memory of the Cholesky factorizations.
    chol_stack: faer::dyn_stack::MemBuffer,
    /// Largest relative diagonal shift of the last factorization.
    pub reg: f64,
}

fn view(m: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

fn view_mut(m: &mut DMatrix<f64>) -> MatMut<'_, f64> {
    let (r, c) = m.shape();
    MatMut::from_column_major_slice_mut(m.as_mut_slice(), r, c)
}

/// `M += Xᵀ X` on the lower triangle of `M` only (the Cholesky factorization reads no more).
fn syrk_lower(m: MatMut<'_, f64>, x: MatRef<'_, f64>) {
    use faer::linalg::matmul::triangular::{matmul, BlockStructure};
    matmul(
        m,
        BlockStructure::TriangularLower,
        Accum::Add,
        x.transpose(),
        BlockStructure::Rectangular,
        x,
        BlockStructure::Rectangular,
        1.0,
        Par::Seq,
    );
}

/// `aᵀ b` with four independent accumulators (vectorizes, unlike a plain `sum`).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut acc = [0.0f64; 4];
    for (x, y) in ca.zip(cb) {
        for i in 0..4 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// `out += Mᵀ v` (column dot products).
pub(crate) fn tr_mul_add(m: &DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    let r = m.nrows();
    let a = m.as_slice();
    for (j, o) in out.iter_mut().enumerate().take(m.ncols()) {
        *o += dot(&a[j * r..(j + 1) * r], v);
    }
}

/// `Mᵀ v`.
pub(crate) fn tr_mul(m: &DMatrix<f64>, v: &DVector<f64>) -> DVector<f64> {
    let mut out = DVector::zeros(m.ncols());
    tr_mul_add(m, v.as_slice(), out.as_mut_slice());
    out
}

/// In-place lower Cholesky factor of the column-major n × n matrix `a` (lower triangle read,
/// upper triangle zeroed) by faer's blocked factorization; false if a pivot is not positive.
/// `stack` is scratch memory of at least [`cholesky_scratch`]`(n)`.
fn cholesky_in_place(a: &mut [f64], n: usize, stack: &mut faer::dyn_stack::MemBuffer) -> bool {
    let m = MatMut::from_column_major_slice_mut(a, n, n);
    let ok = faer::linalg::cholesky::llt::factor::cholesky_in_place(
        m,
        Default::default(),
        Par::Seq,
        faer::dyn_stack::MemStack::new(stack),
        Default::default(),
    )
    .is_ok();
    if ok {
        for j in 1..n {
            a[j * n..j * n + j].fill(0.0);
        }
        ok && (0..n).all(|j| a[j * n + j].is_finite())
    } else {
        false
    }
}

/// Scratch size of [`cholesky_in_place`] for an n × n matrix.
fn cholesky_scratch(n: usize) -> faer::dyn_stack::StackReq {
    faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
        n,
        Par::Seq,
        Default::default(),
    )
}

/// `out = Lᵀ x` for the lower-triangular block of `a` (leading dimension `ld`) at `(o, o)`.
fn lt_mul(a: &[f64], ld: usize, o: usize, x: &[f64], out: &mut [f64]) {
    let n = x.len();
    for j in 0..n {
        let col = &a[(o + j) * ld + o + j..(o + j) * ld + o + n];
        out[j] = dot(col, &x[j..]);
    }
}

/// `out += L y` for the lower-triangular block at `(o, o)`.
fn l_mul_add(a: &[f64], ld: usize, o: usize, y: &[f64], out: &mut [f64]) {
    let n = y.len();
    for j in 0..n {
        let col = &a[(o + j) * ld + o + j..(o + j) * ld + o + n];
        let yj = y[j];
        for (r, l) in out[j..].iter_mut().zip(col) {
            *r += l * yj;
        }
    }
}

/// Solves `L z = r` in place (`r` becomes `z`) for the lower-triangular block at `(0, 0)`.
fn l_solve(a: &[f64], ld: usize, r: &mut [f64]) {
    let n = r.len();
    for j in 0..n {
        let col = &a[j * ld + j..j * ld + n];
        let zj = r[j] / col[0];
        r[j] = zj;
        for (x, l) in r[j + 1..].iter_mut().zip(&col[1..]) {
            *x -= l * zj;
        }
    }
}

/// Solves `Lᵀ z = y` in place for the lower-triangular block at `(0, 0)`.
fn lt_solve(a: &[f64], ld: usize, y: &mut [f64]) {
    let n = y.len();
    for j in (0..n).rev() {
        let col = &a[j * ld + j..j * ld + n];
        let s = dot(&col[1..], &y[j + 1..]);
        y[j] = (y[j] - s) / col[0];
    }
}

impl Riccati {
    /// Workspaces and the constant stage data of `qp`.
    pub fn new(qp: &OcpQp, rows: &[StageRows]) -> Self {
        let n = qp.horizon();
        let mut s = Self {
            nu: Vec::with_capacity(n + 1),
            nx: Vec::with_capacity(n + 1),
            m: Vec::with_capacity(n + 1),
            h: Vec::with_capacity(n + 1),
            ba: Vec::with_capacity(n),
            l_rows: DMatrix::zeros(0, 0),
            t: Vec::with_capacity(n),
            w: Vec::with_capacity(n + 1),
            backup: Vec::new(),
            chol_stack: faer::dyn_stack::MemBuffer::new(faer::dyn_stack::StackReq::EMPTY),
            reg: 0.0,
        };
        for (k, st) in qp.stages.iter().enumerate() {
            let (nx, nu) = (st.nx(), if k < n { st.nu() } else { 0 });
            let d = nu + nx;
            let mut h = DMatrix::zeros(d, d);
            h.view_mut((0, 0), (nu, nu)).copy_from(&st.r_mat.view((0, 0), (nu, nu)));
            if nu > 0 {
                h.view_mut((0, nu), (nu, nx)).copy_from(&st.s_mat);
                h.view_mut((nu, 0), (nx, nu)).copy_from(&st.s_mat.transpose());
            }
            h.view_mut((nu, nu), (nx, nx)).copy_from(&st.q_mat);
            let h = (&h + h.transpose()) * 0.5;
            if k < n {
                let nxn = st.a.nrows();
                let mut ba = DMatrix::zeros(nxn, d);
                ba.view_mut((0, 0), (nxn, nu)).copy_from(&st.b);
                ba.view_mut((0, nu), (nxn, nx)).copy_from(&st.a);
                s.ba.push(StageDynamics::new(&ba));
                s.t.push(DMatrix::zeros(nxn, d));
            }
            s.m.push(DMatrix::zeros(d, d));
            s.h.push(h);
            s.w.push(DMatrix::zeros(rows[k].dense_groups.len(), d - rows[k].dense_col0.min(d)));
            s.nu.push(nu);
            s.nx.push(nx);
        }
        let dmax = s.nu.iter().zip(&s.nx).map(|(a, b)| a + b).max().unwrap_or(0);
        s.chol_stack = faer::dyn_stack::MemBuffer::new(cholesky_scratch(dmax));
        s
    }

    /// Factors the Newton system with barrier weights `sigma` (per stage, per inequality row; none
    /// for the plain equality-constrained LQ problem) and the relative control shift `r_shift`
    /// (`R_ii += r_shift (1 + |R_ii|)`). False if a stage matrix cannot be factored even with a
    /// large diagonal shift.
    pub fn factorize(
        &mut self,
        rows: &[StageRows],
        sigma: Option<&[DVector<f64>]>,
        r_shift: f64,
    ) -> bool {
        let start = Instant::now();
        let ok = self.factorize_stages(rows, sigma, r_shift);
        let flops = self.factorization_flops(rows, sigma.is_some());
        let time = start.elapsed().as_secs_f64();
        count(|c| {
            c.factorizations += 1;
            c.factorization_flops += flops;
            c.factorization_time += time;
            if time > 0.0 {
                c.fastest_factorization_rate = c.fastest_factorization_rate.max(flops / time);
            }
        });
        ok
    }

    /// Flops of one [`Riccati::factorize`] (see [`RiccatiCounters`]); `barrier`: with the
    /// inequality rows' weights.
    fn factorization_flops(&self, rows: &[StageRows], barrier: bool) -> f64 {
        let n = self.m.len() - 1;
        (0..=n)
            .map(|k| {
                let d = (self.nu[k] + self.nx[k]) as f64;
                let mut f = d * d * d / 3.0 + d * d / 2.0;
                if barrier {
                    let rk = &rows[k];
                    let sparse: usize = rk.sparse.iter().map(|(_, r)| 3 * r.len() * r.len()).sum();
                    let nw = rk.dense_groups.len() as f64;
                    let dw = d - (rk.dense_col0 as f64).min(d);
                    f += sparse as f64 + nw * dw + nw * dw * (dw + 1.0);
                }
                if k < n {
                    let nxn = self.nx[k + 1] as f64;
                    let ba = &self.ba[k];
                    let nd = ba.dense_rows.len() as f64;
                    let sel: usize = ba.sel.iter().map(|&(r, _)| r + 1).sum();
                    f += 2.0 * nxn * nd * d + sel as f64 + nxn * d * (d + 1.0);
                }
                f
            })
            .sum()
    }

    /// Flops of one [`Riccati::solve`] (see [`RiccatiCounters`]).
    fn solve_flops(&self) -> f64 {
        let n = self.m.len() - 1;
        (0..n)
            .map(|k| {
                let (nu, nx) = (self.nu[k] as f64, self.nx[k] as f64);
                let nxn = self.nx[k + 1] as f64;
                let ba = &self.ba[k];
                let nd = ba.dense_rows.len() as f64;
                let sel = ba.sel.len() as f64;
                // Backward: L Lᵀ c (2 nx⁺²), [B A]ᵀ w, Lr⁻¹, v update; forward: Lsᵀ x, Lr⁻ᵀ,
                // [B A] ξ, L Lᵀ x.
                4.0 * nxn * nxn + 4.0 * nd * (nu + nx) + 2.0 * sel + 2.0 * nu * nu + 4.0 * nu * nx
            })
            .sum()
    }

    /// [`Riccati::factorize`] without the counters.
    fn factorize_stages(
        &mut self,
        rows: &[StageRows],
        sigma: Option<&[DVector<f64>]>,
        r_shift: f64,
    ) -> bool {
        let n = self.m.len() - 1;
        self.reg = 0.0;
        // Stage matrices without the cost-to-go term: independent per stage, built in parallel.
        let (h, nus) = (&self.h, &self.nu);
        self.m.par_iter_mut().zip(self.w.par_iter_mut()).enumerate().for_each(|(k, (mk, w))| {
            let (nu, d) = (nus[k], h[k].nrows());
            mk.copy_from(&h[k]);
            for i in 0..nu {
                mk[(i, i)] += r_shift * (1.0 + h[k][(i, i)].abs());
            }
            if let Some(sig) = sigma {
                let sig = &sig[k];
                let rk = &rows[k];
                for (r, row) in &rk.sparse {
                    let sr = sig[*r];
                    for &(a, va) in row {
                        for &(b, vb) in row {
                            mk[(a, b)] += sr * va * vb;
                        }
                    }
                }
                if !rk.dense.is_empty() {
                    // Only the columns from `dense_col0` on: the others are zero in every row.
                    // One row per group of equal rows: (Σ σ)^{1/2} times their coefficients.
                    let c0 = rk.dense_col0.min(d);
                    let nd = rk.dense.len();
                    let ng = rk.dense_groups.len();
                    let g = rk.g_dense.as_slice();
                    let sq: Vec<f64> = rk
                        .dense_groups
                        .iter()
                        .map(|&(i0, len)| rk.dense[i0..i0 + len].iter().map(|&r| sig[r]).sum())
                        .map(f64::sqrt)
                        .collect();
                    let ws = w.as_mut_slice();
                    for j in c0..d {
                        let (gj, wj) = (&g[j * nd..(j + 1) * nd], &mut ws[(j - c0) * ng..]);
                        for ((wi, &(i0, _)), si) in wj.iter_mut().zip(&rk.dense_groups).zip(&sq) {
                            *wi = si * gj[i0];
                        }
                    }
                    let wv = view(w);
                    syrk_lower(view_mut(mk).submatrix_mut(c0, c0, d - c0, d - c0), wv);
                }
            }
        });
        for k in (0..=n).rev() {
            let d = self.nu[k] + self.nx[k];
            let (head, tail) = self.m.split_at_mut(k + 1);
            let mk = &mut head[k];
            if k < n {
                let next = &tail[0];
                let (nun, nxn) = (self.nu[k + 1], self.nx[k + 1]);
                let lv = view(next).submatrix(nun, nun, nxn, nxn);
                let tk = &mut self.t[k];
                self.ba[k].lt_mul(lv, tk, &mut self.l_rows);
                let tv = view(tk);
                syrk_lower(view_mut(mk), tv);
            }
            // Cholesky, with a diagonal shift relative to each diagonal entry on failure.
            self.backup.clear();
            self.backup.extend_from_slice(mk.as_slice());
            let scale = (0..d).fold(0.0f64, |a, i| a.max(mk[(i, i)].abs())).max(1e-300);
            let mut reg = 0.0;
            while !cholesky_in_place(mk.as_mut_slice(), d, &mut self.chol_stack) {
                reg = if reg == 0.0 { 1e-13 } else { reg * 100.0 };
                if reg > 1e6 {
                    return false;
                }
                mk.as_mut_slice().copy_from_slice(&self.backup);
                for i in 0..d {
                    let di = mk[(i, i)].abs().max(1e-10 * scale);
                    mk[(i, i)] += reg * di;
                }
            }
            self.reg = self.reg.max(reg);
        }
        true
    }

    /// The dynamics `[B A]` of stage `k < N`, split by structure.
    pub fn dynamics(&self, k: usize) -> &StageDynamics {
        &self.ba[k]
    }

    /// Solves the LQ problem of the last factorization with gradients `(gx, gu)` and dynamics
    /// residuals `c` (`Δx_{k+1} = A Δx_k + B Δu_k + c_k`, `Δx_0 = 0`): returns (Δx, Δu, Δπ), Δπ_k
    /// the costate of `x_{k+1}`.
    #[allow(clippy::type_complexity)]
    pub fn solve(
        &self,
        gx: &[DVector<f64>],
        gu: &[DVector<f64>],
        c: &[DVector<f64>],
    ) -> (Vec<DVector<f64>>, Vec<DVector<f64>>, Vec<DVector<f64>>) {
        let start = Instant::now();
        let out = self.solve_stages(gx, gu, c);
        let (flops, time) = (self.solve_flops(), start.elapsed().as_secs_f64());
        count(|c| {
            c.solves += 1;
            c.solve_flops += flops;
            c.solve_time += time;
        });
        out
    }

    /// [`Riccati::solve`] without the counters.
    #[allow(clippy::type_complexity)]
    fn solve_stages(
        &self,
        gx: &[DVector<f64>],
        gu: &[DVector<f64>],
        c: &[DVector<f64>],
    ) -> (Vec<DVector<f64>>, Vec<DVector<f64>>, Vec<DVector<f64>>) {
        let n = self.m.len() - 1;
        let mut vv: Vec<DVector<f64>> = Vec::with_capacity(n + 1);
        vv.resize(n + 1, DVector::zeros(0));
        vv[n] = gx[n].clone();
        let mut tt: Vec<DVector<f64>> = Vec::with_capacity(n);
        tt.resize(n, DVector::zeros(0));
        let mut tmp = Vec::new();
        for k in (0..n).rev() {
            let (nu, nx, d) = (self.nu[k], self.nx[k], self.nu[k] + self.nx[k]);
            let (nun, nxn) = (self.nu[k + 1], self.nx[k + 1]);
            let next = self.m[k + 1].as_slice();
            let ldn = nun + nxn;
            // w = L Lᵀ c + v_{k+1}.
            tmp.resize(nxn, 0.0);
            lt_mul(next, ldn, nun, c[k].as_slice(), &mut tmp);
            let mut w = vv[k + 1].clone();
            l_mul_add(next, ldn, nun, &tmp, w.as_mut_slice());
            // [r̂; ŝ] = [gu; gx] + [B A]ᵀ w.
            let mut rs = DVector::zeros(d);
            rs.rows_mut(0, nu).copy_from(&gu[k]);
            rs.rows_mut(nu, nx).copy_from(&gx[k]);
            self.ba[k].tr_mul_add(w.as_slice(), rs.as_mut_slice());
            let mk = self.m[k].as_slice();
            // t = Lr⁻¹ r̂;  v_k = ŝ − Ls t.
            let mut t = rs.rows(0, nu).into_owned();
            l_solve(mk, d, t.as_mut_slice());
            let mut v = rs.rows(nu, nx).into_owned();
            for j in 0..nu {
                let col = &mk[j * d + nu..j * d + d];
                let tj = t[j];
                for (x, l) in v.iter_mut().zip(col) {
                    *x -= l * tj;
                }
            }
            vv[k] = v;
            tt[k] = t;
        }
        let mut dx = Vec::with_capacity(n + 1);
        dx.push(DVector::zeros(self.nx[0]));
        let mut du = Vec::with_capacity(n);
        let mut dpi = Vec::with_capacity(n);
        for k in 0..n {
            let (nu, nx, d) = (self.nu[k], self.nx[k], self.nu[k] + self.nx[k]);
            let mk = self.m[k].as_slice();
            // u = −Lr⁻ᵀ (Lsᵀ x + t).
            let x: &DVector<f64> = &dx[k];
            let mut u = tt[k].clone();
            for j in 0..nu {
                let col = &mk[j * d + nu..j * d + d];
                u[j] += dot(col, x.as_slice());
            }
            lt_solve(mk, d, u.as_mut_slice());
            u.neg_mut();
            let mut xi = DVector::zeros(d);
            xi.rows_mut(0, nu).copy_from(&u);
            xi.rows_mut(nu, nx).copy_from(x);
            let mut xn = DVector::zeros(c[k].len());
            self.ba[k].mul_add(xi.as_slice(), c[k].as_slice(), xn.as_mut_slice());
            // π_{k+1} = L Lᵀ x_{k+1} + v_{k+1}.
            let (nun, nxn) = (self.nu[k + 1], self.nx[k + 1]);
            let next = self.m[k + 1].as_slice();
            tmp.resize(nxn, 0.0);
            lt_mul(next, nun + nxn, nun, xn.as_slice(), &mut tmp);
            let mut p = vv[k + 1].clone();
            l_mul_add(next, nun + nxn, nun, &tmp, p.as_mut_slice());
            du.push(u);
            dpi.push(p);
            dx.push(xn);
        }
        (dx, du, dpi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two bounds of one general row (rows equal up to sign) form one group of the barrier
    /// product; a different row starts a new one.
    #[test]
    fn two_sided_rows_share_a_group() {
        let g = [
            [0.0, 1.0, -2.0, 3.0],
            [0.0, -1.0, 2.0, -3.0],
            [0.0, 3.0, 1.0, 1.0],
            [0.0, 1.0, -2.0, 3.0],
        ];
        let rows = StageRows::from_parts(vec![vec![(0, 1.0)]], 4, 1, 4, |i, j| g[i][j]);
        assert_eq!(rows.dense, vec![1, 2, 3, 4]);
        assert_eq!(rows.dense_col0, 1);
        assert_eq!(rows.dense_groups, vec![(0, 2), (2, 1), (3, 1)]);
    }
}
