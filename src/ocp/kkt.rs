//! The interior-point method's KKT backend for the lift transcription: each KKT system is
//! solved by the exact stage elimination (`ocp::elimination`) and a Riccati recursion
//! ([`crate::qp::lq`]), which is also the inertia test; the exact Hessian of the Lagrangian is
//! formed only in the directions the elimination keeps.
//!
//! The entry point here is [`StructuredKkt::new`], a [`KktBackend`] for
//! [`EulerTranscription`].
//!
//! # The exact Hessian, cheaply
//! The reduced Hessian of knot k is `Γ_kᵀ H_k Γ_k`. `Γ_k` maps `δq_k = Z_k y_k + p_k`: every
//! q-direction that survives the elimination is a column of `Z_k` (nz = nv − n_c of them). The
//! Lagrangian's curvature splits (`ocp::lagrangian`):
//! - everything involving q (`H_qq, H_vq, H_aq, H_λq`, with the loop, dynamics and tracking
//!   curvature) is needed only times `Z_k`: `H Z_k` by forward differences of the analytic knot
//!   gradient along the nz columns (one gradient evaluation each);
//! - `H_vv = ∂²(νᵀτ)/∂v²` in closed form ([`crate::algorithms::compute_rnea_velocity_hessian`]);
//! - `H_uu` (control cost) is diagonal; `H_aa = H_aλ = H_av = H_λλ = H_λv = 0` (τ is linear in
//!   a, the loop term linear in λ).
//!
//! Then `Γᵀ H Γ = E_yᵀ (Zᵀ H_qq Z) E_y + E_yᵀ T + Tᵀ E_y + Γ_vᵀ H_vv Γ_v + Γ_uᵀ H_uu Γ_u` with
//! `T = (H_vq Z)ᵀ Γ_v + (H_aq Z)ᵀ Γ_a + (H_λq Z)ᵀ Γ_λ`. A right-hand side adds the offsets `γ0_k`,
//! whose q-part `p_k` needs one more directional difference; multipliers are recovered with
//! `H dx`, whose rows outside the reduced space need one more ([`StructuredKkt::solve`]).
//!
//! # The rest of the system
//! `Σ + δ_w D` is diagonal in the original variables and mapped by `Γᵀ (·) Γ` (`D` = 1 on q and
//! v, `1/s_u²` on each effort with `s_u` its bound, as the variables' scales). Relaxed rows
//! (the restoration phase): the dynamics rows only; each gets the elastic control `e` with cost
//! `½ eᵀ R⁻¹ e` (`ocp::elimination`).

use super::elimination::{
    equality_multipliers, group_size, knot_variables, row_of, set_rhs, BlockMap, Elimination,
    KnotElimination, KnotOffset, Row, StageBlocks,
};
use super::lagrangian::{
    control_hessian, gauss_newton_qq, gauss_newton_vv, knot_gradient, velocity_hessian,
    KnotGradient, KnotMultipliers, KnotPoint,
};
use super::layout::Layout;
use super::transcription::EulerTranscription;
use crate::ipm::{Inertia, KktBackend, KktDiagonal, KktError, KktPoint};
use crate::model::Data;
use crate::nlp::Nlp;
use crate::qp::lq::{LqFactor, LqStage};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::time::Instant;

/// Time spent in the backend's parts, seconds (cumulative).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct KktTiming {
    /// Exact Hessian: knot gradients along the null-space directions, the closed-form blocks.
    pub hessian: f64,
    /// Elimination (null spaces, dynamics factors, maps).
    pub elimination: f64,
    /// Reduced Hessians `Γᵀ H Γ` and metrics `Γᵀ D Γ`.
    pub reduction: f64,
    /// Stage matrices with `Σ`, `δ_w` and the Riccati factorizations.
    pub factorization: f64,
    /// Right-hand sides: offsets, their Hessian products, the Riccati solves, recovery.
    pub solve: f64,
}

/// The curvature of one knot's Lagrangian at the current point, or a blend of its
/// Gauss-Newton model and the exact one ([`KnotCurvature::blend`]).
#[derive(Clone, Debug)]
struct KnotCurvature {
    /// The knot's point and gradient (k ≥ 1), the base of the differences.
    point: Option<(KnotPoint, KnotGradient)>,
    /// `H Z_k` rows (q, v, a, λ) (k ≥ 1).
    hz: Option<KnotGradientMatrix>,
    /// `H_vv` (k ≥ 1).
    hvv: DMatrix<f64>,
    /// Diagonal of `H_uu` (k < N).
    huu: DVector<f64>,
    /// The Gauss-Newton model's `H_qq` (tracking `Jᵀ W J` and posture; k ≥ 1) and `H_vv`
    /// (velocity cost, diagonal).
    gn_qq: Option<DMatrix<f64>>,
    gn_vv: DVector<f64>,
    /// Weight of the exact curvature beyond the model (1 for the exact Hessian).
    beta: f64,
}

