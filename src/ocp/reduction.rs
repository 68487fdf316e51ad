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
//! Diagnostics: each solve's [`QpInfo`] splits its time into the reduction, the interior-point
//! solve and the recovery (`reduce_time`, `reduced_solve_time`, `recover_time`); the SQP sums
//! reduction and recovery into `Timing::qp_reduction` (`summary.json`: `timing_s.qp_reduction`).

use super::elimination::{
    equality_multipliers, group_size, knot_variables, local_index, row_of, set_rhs, shift_blocks,
    var_of, BlockMap, Elimination, KnotOffset, StageBlocks,
};
use super::layout::Layout;
use super::relinearization::Relinearization;
use crate::qp::ocp_ipm::{solve_ocp_qp, IpmSettings, IpmStatus};
use crate::qp::ocp_qp::{OcpQp, OcpStage};
use crate::qp::{
    is_finite_bound, QpError, QpInfo, QpSettings, QpSolution, QpSolver, QpStatus, SparseQp,
};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::time::Instant;

/// The offset of the affine map of one knot's variables in terms of `ξ = [X_k; u_k]`, and the
/// normalization of its bound rows.
#[derive(Clone, Debug)]
struct KnotMap {
    /// `[δq_k; δv_k; δa_k; δu_k; δλ_k] = Γ ξ + gamma0` (knot N: `[δq_N; δv_N]`), `Γ` the
    /// knot's elimination's `gamma`.
    gamma0: DVector<f64>,
    /// Normalization of each general row of the stage (original multiplier = scaled / scale).
    row_scales: Vec<f64>,
}

/// A knot's reduced cost Hessian `Γᵀ P Γ` with the `P` entries it was made from: a receding
/// horizon's kept knots (same `Γ`) bring the same ones back after a shift.
#[derive(Clone, Debug)]
struct CostMap {
    p: Vec<(usize, usize, f64)>,
    h: DMatrix<f64>,
}

impl CostMap {
    /// `Γᵀ P Γ`: from `cached` when `gamma` is the one it was made with (`kept`: the knot's
    /// elimination was kept) and `p` is the same (exactly), else anew.
    fn hessian(
        cached: Option<Self>,
        kept: bool,
        p: &[(usize, usize, f64)],
        gamma: &DMatrix<f64>,
    ) -> DMatrix<f64> {
        match cached {
            Some(c) if kept && c.p == p => c.h,
            _ => sandwich(p, gamma),
        }
    }
}

