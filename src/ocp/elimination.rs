//! The exact elimination of the transcription's linearized equality rows to minimal stage
//! coordinates, shared by the SQP's QP backend ([`super::reduction`]) and the interior-point
//! KKT backend ([`super::kkt`]).
//!
//! The entry point here is [`Elimination::new`]: from the stage blocks of the Jacobian
//! ([`StageBlocks`], loaded through a [`BlockMap`]) it builds, per knot, the affine maps of all
//! variables in terms of `ξ_k = [X_k; w_k]`, `X_k = (y_k, y_{k−1})` (2 nz) and the stage's
//! controls `w_k = [u_k; e_k]` (`e_k` only with relaxed dynamics rows, see below):
//! - the loop rows `J_k δq_k = b` give `δq_k = Z_k y_k + p_k` (Z_k an orthonormal basis of the
//!   null space of the loop Jacobian, p_k the least-norm particular solution);
//! - the position integration gives `δv_k` from `δq_k, δq_{k−1}`, the velocity integration `δa_k`
//!   from `δv_{k+1}, δv_k`;
//! - the nv dynamics rows determine `y_{k+1}` and `δλ_k` together (`N_k = [E_{y+} | ∂/∂λ]` is
//!   square and regular), from `(y_k, y_{k−1}, w_k)`.
//!
//! The matrix part ([`KnotElimination`]: `Γ_k`, the reduced dynamics) depends on the Jacobian
//! only; the offsets ([`KnotOffset`]: `γ0_k`, `p_k`, the dynamics constants) on the right-hand
//! sides, so that one elimination serves every right-hand side of one linearization.
//!
//! **Relaxed dynamics rows:** with `relaxed = true` every dynamics row gets an elastic term,
//! `... + e_k = b` with `e_k ∈ R^nv` an extra control of the stage (the restoration phase of the
//! interior-point method and elastic QPs keep the stage structure this way).

use super::layout::Layout;
use super::relinearization::Relinearization;
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{MatMut, MatRef};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// Where a variable lives: (knot group, kind, index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Var {
    A(usize, usize),
    U(usize, usize),
    L(usize, usize),
    Q(usize, usize),
    V(usize, usize),
}

/// Which row: (stage, kind, index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Row {
    D(usize, usize),
    Vi(usize, usize),
    Qi(usize, usize),
    L(usize, usize),
}

/// The variable at index `j` of the transcription.
pub(crate) fn var_of(l: &Layout, j: usize) -> Var {
    let k = j / l.stage_vars;
    let o = j % l.stage_vars;
    if o < l.nv {
        Var::A(k, o)
    } else if o < l.nv + l.na {
        Var::U(k, o - l.nv)
    } else if o < l.nv + l.na + l.nc {
        Var::L(k, o - l.nv - l.na)
    } else if o < 2 * l.nv + l.na + l.nc {
        Var::Q(k + 1, o - l.nv - l.na - l.nc)
    } else {
        Var::V(k + 1, o - 2 * l.nv - l.na - l.nc)
    }
}

/// The row at index `r` of the transcription.
pub(crate) fn row_of(l: &Layout, r: usize) -> Row {
    let k = r / l.stage_rows;
    let o = r % l.stage_rows;
    if o < l.nv {
        Row::D(k, o)
    } else if o < 2 * l.nv {
        Row::Vi(k, o - l.nv)
    } else if o < 3 * l.nv {
        Row::Qi(k, o - 2 * l.nv)
    } else {
        Row::L(k, o - 3 * l.nv)
    }
}

/// `(knot group, local index)` of a variable, local order `[q, v, a, u, λ]`.
pub(crate) fn local_index(l: &Layout, v: Var) -> (usize, usize) {
    let (nv, na) = (l.nv, l.na);
    match v {
        Var::Q(k, i) => (k, i),
        Var::V(k, i) => (k, nv + i),
        Var::A(k, i) => (k, 2 * nv + i),
        Var::U(k, i) => (k, 3 * nv + i),
        Var::L(k, i) => (k, 3 * nv + na + i),
    }
}

/// Size of knot k's group: `3 nv + na + nc` for k < N, `2 nv` for k = N.
pub(crate) fn group_size(l: &Layout, k: usize) -> usize {
    if k < l.n {
        3 * l.nv + l.na + l.nc
    } else {
        2 * l.nv
    }
}