impl KnotCurvature {
    /// `model + beta (exact − model)` (`self` exact, with `z` its knot's null-space basis).
    fn blend(&self, beta: f64, z: &DMatrix<f64>) -> Self {
        let mut out = self.clone();
        out.beta = beta;
        if beta == 1.0 {
            return out;
        }
        if let (Some(hz), Some(gn)) = (&self.hz, &self.gn_qq) {
            let gz = gn * z;
            out.hz = Some(KnotGradientMatrix {
                q: &gz + (&hz.q - &gz) * beta,
                v: &hz.v * beta,
                a: &hz.a * beta,
                lambda: &hz.lambda * beta,
            });
            let mut hvv = &self.hvv * beta;
            for i in 0..self.gn_vv.len() {
                hvv[(i, i)] += (1.0 - beta) * self.gn_vv[i];
            }
            out.hvv = hvv;
        }
        out
    }

    /// The blend applied to a difference `d ≈ H_exact (dq, ...)`: `model (dq) + beta (d − model
    /// (dq))`, the model acting on the q-part only (its other blocks vanish off the diagonal of
    /// v, which the differences never probe).
    fn blend_difference(&self, d: KnotGradient, dq: &[f64]) -> KnotGradient {
        if self.beta == 1.0 {
            return d;
        }
        let b = self.beta;
        let gq = match (&self.gn_qq, dq.is_empty()) {
            (Some(gn), false) => gn * DVector::from_column_slice(dq),
            _ => DVector::zeros(d.q.len()),
        };
        KnotGradient { q: &gq + (&d.q - &gq) * b, v: d.v * b, a: d.a * b, lambda: d.lambda * b }
    }
}

/// `H Z` split by row blocks.
#[derive(Clone, Debug)]
struct KnotGradientMatrix {
    q: DMatrix<f64>,
    v: DMatrix<f64>,
    a: DMatrix<f64>,
    lambda: DMatrix<f64>,
}

/// One elimination with its reduced curvature and metric.
struct Reduced {
    elim: Elimination,
    /// `Γᵀ H Γ` per knot for the exact Hessian and for its Gauss-Newton model.
    hess: Vec<DMatrix<f64>>,
    hess_model: Vec<DMatrix<f64>>,
    /// `Γᵀ D Γ` per knot.
    metric: Vec<DMatrix<f64>>,
    /// Dense rows of the reduced dynamics: `F_k`, `G_k` (k < N).
    f: Vec<DMatrix<f64>>,
    g: Vec<DMatrix<f64>>,
}

/// The last factorization.
struct Factored {
    relaxed: bool,
    /// Weight of the exact curvature beyond the Gauss-Newton model.
    beta: f64,
    factor: LqFactor,
    /// `Σ + δ_w D` in the original variables.
    diag: Vec<f64>,
}

/// Cache of the stage matrices without `δ_w` for one `(Σ, R)`.
struct BaseStages {
    sigma: Vec<f64>,
    rows: Option<Vec<f64>>,
    beta: f64,
    stages: Vec<DMatrix<f64>>,
}

/// KKT backend of the lift transcription (see the [module documentation](self)).
pub struct StructuredKkt {
    l: Layout,
    block_map: BlockMap,
    blocks: Vec<StageBlocks>,
    datas: Vec<Data>,
    /// `D` on the efforts.
    u_metric: Vec<f64>,
    /// Per iterate.
    x: Vec<f64>,
    lambda: Vec<f64>,
    sigma_f: f64,
    curvature: Vec<KnotCurvature>,
    plain: Option<Reduced>,
    relaxed: Option<Reduced>,
    base: Option<BaseStages>,
    factored: Option<Factored>,
    timing: KktTiming,
    deadline: Option<Instant>,
}

fn eval_err(e: crate::Error) -> KktError {
    KktError::Evaluation(e.to_string())
}

/// `Σ_r s_r Γ_rᵀ Γ_r` over rows `r0..r0 + len` of `gamma` with weights `s` (entries 0 skipped).
fn weighted_gram(gamma: &DMatrix<f64>, r0: usize, s: &[f64]) -> Option<DMatrix<f64>> {
    let rows: Vec<usize> = (0..s.len()).filter(|&i| s[i] != 0.0).collect();
    if rows.is_empty() {
        return None;
    }
    let nc = gamma.ncols();
    let w =
        DMatrix::from_fn(rows.len(), nc, |i, j| s[rows[i]].abs().sqrt() * gamma[(r0 + rows[i], j)]);
    let mut g = w.transpose() * &w;
    // Negative weights (never used by the solver) would need signs: keep the exact form.
    if rows.iter().any(|&i| s[i] < 0.0) {
        g = DMatrix::zeros(nc, nc);
        for &i in &rows {
            let r = gamma.row(r0 + i);
            g += s[i] * r.transpose() * r;
        }
    }
    Some(g)
}