/// The QP backend for transcription QPs.
pub struct OcpQpSolver {
    l: Layout,
    blocks: Vec<StageBlocks>,
    block_map: BlockMap,
    /// Per knot: the Hessian entries `(row, column, value)` of the knot group in local indices
    /// (`[q, v, a, u, λ]` order), both triangles, sorted by column. The cost Hessian of a knot
    /// is sparse (tracking in q, diagonal regularization), so `P Γ` is a sparse product.
    p_entries: Vec<Vec<(usize, usize, f64)>>,
    /// Per knot: where `p_entries` come from, fixed by the Hessian pattern: `(slot in P's
    /// values, row, column)` in local indices, both triangles, sorted by column.
    p_slots: Vec<KnotSlots>,
    /// `(knot group, local index)` of every variable ([`local_index`]).
    local: Vec<(usize, usize)>,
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
    /// A limit below `settings.max_iter` for the next solves ([`QpSolver::set_iteration_limit`]).
    iteration_limit: Option<usize>,
    /// The elimination of the last solve, kept for a relinearized one
    /// ([`OcpQpSolver::update_values_relinearized`]).
    cache: Option<Elimination>,
    /// The knots the next solve eliminates anew (`None`: all).
    plan: Option<Relinearization>,
    /// Whether a solve recovers the equality multipliers (default true).
    multipliers: bool,
    /// Per knot: the reduced cost Hessian of the last solve (shifted with the blocks), reused
    /// when its `P` and `Γ` come back unchanged; kept only once the solver has been shifted
    /// (a receding horizon: an SQP relinearizes every knot).
    cost_maps: Vec<Option<CostMap>>,
    /// Whether [`OcpQpSolver::shift`] has been called (the cost maps are kept from then on).
    receding: bool,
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
        for r in 0..qp.m() {
            if qp.l[r] != qp.u[r] {
                return Err(QpError::Invalid {
                    what: "transcription QP",
                    detail: format!("row {r} ({:?}) is not an equality", row_of(&l, r)),
                });
            }
        }
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        for c in 0..qp.n() {
            for p in qp.A.colptr[c]..qp.A.colptr[c + 1] {
                rows.push(qp.A.rowval[p]);
                cols.push(c);
            }
        }
        let local: Vec<(usize, usize)> =
            (0..qp.n()).map(|c| local_index(&l, var_of(&l, c))).collect();
        let p_slots = hessian_slots(&qp.P, &local, l.n)?;
        let mut s = Self {
            l: l.clone(),
            blocks: (0..l.n).map(|_| StageBlocks::zeros(l.nv, l.na, l.nc)).collect(),
            block_map: BlockMap::new(&l, &rows, &cols),
            p_entries: vec![Vec::new(); l.n + 1],
            p_slots,
            local,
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
            iteration_limit: None,
            cache: None,
            plan: None,
            multipliers: true,
            cost_maps: vec![None; l.n + 1],
            receding: false,
        };
        s.load(qp, None)?;
        Ok(s)
    }

    /// Whether a solve recovers the multipliers of the equality rows (default true; a
    /// real-time iteration, which takes the primal step only, turns it off). Without them
    /// [`QpSolution::y`] is zero.
    pub fn set_equality_multipliers(&mut self, on: bool) {
        self.multipliers = on;
        if !on {
            self.y.fill(0.0);
        }
    }

    /// Moves the stage blocks and the kept elimination one stage earlier, as a receding
    /// horizon shifts its iterate by one tick (see [`super::relinearization`]); the next
    /// values must come through [`OcpQpSolver::update_values_relinearized`] with a plan that
    /// includes the first knot and the last ones ([`Relinearization::shifted`]).
    pub fn shift(&mut self) {
        shift_blocks(&mut self.blocks);
        if let Some(e) = &mut self.cache {
            e.shift();
        }
        self.receding = true;
        self.cost_maps.rotate_left(1);
        if let Some(last) = self.cost_maps.last_mut() {
            *last = None;
        }
    }

    /// [`QpSolver::update_values`] that takes from `qp`'s constraint matrix only the blocks
    /// `plan` marks new, keeping the others (and their elimination) from the last solve; the
    /// right-hand sides, costs and bounds are all new. Without a kept elimination (before the
    /// first solve, or after a failed one) every block is loaded.
    pub fn update_values_relinearized(
        &mut self,
        qp: &SparseQp,
        plan: &Relinearization,
    ) -> Result<(), QpError> {
        let plan = (self.cache.is_some() && plan.horizon() == self.l.n).then_some(plan);
        self.load(qp, plan)
    }

    /// The interior-point settings of the reduced QPs (default [`IpmSettings::default`]): a
    /// real-time iteration bounds their `max_iter`.
    pub fn set_ipm_settings(&mut self, settings: IpmSettings) {
        self.settings = settings;
    }

    /// Copies the QP's values into the stage blocks (with a `plan`: the blocks it marks new),
    /// checking the structure.
    fn load(&mut self, qp: &SparseQp, plan: Option<&Relinearization>) -> Result<(), QpError> {
        let l = self.l.clone();
        let loaded = match plan {
            Some(p) => self.block_map.load_relinearized(&qp.A.nzval, &mut self.blocks, p),
            None => self.block_map.load(&qp.A.nzval, &mut self.blocks),
        };
        loaded.map_err(|(r, c)| QpError::Invalid {
            what: "transcription QP",
            detail: format!("unexpected Jacobian entry at row {r}, column {c}"),
        })?;
        self.plan = plan.cloned();
        if plan.is_none() {
            self.cache = None;
        }
        set_rhs(&l, &qp.l, &mut self.blocks);
        if qp.P.nzval.len() != self.qp_p.nzval.len() || qp.P.rowval != self.qp_p.rowval {
            return Err(QpError::Invalid {
                what: "transcription QP",
                detail: "the Hessian pattern differs from the one the backend was built for".into(),
            });
        }
        // The Hessian pattern is the backend's: the entries of each knot come from fixed slots,
        // already in order (zeros left out, as `sandwich` needs no more).
        for (e, slots) in self.p_entries.iter_mut().zip(&self.p_slots) {
            e.clear();
            let values = slots.iter().map(|&(p, r, c)| (r, c, qp.P.nzval[p]));
            e.extend(values.filter(|&(_, _, v)| v != 0.0));
        }
        for g in &mut self.grad {
            g.fill(0.0);
        }
        for (&(k, j), &q) in self.local.iter().zip(&qp.q) {
            self.grad[k][j] = q;
        }
        self.lb.copy_from_slice(&qp.lb);
        self.ub.copy_from_slice(&qp.ub);
        self.qp_p.nzval.copy_from_slice(&qp.P.nzval);
        self.qp_q.copy_from_slice(&qp.q);
        Ok(())
    }
}