/// `(local index in the knot group, global variable)` of knot k's variables (q_0, v_0 are not
/// variables).
pub(crate) fn knot_variables(l: &Layout, k: usize) -> Vec<(usize, usize)> {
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

/// The constraint blocks of one stage k (its rows), with their right-hand sides `b`.
#[derive(Clone, Debug)]
pub(crate) struct StageBlocks {
    pub dq: DMatrix<f64>,
    pub dv: DMatrix<f64>,
    pub da: DMatrix<f64>,
    pub du: DMatrix<f64>,
    pub dl: DMatrix<f64>,
    pub va: DVector<f64>,
    pub vv1: DVector<f64>,
    pub vv0: DVector<f64>,
    pub qq1: DVector<f64>,
    pub qq0: DVector<f64>,
    pub qv1: DVector<f64>,
    pub lq: DMatrix<f64>,
    pub bd: DVector<f64>,
    pub bv: DVector<f64>,
    pub bq: DVector<f64>,
    pub bl: DVector<f64>,
}

impl StageBlocks {
    /// Zero blocks of a stage.
    pub fn zeros(nv: usize, na: usize, nc: usize) -> Self {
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

    /// Sets every matrix entry to zero (sizes unchanged).
    fn clear_matrices(&mut self) {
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
        ] {
            v.fill(0.0);
        }
    }

    /// Sets the right-hand sides of the stage's rows (stage-local row order) from `b`.
    fn set_rhs(&mut self, b: &[f64], nv: usize) {
        let nc = self.bl.len();
        self.bd.copy_from_slice(&b[..nv]);
        self.bv.copy_from_slice(&b[nv..2 * nv]);
        self.bq.copy_from_slice(&b[2 * nv..3 * nv]);
        self.bl.copy_from_slice(&b[3 * nv..3 * nv + nc]);
    }
}

/// Which block entry a Jacobian entry fills.
#[derive(Clone, Copy, Debug)]
enum Slot {
    Dq(usize, usize, usize),
    Dv(usize, usize, usize),
    Da(usize, usize, usize),
    Du(usize, usize, usize),
    Dl(usize, usize, usize),
    Va(usize, usize),
    Vv1(usize, usize),
    Vv0(usize, usize),
    Qq1(usize, usize),
    Qq0(usize, usize),
    Qv1(usize, usize),
    Lq(usize, usize, usize),
    /// An entry outside the structure (must be zero): `(row, column)`.
    Foreign(usize, usize),
}

/// The map from a fixed Jacobian pattern to the stage blocks, checked once.
#[derive(Clone, Debug)]
pub(crate) struct BlockMap {
    slots: Vec<Slot>,
}

impl BlockMap {
    /// The map of the pattern `(rows[e], cols[e])` of a transcription with layout `l`.
    pub fn new(l: &Layout, rows: &[usize], cols: &[usize]) -> Self {
        let mut slots = Vec::with_capacity(rows.len());
        for (&r, &c) in rows.iter().zip(cols) {
            let slot = match (row_of(l, r), var_of(l, c)) {
                (Row::D(k, i), Var::Q(kk, j)) if kk == k => Some(Slot::Dq(k, i, j)),
                (Row::D(k, i), Var::V(kk, j)) if kk == k => Some(Slot::Dv(k, i, j)),
                (Row::D(k, i), Var::A(kk, j)) if kk == k => Some(Slot::Da(k, i, j)),
                (Row::D(k, i), Var::U(kk, j)) if kk == k => Some(Slot::Du(k, i, j)),
                (Row::D(k, i), Var::L(kk, j)) if kk == k => Some(Slot::Dl(k, i, j)),
                (Row::Vi(k, i), Var::A(kk, j)) if kk == k && i == j => Some(Slot::Va(k, i)),
                (Row::Vi(k, i), Var::V(kk, j)) if kk == k + 1 && i == j => Some(Slot::Vv1(k, i)),
                (Row::Vi(k, i), Var::V(kk, j)) if kk == k && i == j => Some(Slot::Vv0(k, i)),
                (Row::Qi(k, i), Var::Q(kk, j)) if kk == k + 1 && i == j => Some(Slot::Qq1(k, i)),
                (Row::Qi(k, i), Var::Q(kk, j)) if kk == k && i == j => Some(Slot::Qq0(k, i)),
                (Row::Qi(k, i), Var::V(kk, j)) if kk == k + 1 && i == j => Some(Slot::Qv1(k, i)),
                (Row::L(k, i), Var::Q(kk, j)) if kk == k + 1 => Some(Slot::Lq(k, i, j)),
                _ => None,
            };
            slots.push(slot.unwrap_or(Slot::Foreign(r, c)));
        }
        Self { slots }
    }

    /// Writes the values (pattern order) into the blocks' matrices; an entry outside the
    /// structure must be zero (else its `(row, column)` is the error).
    pub fn load(&self, values: &[f64], blocks: &mut [StageBlocks]) -> Result<(), (usize, usize)> {
        for b in blocks.iter_mut() {
            b.clear_matrices();
        }
        for (slot, &v) in self.slots.iter().zip(values) {
            match *slot {
                Slot::Dq(k, i, j) => blocks[k].dq[(i, j)] += v,
                Slot::Dv(k, i, j) => blocks[k].dv[(i, j)] += v,
                Slot::Da(k, i, j) => blocks[k].da[(i, j)] += v,
                Slot::Du(k, i, j) => blocks[k].du[(i, j)] += v,
                Slot::Dl(k, i, j) => blocks[k].dl[(i, j)] += v,
                Slot::Va(k, i) => blocks[k].va[i] += v,
                Slot::Vv1(k, i) => blocks[k].vv1[i] += v,
                Slot::Vv0(k, i) => blocks[k].vv0[i] += v,
                Slot::Qq1(k, i) => blocks[k].qq1[i] += v,
                Slot::Qq0(k, i) => blocks[k].qq0[i] += v,
                Slot::Qv1(k, i) => blocks[k].qv1[i] += v,
                Slot::Lq(k, i, j) => blocks[k].lq[(i, j)] += v,
                Slot::Foreign(r, c) if v != 0.0 => return Err((r, c)),
                Slot::Foreign(..) => {}
            }
        }
        Ok(())
    }
}

impl BlockMap {
    /// [`BlockMap::load`] of the entries `plan` marks new: the dynamics rows of stage k if
    /// `plan.dynamics[k]`, its loop rows (at knot k + 1) if `plan.loops[k + 1]`, the integration
    /// rows (constants) always; the other blocks keep their values (those of an earlier tick,
    /// shifted with [`shift_blocks`]).
    pub fn load_relinearized(
        &self,
        values: &[f64],
        blocks: &mut [StageBlocks],
        plan: &Relinearization,
    ) -> Result<(), (usize, usize)> {
        let dynamics = |k: usize| plan.dynamics.get(k).copied().unwrap_or(true);
        let loops = |k: usize| plan.loops.get(k + 1).copied().unwrap_or(true);
        for (k, b) in blocks.iter_mut().enumerate() {
            for v in [&mut b.va, &mut b.vv1, &mut b.vv0, &mut b.qq1, &mut b.qq0, &mut b.qv1] {
                v.fill(0.0);
            }
            if dynamics(k) {
                for m in [&mut b.dq, &mut b.dv, &mut b.da, &mut b.du, &mut b.dl] {
                    m.fill(0.0);
                }
            }
            if loops(k) {
                b.lq.fill(0.0);
            }
        }
        for (slot, &v) in self.slots.iter().zip(values) {
            match *slot {
                Slot::Dq(k, i, j) if dynamics(k) => blocks[k].dq[(i, j)] += v,
                Slot::Dv(k, i, j) if dynamics(k) => blocks[k].dv[(i, j)] += v,
                Slot::Da(k, i, j) if dynamics(k) => blocks[k].da[(i, j)] += v,
                Slot::Du(k, i, j) if dynamics(k) => blocks[k].du[(i, j)] += v,
                Slot::Dl(k, i, j) if dynamics(k) => blocks[k].dl[(i, j)] += v,
                Slot::Va(k, i) => blocks[k].va[i] += v,
                Slot::Vv1(k, i) => blocks[k].vv1[i] += v,
                Slot::Vv0(k, i) => blocks[k].vv0[i] += v,
                Slot::Qq1(k, i) => blocks[k].qq1[i] += v,
                Slot::Qq0(k, i) => blocks[k].qq0[i] += v,
                Slot::Qv1(k, i) => blocks[k].qv1[i] += v,
                Slot::Lq(k, i, j) if loops(k) => blocks[k].lq[(i, j)] += v,
                Slot::Foreign(r, c) if v != 0.0 => return Err((r, c)),
                _ => {}
            }
        }
        Ok(())
    }
}

/// Moves every stage's blocks one stage earlier (stage k takes stage k + 1's), as a receding
/// horizon shifts its iterate; the last stage's slot then holds the first's, to be loaded anew.
pub(crate) fn shift_blocks(blocks: &mut [StageBlocks]) {
    blocks.rotate_left(1);
}

/// Writes the right-hand sides `b` (one per transcription row) into the blocks.
pub(crate) fn set_rhs(l: &Layout, b: &[f64], blocks: &mut [StageBlocks]) {
    for (k, bk) in blocks.iter_mut().enumerate() {
        let r0 = l.dyn_row(k);
        bk.set_rhs(&b[r0..r0 + l.stage_rows], l.nv);
    }
}

/// The elimination's matrix part at one knot.
#[derive(Clone, Debug)]
pub(crate) struct KnotElimination {
    /// Null-space basis Z_k of the loop Jacobian (nv × nz; zero at k = 0).
    pub z: DMatrix<f64>,
    /// Orthonormal basis Y_k of its row space (nv × nc) and the triangular factor `R` of
    /// `J_kᵀ = Y_k R` (particular solutions `p = Y_k R⁻ᵀ b`).
    y: DMatrix<f64>,
    r: DMatrix<f64>,
    /// `δv_k = b1 ∘ δq_k + b0 ∘ δq_{k−1} + bc` coefficients (zero at k = 0).
    b1: DVector<f64>,
    b0: DVector<f64>,
    /// Stage coefficients (k < N): `δv_{k+1} = a1 δq_{k+1} + a0 δq_k + ac`,
    /// `δa_k = g1 δv_{k+1} + g0 δv_k + gc`.
    a1: DVector<f64>,
    a0: DVector<f64>,
    g1: DVector<f64>,
    g0: DVector<f64>,
    /// `δa_k`'s coefficient of `y_{k+1}` (nv × nz).
    ay1: DMatrix<f64>,
    /// LU factors of `N_k` (k < N; faer's blocked partial-pivoting LU, which also solves with
    /// `N_kᵀ`).
    lu: Option<PartialPivLu<f64>>,
    /// `[y_{k+1}; δλ_k] = fx X_k + fw w_k + f0`: fx (nv × nx), fw (nv × nw).
    pub fx: DMatrix<f64>,
    pub fw: DMatrix<f64>,
    /// `[δq; δv; δa; δu; δλ] = Γ ξ + γ0` (knot N: `[δq_N; δv_N]`), Γ (group × (nx + nw)).
    pub gamma: DMatrix<f64>,
}

/// The elimination's offsets at one knot for one right-hand side.
#[derive(Clone, Debug)]
pub(crate) struct KnotOffset {
    /// `p_k`.
    pub p: DVector<f64>,
    /// `γ0_k`.
    pub gamma0: DVector<f64>,
    /// `f0` (nv; k < N): constants of `[y_{k+1}; δλ_k]`.
    pub f0: DVector<f64>,
}

/// Where the elimination failed.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct EliminationError {
    /// Knot or stage.
    pub knot: usize,
    /// What is singular.
    pub what: &'static str,
}