/// `Γᵀ diag(s) Γ` for the knot group's diagonal `s` (local order `[q, v, a, u, λ]`), using the
/// structure of Γ's row blocks.
fn gamma_diag_gamma(l: &Layout, gamma: &DMatrix<f64>, s: &[f64], k: usize) -> DMatrix<f64> {
    let nc = gamma.ncols();
    let mut out = DMatrix::zeros(nc, nc);
    let nv = l.nv;
    let blocks: Vec<(usize, usize)> = if k < l.n {
        vec![(0, nv), (nv, nv), (2 * nv, nv), (3 * nv, l.na), (3 * nv + l.na, l.nc)]
    } else {
        vec![(0, nv), (nv, nv)]
    };
    for (r0, len) in blocks {
        if let Some(g) = weighted_gram(gamma, r0, &s[r0..r0 + len]) {
            out += g;
        }
    }
    out
}

impl StructuredKkt {
    /// A backend for `nlp` (the Jacobian pattern is checked against the stage structure).
    pub fn new(nlp: &EulerTranscription) -> Result<Self, KktError> {
        let l = nlp.layout().clone();
        let jp = nlp.jacobian_pattern();
        let mut scales = vec![1.0; nlp.num_variables()];
        nlp.variable_scales(&mut scales);
        let u_metric = (0..l.na)
            .map(|a| if l.n > 0 { 1.0 / (scales[l.u(0) + a] * scales[l.u(0) + a]) } else { 1.0 })
            .collect();
        let model = &nlp.problem().model;
        Ok(Self {
            block_map: BlockMap::new(&l, &jp.rows, &jp.cols),
            blocks: (0..l.n).map(|_| StageBlocks::zeros(l.nv, l.na, l.nc)).collect(),
            datas: vec![model.create_data(); l.n + 1],
            u_metric,
            x: Vec::new(),
            lambda: Vec::new(),
            sigma_f: 0.0,
            curvature: Vec::new(),
            plain: None,
            relaxed: None,
            base: None,
            factored: None,
            timing: KktTiming::default(),
            deadline: None,
            l,
        })
    }

    /// Cumulative time of the backend's parts.
    pub fn timing(&self) -> KktTiming {
        self.timing
    }