/// One knot's Hessian entries as `(slot in P's values, row, column)`, local indices.
type KnotSlots = Vec<(usize, usize, usize)>;

/// Per knot, the slots of the Hessian `p`'s values with their `(row, column)` in local indices
/// (`local`: [`local_index`] of every variable), both triangles, sorted by column then row; an
/// entry that couples two knots is an error.
fn hessian_slots(
    p: &crate::qp::CscMatrix,
    local: &[(usize, usize)],
    n: usize,
) -> Result<Vec<KnotSlots>, QpError> {
    let mut slots = vec![Vec::new(); n + 1];
    for (c, &(kc, jc)) in local.iter().enumerate() {
        for slot in p.colptr[c]..p.colptr[c + 1] {
            let r = p.rowval[slot];
            let (kr, jr) = local[r];
            if kr != kc {
                return Err(QpError::Invalid {
                    what: "transcription QP",
                    detail: format!("Hessian entry ({r}, {c}) couples two knots"),
                });
            }
            let knot: &mut KnotSlots = &mut slots[kc];
            knot.push((slot, jr, jc));
            if jr != jc {
                knot.push((slot, jc, jr));
            }
        }
    }
    for knot in &mut slots {
        knot.sort_unstable_by_key(|&(_, r, c)| (c, r));
    }
    Ok(slots)
}

fn elimination_error(e: super::elimination::EliminationError) -> QpError {
    QpError::Backend { backend: "riccati", detail: e.to_string() }
}

/// `Γᵀ P Γ` for the symmetric `P` given by its entries (both triangles): only the rows of `Γ`
/// that `P` touches enter (a knot's cost involves the tracked positions, the independent
/// velocities and the efforts, not every variable of the knot group), gathered into compact
/// matrices for two blocked products.
fn sandwich(p: &[(usize, usize, f64)], gam: &DMatrix<f64>) -> DMatrix<f64> {
    let (rows, cols) = gam.shape();
    let mut index = vec![usize::MAX; rows];
    let mut used = Vec::new();
    for &(r, c, _) in p {
        for i in [r, c] {
            if index[i] == usize::MAX {
                index[i] = 0;
                used.push(i);
            }
        }
    }
    used.sort_unstable();
    for (i, &r) in used.iter().enumerate() {
        index[r] = i;
    }
    let nr = used.len();
    let g = DMatrix::from_fn(nr, cols, |i, j| gam[(used[i], j)]);
    // P on the used rows, dense: the tracked frames' Gauss-Newton term couples every position
    // they depend on, so P Γ as a blocked product beats the entry-wise one.
    let mut pd = DMatrix::zeros(nr, nr);
    for &(r, c, v) in p {
        pd[(index[r], index[c])] += v;
    }
    // P Γ, then Γᵀ (P Γ), by faer's sequential products (faster than nalgebra's on these
    // sizes, and no transposed copy of Γ).
    let mut pg = DMatrix::zeros(nr, cols);
    let mut h = DMatrix::zeros(cols, cols);
    faer::linalg::matmul::matmul(
        faer_mut(&mut pg),
        faer::Accum::Replace,
        faer_ref(&pd),
        faer_ref(&g),
        1.0,
        faer::Par::Seq,
    );
    faer::linalg::matmul::matmul(
        faer_mut(&mut h),
        faer::Accum::Replace,
        faer_ref(&g).transpose(),
        faer_ref(&pg),
        1.0,
        faer::Par::Seq,
    );
    h
}