impl std::fmt::Display for EliminationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "stage {}: {}", self.knot, self.what)
    }
}

/// An orthonormal basis of the null space of `a` (rows × nv, full row rank), of its row space,
/// and `R` with `aᵀ = Y R`.
#[allow(clippy::type_complexity)]
fn loop_spaces(a: &DMatrix<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    let (m, n) = a.shape();
    if m == 0 {
        return Some((DMatrix::identity(n, n), DMatrix::zeros(n, 0), DMatrix::zeros(0, 0)));
    }
    let qr = a.transpose().qr();
    let mut qt = DMatrix::identity(n, n);
    qr.q_tr_mul(&mut qt);
    let q = qt.transpose();
    let r = qr.r();
    let dmax = (0..m).fold(0.0f64, |acc, i| acc.max(r[(i, i)].abs()));
    // NaN pivots count as singular.
    let regular = |i: usize| r[(i, i)].abs() > 1e-12 * dmax.max(1e-300);
    if (0..m).any(|i| !regular(i)) {
        return None;
    }
    Some((q.columns(m, n - m).into_owned(), q.columns(0, m).into_owned(), r))
}

/// `diag(d) m` (rows of `m` scaled by `d`).
pub(crate) fn diag_mul(d: &DVector<f64>, m: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = m.clone();
    for mut c in out.column_iter_mut() {
        c.component_mul_assign(d);
    }
    out
}