    /// The curvature of every knot at the current point (`hessian` false: zero).
    fn curvature(&mut self, nlp: &EulerTranscription, hessian: bool) -> Result<(), KktError> {
        let t = Instant::now();
        let l = &self.l;
        let problem = nlp.problem();
        let zs: Vec<&DMatrix<f64>> = match &self.plain {
            Some(r) => r.elim.knots.iter().map(|k| &k.z).collect(),
            None => return Err(KktError::Numerical("curvature before elimination".into())),
        };
        let (x, lambda, sigma) = (&self.x, &self.lambda, self.sigma_f);
        let nz = l.nv - l.nc;
        let deadline = self.deadline;
        let late = move || deadline.is_some_and(|d| Instant::now() > d);
        self.curvature = self
            .datas
            .par_iter_mut()
            .enumerate()
            .map(|(k, data)| -> Result<KnotCurvature, KktError> {
                let (nv, na, nc) = (l.nv, l.na, l.nc);
                let m = KnotMultipliers::of(l, lambda, sigma, k);
                let huu = if k < l.n && hessian {
                    control_hessian(problem, sigma)
                } else {
                    DVector::zeros(if k < l.n { na } else { 0 })
                };
                if k == 0 {
                    return Ok(KnotCurvature {
                        point: None,
                        hz: None,
                        hvv: DMatrix::zeros(0, 0),
                        huu,
                        gn_qq: None,
                        gn_vv: DVector::zeros(0),
                        beta: 1.0,
                    });
                }
                if !hessian {
                    let hz = KnotGradientMatrix {
                        q: DMatrix::zeros(nv, nz),
                        v: DMatrix::zeros(nv, nz),
                        a: DMatrix::zeros(nv, nz),
                        lambda: DMatrix::zeros(nc, nz),
                    };
                    return Ok(KnotCurvature {
                        point: None,
                        hz: Some(hz),
                        hvv: DMatrix::zeros(nv, nv),
                        huu,
                        gn_qq: Some(DMatrix::zeros(nv, nv)),
                        gn_vv: DVector::zeros(nv),
                        beta: 1.0,
                    });
                }
                let pt = KnotPoint::of(l, x, k);
                let g0 = knot_gradient(problem, l, data, k, &pt, &m).map_err(eval_err)?;
                let gn_qq = gauss_newton_qq(problem, l, data, k, sigma).map_err(eval_err)?;
                let gn_vv = gauss_newton_vv(problem, l, k, sigma);
                let z = zs[k];
                let mut hz = KnotGradientMatrix {
                    q: DMatrix::zeros(nv, nz),
                    v: DMatrix::zeros(nv, nz),
                    a: DMatrix::zeros(nv, nz),
                    lambda: DMatrix::zeros(nc, nz),
                };
                // Unit directions: every joint moves by at most FORWARD_STEP max(1, |q|∞).
                let h =
                    crate::numdiff::FORWARD_STEP * pt.q.iter().fold(1.0f64, |a, v| a.max(v.abs()));
                for j in 0..nz {
                    if late() {
                        return Err(KktError::TimeLimit);
                    }
                    let dq: Vec<f64> = z.column(j).iter().copied().collect();
                    let moved = pt.moved(h, &dq, &[], &[], &[]);
                    let g = knot_gradient(problem, l, data, k, &moved, &m).map_err(eval_err)?;
                    let d = g.difference(&g0, h);
                    hz.q.set_column(j, &d.q);
                    hz.v.set_column(j, &d.v);
                    hz.a.set_column(j, &d.a);
                    hz.lambda.set_column(j, &d.lambda);
                }
                let hvv = velocity_hessian(problem, l, data, k, &pt.q, &m).map_err(eval_err)?;
                Ok(KnotCurvature {
                    point: Some((pt, g0)),
                    hz: Some(hz),
                    hvv,
                    huu,
                    gn_qq: Some(gn_qq),
                    gn_vv,
                    beta: 1.0,
                })
            })
            .collect::<Result<_, _>>()?;
        self.timing.hessian += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// `H d` at knot k along `d = (dq, dv, da, dλ)` by a forward difference of the knot
    /// gradient (zero for k = 0 or without curvature).
    fn hessian_times(
        problem: &super::problem::LiftProblem,
        l: &Layout,
        data: &mut Data,
        c: &KnotCurvature,
        m: &KnotMultipliers<'_>,
        k: usize,
        d: [&[f64]; 4],
    ) -> Result<Option<KnotGradient>, KktError> {
        let Some((pt, g0)) = &c.point else {
            return Ok(None);
        };
        // The step moves every component by at most FORWARD_STEP relative to its magnitude.
        let mut rel = 0.0f64;
        for (x, dx) in [&pt.q, &pt.v, &pt.a, &pt.lambda].into_iter().zip(d) {
            for (xi, di) in x.iter().zip(dx) {
                rel = rel.max(di.abs() / xi.abs().max(1.0));
            }
        }
        if rel == 0.0 {
            return Ok(None);
        }
        let h = crate::numdiff::FORWARD_STEP / rel;
        let moved = pt.moved(h, d[0], d[1], d[2], d[3]);
        let g = knot_gradient(problem, l, data, k, &moved, m).map_err(eval_err)?;
        Ok(Some(c.blend_difference(g.difference(g0, h), d[0])))
    }

    /// Eliminates (relaxed or not) and maps the curvature and the metric.
    fn reduce(&mut self, relaxed: bool) -> Result<Reduced, KktError> {
        let t = Instant::now();
        let elim = Elimination::new(&self.l, &self.blocks, relaxed)
            .map_err(|e| KktError::Jacobian(e.to_string()))?;
        self.timing.elimination += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let r = self.map_reduced(elim);
        self.timing.reduction += t.elapsed().as_secs_f64();
        Ok(r)
    }

    /// The reduced curvature and metric of an elimination.
    fn map_reduced(&self, elim: Elimination) -> Reduced {
        let l = &self.l;
        let nz = elim.nz;
        // Per knot: (exact, model) reduced Hessians and the reduced metric.
        type KnotParts = ((DMatrix<f64>, DMatrix<f64>), DMatrix<f64>);
        let parts: Vec<KnotParts> = (0..=l.n)
            .into_par_iter()
            .map(|k| {
                let e = &elim.knots[k];
                let c = self.curvature.get(k);
                let zero = || DMatrix::zeros(e.gamma.ncols(), e.gamma.ncols());
                let hess = c.map_or_else(zero, |c| reduced_hessian(l, e, c, k, nz));
                let model =
                    c.map_or_else(zero, |c| reduced_hessian(l, e, &c.blend(0.0, &e.z), k, nz));
                let mut d = vec![0.0; group_size(l, k)];
                if k >= 1 {
                    d[..2 * l.nv].fill(1.0);
                }
                if k < l.n {
                    d[3 * l.nv..3 * l.nv + l.na].copy_from_slice(&self.u_metric);
                }
                ((hess, model), gamma_diag_gamma(l, &e.gamma, &d, k))
            })
            .collect();
        let (hm, metric): (Vec<_>, Vec<_>) = parts.into_iter().unzip();
        let (hess, hess_model) = hm.into_iter().unzip();
        let f = (0..l.n).map(|k| elim.knots[k].fx.rows(0, nz).into_owned()).collect();
        let g = (0..l.n).map(|k| elim.knots[k].fw.rows(0, nz).into_owned()).collect();
        Reduced { elim, hess, hess_model, metric, f, g }
    }

    /// The group-local entries of a global vector at knot k.
    fn group_values(&self, v: &[f64], k: usize) -> Vec<f64> {
        local_values(&self.l, v, k)
    }
}

/// `Γᵀ H Γ` of knot k from its curvature (see the module documentation).
fn reduced_hessian(
    l: &Layout,
    e: &KnotElimination,
    c: &KnotCurvature,
    k: usize,
    nz: usize,
) -> DMatrix<f64> {
    let (nv, na, nc) = (l.nv, l.na, l.nc);
    let g = &e.gamma;
    let nxi = g.ncols();
    let mut h = DMatrix::zeros(nxi, nxi);
    if let Some(hz) = &c.hz {
        let z = &e.z;
        let cq = z.transpose() * &hz.q;
        let cq = (&cq + cq.transpose()) * 0.5;
        let gv = g.rows(nv, nv);
        let mut t = hz.v.transpose() * gv;
        if k < l.n {
            t += hz.a.transpose() * g.rows(2 * nv, nv);
            if nc > 0 {
                t += hz.lambda.transpose() * g.rows(3 * nv + na, nc);
            }
        }
        {
            let mut top = h.view_mut((0, 0), (nz, nxi));
            top += &t;
        }
        {
            let mut left = h.view_mut((0, 0), (nxi, nz));
            left += t.transpose();
        }
        {
            let mut yy = h.view_mut((0, 0), (nz, nz));
            yy += cq;
        }
        h += gv.transpose() * (&c.hvv * gv);
    }
    if k < l.n {
        let nx = nxi - (e.fw.ncols());
        for i in 0..na {
            h[(nx + i, nx + i)] += c.huu[i];
        }
    }
    (&h + h.transpose()) * 0.5
}

impl KktBackend<EulerTranscription> for StructuredKkt {
    fn name(&self) -> &'static str {
        "structured (stage elimination + Riccati)"
    }