/// A faer view of a nalgebra matrix.
fn faer_ref(m: &DMatrix<f64>) -> faer::MatRef<'_, f64> {
    faer::MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

/// A mutable faer view of a nalgebra matrix.
fn faer_mut(m: &mut DMatrix<f64>) -> faer::MatMut<'_, f64> {
    let (r, c) = m.shape();
    faer::MatMut::from_column_major_slice_mut(m.as_mut_slice(), r, c)
}

impl OcpQpSolver {
    /// The elimination of the loaded blocks: anew, or the kept one with the knots of the
    /// loaded plan redone; with, per knot, whether its elimination was kept.
    fn eliminate(&mut self) -> Result<(Elimination, Vec<bool>), QpError> {
        let l = &self.l;
        let kept = match (self.plan.take(), self.cache.take()) {
            (Some(plan), Some(mut e)) => e.update(l, &self.blocks, &plan).map(|()| {
                let kept = (0..=l.n).map(|k| !plan.elimination(k)).collect();
                (e, kept)
            }),
            _ => Elimination::new(l, &self.blocks, false).map(|e| (e, vec![false; l.n + 1])),
        };
        kept.map_err(elimination_error)
    }

    /// Builds the reduced OCP-QP of elimination `elim` (`kept`: the knots whose elimination is
    /// the last solve's): the reduced dynamics, the costs and the bounds through the maps;
    /// returns it with the per-knot affine maps.
    fn reduce(
        &mut self,
        elim: &Elimination,
        kept: &[bool],
    ) -> Result<(OcpQp, Vec<KnotMap>), QpError> {
        let l = &self.l;
        let offsets = elim.offsets(l, &self.blocks).map_err(elimination_error)?;
        let (mut stages, mut maps): (Vec<OcpStage>, Vec<KnotMap>) =
            (0..=l.n).into_par_iter().map(|k| self.stage_dynamics(elim, &offsets[k], k)).unzip();
        let mut cost_maps = std::mem::take(&mut self.cost_maps);
        cost_maps.resize(l.n + 1, None);
        self.map_costs_and_bounds(elim, kept, (&mut stages, &mut maps), &mut cost_maps);
        self.cost_maps = cost_maps;
        let x0 = DVector::zeros(elim.nx);
        Ok((OcpQp { stages, x0 }, maps))
    }

    /// Stage k's reduced dynamics and its knot map (costs and bounds still empty).
    fn stage_dynamics(
        &self,
        elim: &Elimination,
        off: &KnotOffset,
        k: usize,
    ) -> (OcpStage, KnotMap) {
        let (nx, na) = (elim.nx, self.l.na);
        let map = KnotMap { gamma0: off.gamma0.clone(), row_scales: Vec::new() };
        if k == self.l.n {
            return (OcpStage::zeros(nx, 0, 0, 0), map);
        }
        let mut st = OcpStage::zeros(nx, na, nx, 0);
        let (a, b, bv) = elim.dynamics(k, off);
        st.a = a;
        st.b = b;
        st.b_vec = bv;
        (st, map)
    }