/// `m diag(d)` (columns of `m` scaled by `d`).
fn mul_diag(m: &DMatrix<f64>, d: &DVector<f64>) -> DMatrix<f64> {
    let mut out = m.clone();
    for (mut c, &dj) in out.column_iter_mut().zip(d.iter()) {
        c *= dj;
    }
    out
}

/// The whole elimination of one linearization.
pub(crate) struct Elimination {
    pub nz: usize,
    pub nx: usize,
    /// Controls per stage (`na`, plus `nv` with relaxed dynamics rows).
    pub nw: usize,
    pub knots: Vec<KnotElimination>,
}

impl Elimination {
    /// Eliminates with the blocks' matrices (their right-hand sides are not used).
    pub fn new(
        l: &Layout,
        blocks: &[StageBlocks],
        relaxed: bool,
    ) -> Result<Self, EliminationError> {
        let (nv, na, nc, n) = (l.nv, l.na, l.nc, l.n);
        let nz = nv - nc;
        let nx = 2 * nz;
        let nw = na + if relaxed { nv } else { 0 };
        let spaces: Vec<Spaces> = (0..=n)
            .into_par_iter()
            .map(|k| {
                if k == 0 {
                    return Ok(zero_spaces(nv, nc));
                }
                knot_spaces(blocks, k)
            })
            .collect::<Result<_, _>>()?;
        let refs: Vec<SpacesRef> = spaces.iter().map(|(z, y, r)| (z, y, r)).collect();
        let knots = (0..=n)
            .into_par_iter()
            .map(|k| knot_elimination(l, blocks, &refs, k, relaxed))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { nz, nx, nw, knots })
    }

    /// Moves every knot's elimination one knot earlier (knot k takes knot k + 1's), as a
    /// receding horizon shifts its iterate and its stage blocks by one tick. The first knot and
    /// the last two are then not valid until [`Elimination::update`] with a plan that includes
    /// them ([`Relinearization::shifted`] does).
    pub fn shift(&mut self) {
        self.knots.rotate_left(1);
    }

    /// Redoes the knots whose blocks `plan` marks new (their null spaces from the loop rows
    /// of `blocks`, and every knot whose elimination uses a new null space or new dynamics
    /// rows, [`Relinearization::elimination`]); the other knots stay as they are.
    pub fn update(
        &mut self,
        l: &Layout,
        blocks: &[StageBlocks],
        plan: &Relinearization,
    ) -> Result<(), EliminationError> {
        let (nv, nc, n) = (l.nv, l.nc, l.n);
        if plan.horizon() != n || self.knots.len() != n + 1 || self.nw != l.na {
            return Err(EliminationError { knot: 0, what: "relinearization of another horizon" });
        }
        let fresh: Vec<Option<Spaces>> = (0..=n)
            .into_par_iter()
            .map(|k| match k {
                0 => Ok(Some(zero_spaces(nv, nc))),
                _ if plan.loops[k] => knot_spaces(blocks, k).map(Some),
                _ => Ok(None),
            })
            .collect::<Result<_, _>>()?;
        let refs: Vec<SpacesRef> = fresh
            .iter()
            .zip(&self.knots)
            .map(|(f, e)| match f {
                Some((z, y, r)) => (z, y, r),
                None => (&e.z, &e.y, &e.r),
            })
            .collect();
        let redone: Vec<(usize, KnotElimination)> = (0..=n)
            .into_par_iter()
            .filter(|&k| plan.elimination(k))
            .map(|k| Ok((k, knot_elimination(l, blocks, &refs, k, false)?)))
            .collect::<Result<_, EliminationError>>()?;
        // Knots whose null space is new but whose elimination is not redone cannot exist (a new
        // null space redoes its own knot), so every kept knot keeps its own spaces.
        for (k, e) in redone {
            self.knots[k] = e;
        }
        Ok(())
    }

    /// The offsets for the blocks' right-hand sides.
    pub fn offsets(
        &self,
        l: &Layout,
        blocks: &[StageBlocks],
    ) -> Result<Vec<KnotOffset>, EliminationError> {
        let n = l.n;
        let nv = l.nv;
        let ps: Vec<DVector<f64>> = (0..=n)
            .into_par_iter()
            .map(|k| {
                if k == 0 || l.nc == 0 {
                    return DVector::zeros(nv);
                }
                let e = &self.knots[k];
                let w = e.r.transpose().solve_lower_triangular(&blocks[k - 1].bl);
                w.map_or_else(|| DVector::zeros(nv), |w| &e.y * w)
            })
            .collect();
        (0..=n).into_par_iter().map(|k| self.knot_offset(l, blocks, &ps, k)).collect()
    }

    fn knot_offset(
        &self,
        l: &Layout,
        blocks: &[StageBlocks],
        ps: &[DVector<f64>],
        k: usize,
    ) -> Result<KnotOffset, EliminationError> {
        let (nv, na, nc, n, nz) = (l.nv, l.na, l.nc, l.n, self.nz);
        let e = &self.knots[k];
        let bc = if k >= 1 {
            let bq = &blocks[k - 1];
            bq.bq.component_div(&bq.qv1)
        } else {
            DVector::zeros(nv)
        };
        let pm = if k >= 1 { ps[k - 1].clone() } else { DVector::zeros(nv) };
        let gv0 = e.b1.component_mul(&ps[k]) + e.b0.component_mul(&pm) + bc;
        if k == n {
            let mut gamma0 = DVector::zeros(2 * nv);
            gamma0.rows_mut(0, nv).copy_from(&ps[k]);
            gamma0.rows_mut(nv, nv).copy_from(&gv0);
            return Ok(KnotOffset { p: ps[k].clone(), gamma0, f0: DVector::zeros(0) });
        }
        let b = &blocks[k];
        let ac = b.bq.component_div(&b.qv1);
        let gc = b.bv.component_div(&b.va);
        let a_const = e
            .g1
            .component_mul(&(e.a1.component_mul(&ps[k + 1]) + e.a0.component_mul(&ps[k]) + &ac))
            + e.g0.component_mul(&gv0)
            + &gc;
        let ee = &b.dq * &ps[k] + &b.dv * &gv0 + &b.da * &a_const - &b.bd;
        let lu = e.lu.as_ref().ok_or(EliminationError { knot: k, what: "no dynamics factor" })?;
        let f0 = -lu_solve(lu, ee, false)
            .ok_or(EliminationError { knot: k, what: "dynamics rows singular" })?;
        let gs = group_size(l, k);
        let mut gamma0 = DVector::zeros(gs);
        gamma0.rows_mut(0, nv).copy_from(&ps[k]);
        gamma0.rows_mut(nv, nv).copy_from(&gv0);
        gamma0.rows_mut(2 * nv, nv).copy_from(&(&e.ay1 * f0.rows(0, nz) + &a_const));
        if nc > 0 {
            gamma0.rows_mut(3 * nv + na, nc).copy_from(&f0.rows(nz, nc));
        }
        Ok(KnotOffset { p: ps[k].clone(), gamma0, f0 })
    }

    /// The reduced dynamics of stage k < N: `X_{k+1} = A X_k + B w_k + b`.
    pub fn dynamics(
        &self,
        k: usize,
        off: &KnotOffset,
    ) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
        let (nz, nx, nw) = (self.nz, self.nx, self.nw);
        let e = &self.knots[k];
        let mut a = DMatrix::zeros(nx, nx);
        a.view_mut((0, 0), (nz, nx)).copy_from(&e.fx.rows(0, nz));
        a.view_mut((nz, 0), (nz, nz)).fill_with_identity();
        let mut b = DMatrix::zeros(nx, nw);
        b.view_mut((0, 0), (nz, nw)).copy_from(&e.fw.rows(0, nz));
        let mut bv = DVector::zeros(nx);
        bv.rows_mut(0, nz).copy_from(&off.f0.rows(0, nz));
        (a, b, bv)
    }
}