    fn relaxable_rows(&self) -> Vec<bool> {
        (0..self.l.num_constraints()).map(|r| matches!(row_of(&self.l, r), Row::D(..))).collect()
    }

    fn has_convex_model(&self) -> bool {
        true
    }

    fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }

    fn update(
        &mut self,
        nlp: &mut EulerTranscription,
        point: &KktPoint<'_>,
    ) -> Result<(), KktError> {
        self.block_map.load(point.jacobian, &mut self.blocks).map_err(|(r, c)| {
            KktError::Jacobian(format!("unexpected entry at row {r}, column {c}"))
        })?;
        self.x = point.x.to_vec();
        self.lambda = point.lambda.to_vec();
        self.sigma_f = point.obj_factor;
        self.factored = None;
        self.base = None;
        self.relaxed = None;
        let t = Instant::now();
        // The plain elimination first (its null spaces are the Hessian's directions), then the
        // curvature, then the reduced Hessians.
        let elim = Elimination::new(&self.l, &self.blocks, false)
            .map_err(|e| KktError::Jacobian(e.to_string()))?;
        self.timing.elimination += t.elapsed().as_secs_f64();
        self.plain = Some(Reduced {
            elim,
            hess: Vec::new(),
            hess_model: Vec::new(),
            metric: Vec::new(),
            f: Vec::new(),
            g: Vec::new(),
        });
        self.curvature(nlp, point.hessian)?;
        let t = Instant::now();
        let elim = self.plain.take().map(|r| r.elim);
        let elim = elim.ok_or_else(|| KktError::Numerical("no elimination".into()))?;
        self.plain = Some(self.map_reduced(elim));
        self.timing.reduction += t.elapsed().as_secs_f64();
        Ok(())
    }

    fn factor(&mut self, diag: &KktDiagonal<'_>) -> Result<Inertia, KktError> {
        let t = Instant::now();
        let l = self.l.clone();
        let relaxed = diag.rows.is_some_and(|r| r.iter().any(|&v| v != 0.0));
        if relaxed {
            let r = diag.rows.unwrap_or(&[]);
            for (i, &v) in r.iter().enumerate() {
                let is_d = matches!(row_of(&l, i), Row::D(..));
                let positive = v > 0.0; // false for NaN
                if (is_d && !positive) || (!is_d && v != 0.0) {
                    return Err(KktError::Unsupported(format!(
                        "row {i} ({:?}): relaxed rows must be exactly the dynamics rows, with R > 0",
                        row_of(&l, i)
                    )));
                }
            }
            if self.relaxed.is_none() {
                self.relaxed = Some(self.reduce(true)?);
            }
        }
        let beta = diag.curvature.clamp(0.0, 1.0);
        let same_base = self.base.as_ref().is_some_and(|b| {
            b.sigma == diag.sigma
                && b.rows.as_deref() == diag.rows.filter(|_| relaxed)
                && b.beta == beta
        });
        if !same_base {
            let red = if relaxed { self.relaxed.as_ref() } else { self.plain.as_ref() };
            let red = red.ok_or_else(|| KktError::Numerical("factor before update".into()))?;
            let stages: Vec<DMatrix<f64>> = (0..=l.n)
                .into_par_iter()
                .map(|k| {
                    let e = &red.elim.knots[k];
                    let s = self.group_values(diag.sigma, k);
                    let mut h = if beta == 1.0 {
                        red.hess[k].clone()
                    } else {
                        &red.hess_model[k] + (&red.hess[k] - &red.hess_model[k]) * beta
                    };
                    h += gamma_diag_gamma(&l, &e.gamma, &s, k);
                    if relaxed && k < l.n {
                        let r = diag.rows.unwrap_or(&[]);
                        let nx = red.elim.nx;
                        for i in 0..l.nv {
                            h[(nx + l.na + i, nx + l.na + i)] += 1.0 / r[l.dyn_row(k) + i];
                        }
                    }
                    h
                })
                .collect();
            self.base = Some(BaseStages {
                sigma: diag.sigma.to_vec(),
                rows: diag.rows.filter(|_| relaxed).map(|r| r.to_vec()),
                beta,
                stages,
            });
        }
        let red = if relaxed { self.relaxed.as_ref() } else { self.plain.as_ref() };
        let (Some(red), Some(base)) = (red, self.base.as_ref()) else {
            return Err(KktError::Numerical("factor before update".into()));
        };
        let h: Vec<DMatrix<f64>> = base
            .stages
            .par_iter()
            .zip(&red.metric)
            .map(|(b, m)| if diag.delta_w > 0.0 { b + m * diag.delta_w } else { b.clone() })
            .collect();
        let stages: Vec<LqStage<'_>> =
            (0..=l.n).map(|k| LqStage { h: &h[k], f: red.f.get(k), g: red.g.get(k) }).collect();
        let result = LqFactor::new(&stages);
        self.timing.factorization += t.elapsed().as_secs_f64();
        match result {
            Ok(factor) => {
                let mut d = diag.sigma.to_vec();
                for k in 0..=l.n {
                    for (local, global) in knot_variables(&l, k) {
                        let dm = if local < 2 * l.nv {
                            1.0
                        } else if k < l.n && (3 * l.nv..3 * l.nv + l.na).contains(&local) {
                            self.u_metric[local - 3 * l.nv]
                        } else {
                            0.0
                        };
                        d[global] += diag.delta_w * dm;
                    }
                }
                self.factored = Some(Factored { relaxed, beta, factor, diag: d });
                Ok(Inertia::Correct)
            }
            Err(e) => {
                self.factored = None;
                Ok(Inertia::Wrong {
                    detail: format!("Riccati stage {} not positive definite", e.stage),
                })
            }
        }
    }

    fn solve(
        &mut self,
        nlp: &mut EulerTranscription,
        rx: &[f64],
        rc: &[f64],
        dx: &mut [f64],
        dlam: &mut [f64],
    ) -> Result<(), KktError> {
        let t = Instant::now();
        let l = self.l.clone();
        let b: Vec<f64> = rc.iter().map(|v| -v).collect();
        set_rhs(&l, &b, &mut self.blocks);
        let fact = self
            .factored
            .as_ref()
            .ok_or_else(|| KktError::Numerical("solve before factor".into()))?;
        let red = if fact.relaxed { self.relaxed.as_ref() } else { self.plain.as_ref() };
        let red = red.ok_or_else(|| KktError::Numerical("solve before update".into()))?;
        let elim = &red.elim;
        let offsets =
            elim.offsets(&l, &self.blocks).map_err(|e| KktError::Jacobian(e.to_string()))?;
        let blended: Vec<KnotCurvature>;
        let curvature = if fact.beta == 1.0 {
            &self.curvature
        } else {
            blended = self
                .curvature
                .par_iter()
                .enumerate()
                .map(|(k, c)| c.blend(fact.beta, &elim.knots[k].z))
                .collect();
            &blended
        };
        let cx = SolveContext {
            problem: nlp.problem(),
            l: &l,
            elim,
            offsets: &offsets,
            curvature,
            lambda: &self.lambda,
            sigma: self.sigma_f,
        };
        let hp = cx.curvature_times_p(&mut self.datas)?;
        let rhs = cx.stage_rhs(&hp, rx, &fact.diag);
        let (xs, us, pi) = fact.factor.solve(&rhs.gx, &rhs.gu, &rhs.cs);
        let steps = cx.knot_steps(&xs, &us);
        dx.fill(0.0);
        for (k, gk) in steps.groups.iter().enumerate() {
            for (local, global) in knot_variables(&l, k) {
                dx[global] = gk[local];
            }
        }
        let w = cx.stationarity_residual(&mut self.datas, &steps, &hp, rx, &fact.diag, dx)?;
        equality_multipliers(&l, &self.blocks, elim, &pi, &w, dlam)
            .map_err(|e| KktError::Jacobian(e.to_string()))?;
        self.timing.solve += t.elapsed().as_secs_f64();
        Ok(())
    }
}