    /// Costs `Γᵀ P Γ` (from `cost_maps` where the knot's `Γ` was `kept` and its `P` is
    /// unchanged; `cost_maps` then hold this solve's), `Γᵀ (P γ0 + g)` and every finite bound
    /// as a stage row (per knot, in parallel).
    fn map_costs_and_bounds(
        &self,
        elim: &Elimination,
        kept: &[bool],
        (stages, maps): (&mut [OcpStage], &mut [KnotMap]),
        cost_maps: &mut [Option<CostMap>],
    ) {
        let l = &self.l;
        let (nv, na, n, nx) = (l.nv, l.na, l.n, elim.nx);
        let knots = stages.par_iter_mut().zip(maps.par_iter_mut()).zip(cost_maps.par_iter_mut());
        knots.enumerate().for_each(|(k, ((st, m), cached))| {
            let p = &self.p_entries[k];
            let g = &self.grad[k];
            let (gam, gam0) = (&elim.knots[k].gamma, &m.gamma0);
            let kept_k = kept.get(k).copied().unwrap_or(false);
            let h = CostMap::hessian(cached.take(), kept_k, p, gam);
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
            for (local, global) in knot_variables(&self.l, k) {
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
            if self.receding {
                *cached = Some(CostMap { p: p.clone(), h });
            }
        });
    }

    /// Maps a reduced solution back: primal steps, bound multipliers, equality multipliers.
    fn recover(
        &mut self,
        maps: &[KnotMap],
        elim: &Elimination,
        sol: &crate::qp::ocp_qp::OcpSolution,
    ) -> Result<(), QpError> {
        let l = self.l.clone();
        let n = l.n;
        let (nv, na) = (l.nv, l.na);
        self.z.fill(0.0);
        for (k, (map, e)) in maps.iter().zip(&elim.knots).enumerate().take(n + 1) {
            let mut xi = sol.x[k].clone();
            if k < n {
                xi = DVector::from_iterator(
                    xi.len() + na,
                    xi.iter().copied().chain(sol.u[k].iter().copied()),
                );
            }
            let g = &e.gamma * &xi + &map.gamma0;
            for (local, global) in knot_variables(&self.l, k) {
                self.x[global] = g[local];
            }
            // Bound multipliers.
            if k < n {
                for a in 0..na {
                    self.z[l.u(k) + a] = sol.z_u[k][a];
                }
            }
            let mut r = 0;
            for (local, global) in knot_variables(&self.l, k) {
                if !(is_finite_bound(self.lb[global]) || is_finite_bound(self.ub[global])) {
                    continue;
                }
                let is_u = k < n && local >= 3 * nv && local < 3 * nv + na;
                if !is_u {
                    self.z[global] = sol.z_g[k][r] / maps[k].row_scales[r];
                    r += 1;
                }
            }
        }
        if !self.multipliers {
            return Ok(());
        }
        // w = P x + q + z; the multipliers solve Aᵀ y = −w (see `equality_multipliers`).
        let mut w = self.qp_q.clone();
        self.qp_p.sym_upper_mul_add(&self.x, &mut w);
        for (wi, zi) in w.iter_mut().zip(&self.z) {
            *wi += zi;
        }
        equality_multipliers(&l, &self.blocks, elim, &sol.pi, &w, &mut self.y)
            .map_err(|e| QpError::Backend { backend: "riccati", detail: e.to_string() })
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
        self.load(qp, None)
    }

    fn solve(&mut self) -> QpStatus {
        let t = Instant::now();
        let result = self.eliminate().and_then(|(elim, kept)| {
            let (qp, maps) = self.reduce(&elim, &kept)?;
            let t1 = Instant::now();
            let max_iter = self
                .iteration_limit
                .map_or(self.settings.max_iter, |n| n.min(self.settings.max_iter));
            let settings = IpmSettings { max_iter, ..self.settings.clone() };
            let (sol, status, _info) = solve_ocp_qp(&qp, &settings);
            let t2 = Instant::now();
            self.info.iterations = sol.iterations as u32;
            self.recover(&maps, &elim, &sol)?;
            if status != IpmStatus::NumericalError {
                self.cache = Some(elim);
            }
            self.info.reduce_time = (t1 - t).as_secs_f64();
            self.info.reduced_solve_time = (t2 - t1).as_secs_f64();
            self.info.recover_time = t2.elapsed().as_secs_f64();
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

    fn set_iteration_limit(&mut self, limit: Option<usize>) {
        self.iteration_limit = limit;
    }

    fn info(&self) -> QpInfo {
        self.info
    }

    fn name(&self) -> &'static str {
        "riccati"
    }
}