/// A knot's loop spaces `(Z, Y, R)` ([`loop_spaces`]).
type Spaces = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);
/// The same, borrowed.
type SpacesRef<'a> = (&'a DMatrix<f64>, &'a DMatrix<f64>, &'a DMatrix<f64>);

/// The spaces of knot 0 (q_0 is not a variable): empty null space.
fn zero_spaces(nv: usize, nc: usize) -> Spaces {
    (DMatrix::zeros(nv, nv - nc), DMatrix::zeros(nv, nc), DMatrix::zeros(nc, nc))
}

/// The loop spaces of knot k ≥ 1 (from stage k − 1's loop rows).
fn knot_spaces(blocks: &[StageBlocks], k: usize) -> Result<Spaces, EliminationError> {
    loop_spaces(&blocks[k - 1].lq)
        .ok_or(EliminationError { knot: k, what: "loop Jacobian rank deficient" })
}

/// The matrix part of knot k's elimination.
///
/// Long: one knot's elimination formulas (module documentation) in order, each feeding the next.
fn knot_elimination(
    l: &Layout,
    blocks: &[StageBlocks],
    spaces: &[SpacesRef<'_>],
    k: usize,
    relaxed: bool,
) -> Result<KnotElimination, EliminationError> {
    let (nv, na, nc, n) = (l.nv, l.na, l.nc, l.n);
    let nz = nv - nc;
    let nx = 2 * nz;
    let nw = na + if relaxed { nv } else { 0 };
    let div = |a: &DVector<f64>, b: &DVector<f64>| a.component_div(b);
    let (b1, b0) = if k >= 1 {
        let bq = &blocks[k - 1];
        (-div(&bq.qq1, &bq.qv1), -div(&bq.qq0, &bq.qv1))
    } else {
        (DVector::zeros(nv), DVector::zeros(nv))
    };
    let zk = spaces[k].0;
    let zm = if k >= 1 { spaces[k - 1].0 } else { spaces[0].0 };
    // δv_k in terms of X_k = (y_k, y_{k−1}).
    let mut gv = DMatrix::zeros(nv, nx);
    gv.view_mut((0, 0), (nv, nz)).copy_from(&diag_mul(&b1, zk));
    gv.view_mut((0, nz), (nv, nz)).copy_from(&diag_mul(&b0, zm));
    let base = KnotElimination {
        z: zk.clone(),
        y: spaces[k].1.clone(),
        r: spaces[k].2.clone(),
        b1: b1.clone(),
        b0: b0.clone(),
        a1: DVector::zeros(0),
        a0: DVector::zeros(0),
        g1: DVector::zeros(0),
        g0: DVector::zeros(0),
        ay1: DMatrix::zeros(0, 0),
        lu: None,
        fx: DMatrix::zeros(0, 0),
        fw: DMatrix::zeros(0, 0),
        gamma: DMatrix::zeros(0, 0),
    };
    if k == n {
        let mut gamma = DMatrix::zeros(2 * nv, nx);
        gamma.view_mut((0, 0), (nv, nz)).copy_from(zk);
        gamma.view_mut((nv, 0), (nv, nx)).copy_from(&gv);
        return Ok(KnotElimination { gamma, ..base });
    }
    let b = &blocks[k];
    let zp = spaces[k + 1].0;
    let a1 = -div(&b.qq1, &b.qv1);
    let a0 = -div(&b.qq0, &b.qv1);
    let g1 = -div(&b.vv1, &b.va);
    let g0 = -div(&b.vv0, &b.va);
    // δa_k = diag(g1 a1) Z_{k+1} y_{k+1} + diag(g1 a0 + g0 b1) Z_k y_k + diag(g0 b0) Z_{k−1} y_{k−1}
    //        + const.
    let ay1 = diag_mul(&g1.component_mul(&a1), zp);
    let ay = diag_mul(&(g1.component_mul(&a0) + g0.component_mul(&b1)), zk);
    let aym = diag_mul(&g0.component_mul(&b0), zm);
    // Dynamics rows: E_{y+} y_{k+1} + E_y y_k + E_{y−} y_{k−1} + Du u (+ e) + Dl λ + const = 0,
    // with E_y = (Dq + Dv diag(b1) + Da diag(g1 a0 + g0 b1)) Z_k and
    // E_{y−} = (Dv diag(b0) + Da diag(g0 b0)) Z_{k−1}: the nv × nv sums first, one product each.
    let ey1 = &b.da * &ay1;
    let ey = (&b.dq
        + mul_diag(&b.dv, &b1)
        + mul_diag(&b.da, &(g1.component_mul(&a0) + g0.component_mul(&b1))))
        * zk;
    let eym = (mul_diag(&b.dv, &b0) + mul_diag(&b.da, &g0.component_mul(&b0))) * zm;
    let mut nmat = DMatrix::zeros(nv, nv);
    nmat.view_mut((0, 0), (nv, nz)).copy_from(&ey1);
    nmat.view_mut((0, nz), (nv, nc)).copy_from(&b.dl);
    let singular = EliminationError { knot: k, what: "dynamics rows singular in (y_{k+1}, λ_k)" };
    let lu = mat_ref(&nmat).partial_piv_lu();
    if !lu_regular(&lu) {
        return Err(singular);
    }
    // [fx fw] = −N⁻¹ [E_y E_{y−} | Du (I)], both right-hand sides in one solve.
    let mut rhs = DMatrix::zeros(nv, nx + nw);
    rhs.view_mut((0, 0), (nv, nz)).copy_from(&ey);
    rhs.view_mut((0, nz), (nv, nz)).copy_from(&eym);
    rhs.view_mut((0, nx), (nv, na)).copy_from(&b.du);
    if relaxed {
        rhs.view_mut((0, nx + na), (nv, nv)).fill_with_identity();
    }
    let rhs = -lu_solve(&lu, rhs, false).ok_or(singular)?;
    let fx = rhs.columns(0, nx).into_owned();
    let fw = rhs.columns(nx, nw).into_owned();
    // Γ of [δq_k; δv_k; δa_k; δu_k; δλ_k] in ξ = [X_k; w_k].
    let nxi = nx + nw;
    let gs = group_size(l, k);
    let mut gamma = DMatrix::zeros(gs, nxi);
    gamma.view_mut((0, 0), (nv, nz)).copy_from(zk);
    gamma.view_mut((nv, 0), (nv, nx)).copy_from(&gv);
    let mut ga = DMatrix::zeros(nv, nxi);
    ga.view_mut((0, 0), (nv, nx)).copy_from(&(&ay1 * fx.rows(0, nz)));
    ga.view_mut((0, nx), (nv, nw)).copy_from(&(&ay1 * fw.rows(0, nz)));
    {
        let mut v = ga.view_mut((0, 0), (nv, nz));
        v += &ay;
    }
    {
        let mut v = ga.view_mut((0, nz), (nv, nz));
        v += &aym;
    }
    gamma.view_mut((2 * nv, 0), (nv, nxi)).copy_from(&ga);
    gamma.view_mut((3 * nv, nx), (na, na)).fill_with_identity();
    if nc > 0 {
        gamma.view_mut((3 * nv + na, 0), (nc, nx)).copy_from(&fx.rows(nz, nc));
        gamma.view_mut((3 * nv + na, nx), (nc, nw)).copy_from(&fw.rows(nz, nc));
    }
    Ok(KnotElimination { a1, a0, g1, g0, ay1, lu: Some(lu), fx, fw, gamma, ..base })
}

impl KnotElimination {
    /// Solves `N_kᵀ y = rhs`.
    pub fn n_transpose_solve(&self, rhs: &DVector<f64>) -> Option<DVector<f64>> {
        lu_solve(self.lu.as_ref()?, rhs.clone(), true)
    }
}

/// A faer view of a column-major nalgebra matrix.
fn mat_ref<R: nalgebra::Dim, C: nalgebra::Dim>(m: &nalgebra::OMatrix<f64, R, C>) -> MatRef<'_, f64>
where
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<R, C>,
{
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

/// Whether every pivot of `lu` is nonzero and finite (nalgebra's `LU::solve` refused a zero
/// pivot the same way).
fn lu_regular(lu: &PartialPivLu<f64>) -> bool {
    let u = lu.U();
    (0..u.nrows().min(u.ncols())).all(|i| {
        let d = u[(i, i)];
        d != 0.0 && d.is_finite()
    })
}

/// `N⁻¹ rhs` (or `N⁻ᵀ rhs` with `transpose`) in place; `None` if the result is not finite.
fn lu_solve<R: nalgebra::Dim, C: nalgebra::Dim>(
    lu: &PartialPivLu<f64>,
    mut rhs: nalgebra::OMatrix<f64, R, C>,
    transpose: bool,
) -> Option<nalgebra::OMatrix<f64, R, C>>
where
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<R, C>,
{
    let (r, c) = rhs.shape();
    let m = MatMut::from_column_major_slice_mut(rhs.as_mut_slice(), r, c);
    if transpose {
        lu.solve_transpose_in_place(m);
    } else {
        lu.solve_in_place(m);
    }
    rhs.iter().all(|v| v.is_finite()).then_some(rhs)
}

/// The multipliers `y` (one per transcription row) of the equality rows from the reduced
/// costates `pi` (`pi[k]` of `X_{k+1}`) and the stationarity residual `w` of the unreduced
/// system (the multipliers solve `Jᵀ y = −w`). They are taken stage by stage, with no
/// recursion (which would be unstable): the dynamics rows satisfy
/// `N_kᵀ y_D = −[π^y_{k+1} + A_{y+}ᵀ w_a; w_λ]` (`N_k = [E_{y+} | ∂/∂λ]`, the matrix that gave
/// `y_{k+1}` and `λ_k`; `A_{y+}` the coefficient of `y_{k+1}` in `δa_k`): by the envelope
/// theorem `y_D = −∂V/∂b_D`, and `b_D` moves the constants of `(y_{k+1}, λ_k)`, hence the
/// dynamics offset (sensitivity `π^y`) and the offsets of `a_k` and `λ_k` in stage k's cost
/// (sensitivities `w_a`, `w_λ`). Then the stationarity in `a_k` gives `y_V`, in `v_{k+1}` gives
/// `y_Q`, and in `q_{k+1}` gives `y_L` (least squares, consistent).
pub(crate) fn equality_multipliers(
    l: &Layout,
    blocks: &[StageBlocks],
    elim: &Elimination,
    pi: &[DVector<f64>],
    w: &[f64],
    y: &mut [f64],
) -> Result<(), EliminationError> {
    let (n, nv, nc, nz) = (l.n, l.nv, l.nc, elim.nz);
    let dv: Vec<(DVector<f64>, DVector<f64>)> = (0..n)
        .into_par_iter()
        .map(|k| {
            let b = &blocks[k];
            let wl = DVector::from_fn(nc, |i, _| w[l.lambda(k) + i]);
            let wa = DVector::from_fn(nv, |i, _| w[l.a(k) + i]);
            let e = &elim.knots[k];
            let mut rhs = DVector::zeros(nv);
            rhs.rows_mut(0, nz).copy_from(&(-(pi[k].rows(0, nz) + e.ay1.tr_mul(&wa))));
            rhs.rows_mut(nz, nc).copy_from(&(-wl));
            let yd = e
                .n_transpose_solve(&rhs)
                .ok_or(EliminationError { knot: k, what: "multiplier system singular" })?;
            let yv = (-wa - b.da.tr_mul(&yd)).component_div(&b.va);
            Ok((yd, yv))
        })
        .collect::<Result<_, _>>()?;
    let yq: Vec<DVector<f64>> = (0..n)
        .into_par_iter()
        .map(|k| {
            let b = &blocks[k];
            let mut rho =
                DVector::from_fn(nv, |i, _| -w[l.v(k + 1) + i]) - b.vv1.component_mul(&dv[k].1);
            if k + 1 < n {
                let bn = &blocks[k + 1];
                rho -= bn.vv0.component_mul(&dv[k + 1].1) + bn.dv.tr_mul(&dv[k + 1].0);
            }
            rho.component_div(&b.qv1)
        })
        .collect();
    let yl: Vec<DVector<f64>> = (0..n)
        .into_par_iter()
        .map(|k| {
            let b = &blocks[k];
            let mut rho =
                DVector::from_fn(nv, |i, _| -w[l.q(k + 1) + i]) - b.qq1.component_mul(&yq[k]);
            if k + 1 < n {
                let bn = &blocks[k + 1];
                rho -= bn.qq0.component_mul(&yq[k + 1]) + bn.dq.tr_mul(&dv[k + 1].0);
            }
            if nc == 0 {
                return Ok(DVector::zeros(0));
            }
            let lq = &b.lq;
            (lq * lq.transpose())
                .cholesky()
                .map(|c| c.solve(&(lq * &rho)))
                .ok_or(EliminationError { knot: k, what: "loop rows rank deficient" })
        })
        .collect::<Result<_, _>>()?;
    for k in 0..n {
        let r0 = l.dyn_row(k);
        for i in 0..nv {
            y[r0 + i] = dv[k].0[i];
            y[r0 + nv + i] = dv[k].1[i];
            y[r0 + 2 * nv + i] = yq[k][i];
        }
        for i in 0..nc {
            y[r0 + 3 * nv + i] = yl[k][i];
        }
    }
    Ok(())
}