/// What the steps of one KKT solve share: the problem, the elimination in use with the offsets
/// of this right-hand side, the curvature (blended by the factorization's `β`) and the
/// multipliers it was computed with.
struct SolveContext<'a> {
    problem: &'a super::problem::LiftProblem,
    l: &'a Layout,
    elim: &'a Elimination,
    offsets: &'a [KnotOffset],
    curvature: &'a [KnotCurvature],
    lambda: &'a [f64],
    sigma: f64,
}

/// The right-hand side of the stage LQ: per knot the reduced gradients in the stage state and
/// input (k < N), and the dynamics constants (k < N).
struct StageRhs {
    gx: Vec<DVector<f64>>,
    gu: Vec<DVector<f64>>,
    cs: Vec<DVector<f64>>,
}

/// The primal step per knot: in stage coordinates `ξ_k = (x_k, u_k)` and in the knot's variable
/// group, `Γ_k ξ_k + γ0_k`.
struct KnotSteps {
    xis: Vec<DVector<f64>>,
    groups: Vec<DVector<f64>>,
}

impl SolveContext<'_> {
    fn multipliers(&self, k: usize) -> KnotMultipliers<'_> {
        KnotMultipliers::of(self.l, self.lambda, self.sigma, k)
    }

    /// `H p_k` per knot along the q-direction `p_k` of the offsets (`None` without curvature).
    fn curvature_times_p(&self, datas: &mut [Data]) -> Result<Vec<Option<KnotGradient>>, KktError> {
        datas
            .par_iter_mut()
            .enumerate()
            .map(|(k, data)| {
                let Some(c) = self.curvature.get(k) else { return Ok(None) };
                let m = self.multipliers(k);
                let p = self.offsets[k].p.as_slice();
                StructuredKkt::hessian_times(
                    self.problem,
                    self.l,
                    data,
                    c,
                    &m,
                    k,
                    [p, &[], &[], &[]],
                )
            })
            .collect()
    }

    /// The reduced gradients `Γᵀ (r_x + Σ γ0) (+ the curvature's Γᵀ H γ0)` split into stage state
    /// and input, and the dynamics constants.
    fn stage_rhs(&self, hp: &[Option<KnotGradient>], rx: &[f64], diag: &[f64]) -> StageRhs {
        let (l, elim) = (self.l, self.elim);
        let (nz, nx) = (elim.nz, elim.nx);
        let parts: Vec<(DVector<f64>, DVector<f64>, DVector<f64>)> = (0..=l.n)
            .into_par_iter()
            .map(|k| {
                let e = &elim.knots[k];
                let off = &self.offsets[k];
                let r = local_values(l, rx, k);
                let s = local_values(l, diag, k);
                let mut w = DVector::from_iterator(
                    r.len(),
                    (0..r.len()).map(|i| r[i] + s[i] * off.gamma0[i]),
                );
                let mut g = e.gamma.tr_mul(&w);
                if let Some(c) = self.curvature.get(k) {
                    add_curvature_gradient(l, e, c, hp[k].as_ref(), off, k, nz, &mut g, &mut w);
                }
                let nxi = g.len();
                let gx = g.rows(0, nx).into_owned();
                let gu = g.rows(nx, nxi - nx).into_owned();
                let cvec =
                    if k < l.n { off.f0.rows(0, nz).into_owned() } else { DVector::zeros(0) };
                (gx, gu, cvec)
            })
            .collect();
        StageRhs {
            gx: parts.iter().map(|g| g.0.clone()).collect(),
            gu: parts.iter().take(l.n).map(|g| g.1.clone()).collect(),
            cs: parts.iter().take(l.n).map(|g| g.2.clone()).collect(),
        }
    }

    /// The knot steps from the LQ solution's states `xs` and inputs `us`.
    fn knot_steps(&self, xs: &[DVector<f64>], us: &[DVector<f64>]) -> KnotSteps {
        let (l, elim) = (self.l, self.elim);
        let nx = elim.nx;
        let xis: Vec<DVector<f64>> = (0..=l.n)
            .map(|k| {
                if k < l.n {
                    DVector::from_iterator(
                        nx + us[k].len(),
                        xs[k].iter().chain(us[k].iter()).copied(),
                    )
                } else {
                    xs[k].clone()
                }
            })
            .collect();
        let groups =
            (0..=l.n).map(|k| &elim.knots[k].gamma * &xis[k] + &self.offsets[k].gamma0).collect();
        KnotSteps { xis, groups }
    }

    /// The stationarity residual `w = (H + Σ + δD) dx + r_x` (global order), from which the
    /// equality multipliers follow.
    fn stationarity_residual(
        &self,
        datas: &mut [Data],
        steps: &KnotSteps,
        hp: &[Option<KnotGradient>],
        rx: &[f64],
        diag: &[f64],
        dx: &[f64],
    ) -> Result<Vec<f64>, KktError> {
        let (l, elim) = (self.l, self.elim);
        let hdx: Vec<Vec<f64>> = datas
            .par_iter_mut()
            .enumerate()
            .map(|(k, data)| {
                let Some(c) = self.curvature.get(k) else { return Ok(vec![0.0; group_size(l, k)]) };
                let m = self.multipliers(k);
                hessian_times_step(
                    self.problem,
                    l,
                    data,
                    c,
                    &m,
                    k,
                    &steps.groups[k],
                    &steps.xis[k],
                    &elim.knots[k],
                    hp[k].as_ref(),
                    elim.nz,
                )
            })
            .collect::<Result<_, KktError>>()?;
        let mut w = vec![0.0; rx.len()];
        for (k, hk) in hdx.iter().enumerate() {
            for (local, global) in knot_variables(l, k) {
                w[global] = rx[global] + diag[global] * dx[global] + hk[local];
            }
        }
        Ok(w)
    }
}

/// The group-local entries of a global vector at knot k.
fn local_values(l: &Layout, v: &[f64], k: usize) -> Vec<f64> {
    let mut out = vec![0.0; group_size(l, k)];
    for (local, global) in knot_variables(l, k) {
        out[local] = v[global];
    }
    out
}

/// Adds the curvature's contribution `Γᵀ H γ0` to a reduced gradient `g` (from `H Z`, `H_vv`,
/// `H_uu` and `H p`, see the module documentation).
#[allow(clippy::too_many_arguments)]
fn add_curvature_gradient(
    l: &Layout,
    e: &KnotElimination,
    c: &KnotCurvature,
    hp: Option<&KnotGradient>,
    off: &KnotOffset,
    k: usize,
    nz: usize,
    g: &mut DVector<f64>,
    _w: &mut DVector<f64>,
) {
    let (nv, na, nc) = (l.nv, l.na, l.nc);
    let g0 = &off.gamma0;
    let gam = &e.gamma;
    if let Some(hz) = &c.hz {
        let g0v = g0.rows(nv, nv);
        let mut top = hz.q.tr_mul(&off.p) + hz.v.tr_mul(&g0v);
        if k < l.n {
            top += hz.a.tr_mul(&g0.rows(2 * nv, nv));
            if nc > 0 {
                top += hz.lambda.tr_mul(&g0.rows(3 * nv + na, nc));
            }
        }
        {
            let mut gy = g.rows_mut(0, nz);
            gy += top;
        }
        let mut hv = &c.hvv * g0v;
        if let Some(hp) = hp {
            hv += &hp.v;
        }
        *g += gam.rows(nv, nv).tr_mul(&hv);
        if let Some(hp) = hp {
            if k < l.n {
                *g += gam.rows(2 * nv, nv).tr_mul(&hp.a);
                if nc > 0 {
                    *g += gam.rows(3 * nv + na, nc).tr_mul(&hp.lambda);
                }
            }
        }
    }
    if k < l.n {
        let hu = c.huu.component_mul(&g0.rows(3 * nv, na));
        *g += gam.rows(3 * nv, na).tr_mul(&hu);
    }
}

/// `H dx` for knot k's group (local order), from `H Z`, `H p`, `H_vv`, `H_uu` and one forward
/// difference for the q-rows' remaining terms `H_qv δv + H_qa δa + H_qλ δλ`.
#[allow(clippy::too_many_arguments)]
fn hessian_times_step(
    problem: &super::problem::LiftProblem,
    l: &Layout,
    data: &mut Data,
    c: &KnotCurvature,
    m: &KnotMultipliers<'_>,
    k: usize,
    group: &DVector<f64>,
    xi: &DVector<f64>,
    e: &KnotElimination,
    hp: Option<&KnotGradient>,
    nz: usize,
) -> Result<Vec<f64>, KktError> {
    let (nv, na, nc) = (l.nv, l.na, l.nc);
    let mut out = vec![0.0; group_size(l, k)];
    if k < l.n {
        for i in 0..na {
            out[3 * nv + i] = c.huu[i] * group[3 * nv + i];
        }
    }
    let Some(hz) = &c.hz else { return Ok(out) };
    let y = xi.rows(0, nz);
    let dv = group.rows(nv, nv).into_owned();
    let (da, dl) = if k < l.n {
        (group.rows(2 * nv, nv).into_owned(), group.rows(3 * nv + na, nc).into_owned())
    } else {
        (DVector::zeros(0), DVector::zeros(0))
    };
    let rest = StructuredKkt::hessian_times(
        problem,
        l,
        data,
        c,
        m,
        k,
        [&[], dv.as_slice(), da.as_slice(), dl.as_slice()],
    )?;
    let mut q = &hz.q * y;
    let mut v = &hz.v * y + &c.hvv * &dv;
    let mut a = &hz.a * y;
    let mut lam = &hz.lambda * y;
    if let Some(hp) = hp {
        q += &hp.q;
        v += &hp.v;
        a += &hp.a;
        lam += &hp.lambda;
    }
    if let Some(r) = &rest {
        q += &r.q;
    }
    out[..nv].copy_from_slice(q.as_slice());
    out[nv..2 * nv].copy_from_slice(v.as_slice());
    if k < l.n {
        out[2 * nv..3 * nv].copy_from_slice(a.as_slice());
        out[3 * nv + na..3 * nv + na + nc].copy_from_slice(lam.as_slice());
    }
    let _ = e;
    Ok(out)
}
