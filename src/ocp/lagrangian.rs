//! The Lagrangian of the transcription knot by knot: its gradient in the knot's variables at
//! any point (the building block of the exact Hessian by directional differences, see
//! [`super::kkt`]) and the parts of its Hessian known in closed form.
//!
//! The entry point here is [`knot_gradient`]. At knot k the Lagrangian terms in the knot's
//! variables `(q, v, a, u, λ)` are
//!
//! ```text
//!   ℓ_k = ν_kᵀ (RNEA(q, v, a) − Sᵀu − J_c(q)ᵀ λ) + μ_kᵀ φ(q) + σ · cost_k(q, v, u)
//! ```
//!
//! with `ν_k` the multipliers of stage k's dynamics rows (k < N), `μ_k` those of the loop rows
//! at knot k (k ≥ 1) and `σ` the objective factor (the integration rows are linear). Its
//! gradient is `g_q = ∂τ/∂qᵀ ν − ∂(J_cᵀλ)/∂q ν + J_cᵀ μ + σ ∇_q cost`, `g_v = ∂τ/∂vᵀ ν + σ ∇_v cost`,
//! `g_a = M ν`, `g_λ = −J_c ν` (the u part is constant: ℓ is linear in u up to the control cost).
//! Closed forms: `∂²ℓ/∂v² = ∂²(νᵀτ)/∂v² + σ W_v` ([`velocity_hessian`]), `∂²ℓ/∂u² = σ W_u`
//! ([`control_hessian`]); the other second derivatives vanish except those with q.

use super::layout::Layout;
use super::problem::LiftProblem;
use crate::algorithms::{
    compute_loop_jacobian, compute_loop_jacobian_transpose_derivative, compute_rnea_derivatives,
    compute_rnea_velocity_hessian, frame_jacobian, frame_placement, ReferenceFrame,
};
use crate::model::Data;
use nalgebra::{DMatrix, DVector};

/// The multipliers of knot k's Lagrangian terms.
#[derive(Clone, Copy, Debug)]
pub(crate) struct KnotMultipliers<'a> {
    /// Dynamics rows of stage k (k < N).
    pub nu: Option<&'a [f64]>,
    /// Loop rows at knot k (k ≥ 1).
    pub mu: Option<&'a [f64]>,
    /// Objective factor.
    pub sigma: f64,
}

impl<'a> KnotMultipliers<'a> {
    /// The multipliers of knot k taken from `lambda` (one per transcription row).
    pub fn of(l: &Layout, lambda: &'a [f64], sigma: f64, k: usize) -> Self {
        let nu = (k < l.n).then(|| &lambda[l.dyn_row(k)..l.dyn_row(k) + l.nv]);
        let mu = (k >= 1 && l.nc > 0).then(|| {
            let r = l.dyn_row(k - 1) + 3 * l.nv;
            &lambda[r..r + l.nc]
        });
        Self { nu, mu, sigma }
    }
}

/// The point of one knot: `q, v` and, for k < N, `a, λ`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct KnotPoint {
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    pub lambda: Vec<f64>,
}

impl KnotPoint {
    /// Knot k's point in `x` (k ≥ 1).
    pub fn of(l: &Layout, x: &[f64], k: usize) -> Self {
        let (q, v) = (x[l.q(k)..l.q(k) + l.nv].to_vec(), x[l.v(k)..l.v(k) + l.nv].to_vec());
        let (a, lambda) = if k < l.n {
            (x[l.a(k)..l.a(k) + l.nv].to_vec(), x[l.lambda(k)..l.lambda(k) + l.nc].to_vec())
        } else {
            (vec![0.0; l.nv], vec![0.0; l.nc])
        };
        Self { q, v, a, lambda }
    }

    /// `self + h d` with `d = (dq, dv, da, dλ)`.
    pub fn moved(&self, h: f64, dq: &[f64], dv: &[f64], da: &[f64], dl: &[f64]) -> Self {
        let add = |x: &[f64], d: &[f64]| -> Vec<f64> {
            if d.is_empty() {
                x.to_vec()
            } else {
                x.iter().zip(d).map(|(x, d)| x + h * d).collect()
            }
        };
        Self {
            q: add(&self.q, dq),
            v: add(&self.v, dv),
            a: add(&self.a, da),
            lambda: add(&self.lambda, dl),
        }
    }
}

/// The gradient of `ℓ_k` in `(q, v, a, λ)`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct KnotGradient {
    pub q: DVector<f64>,
    pub v: DVector<f64>,
    pub a: DVector<f64>,
    pub lambda: DVector<f64>,
}

impl KnotGradient {
    /// `(self − base) / h`.
    pub fn difference(&self, base: &Self, h: f64) -> Self {
        Self {
            q: (&self.q - &base.q) / h,
            v: (&self.v - &base.v) / h,
            a: (&self.a - &base.a) / h,
            lambda: (&self.lambda - &base.lambda) / h,
        }
    }
}

/// Weights of knot k's cost terms: (frame tracking, per independent joint posture, velocity).
fn cost_weights(p: &LiftProblem, l: &Layout, k: usize) -> (Vec<f64>, Vec<f64>, f64) {
    let running = k < l.n;
    let frames =
        p.frames.iter().map(|t| if running { t.running * p.dt } else { t.terminal }).collect();
    let (pr, pt) = p.posture_weights;
    let posture =
        p.posture_factor.iter().map(|f| f * if running { pr * p.dt } else { pt }).collect();
    let (vr, vt) = p.velocity_weights;
    (frames, posture, if running { vr * p.dt } else { vt })
}

/// The gradient of `ℓ_k` at `pt` (k ≥ 1), using `data` as workspace.
pub(crate) fn knot_gradient(
    p: &LiftProblem,
    l: &Layout,
    data: &mut Data,
    k: usize,
    pt: &KnotPoint,
    m: &KnotMultipliers<'_>,
) -> Result<KnotGradient, crate::Error> {
    let model = &p.model;
    let (nv, nc) = (l.nv, l.nc);
    let mut g = KnotGradient {
        q: DVector::zeros(nv),
        v: DVector::zeros(nv),
        a: DVector::zeros(nv),
        lambda: DVector::zeros(nc),
    };
    if let Some(nu) = m.nu {
        let nu = DVector::from_column_slice(nu);
        compute_rnea_derivatives(model, data, &pt.q, &pt.v, &pt.a)?;
        g.q += data.dtau_dq.tr_mul(&nu);
        g.v += data.dtau_dv.tr_mul(&nu);
        g.a += &data.mass_matrix * &nu;
        if nc > 0 {
            compute_loop_jacobian_transpose_derivative(model, data, &pt.q, &pt.lambda)?;
            g.q -= &data.djtl_dq * &nu;
        }
    }
    if nc > 0 {
        compute_loop_jacobian(model, data, &pt.q)?;
        if let Some(nu) = m.nu {
            g.lambda -= &data.loop_jacobian * DVector::from_column_slice(nu);
        }
        if let Some(mu) = m.mu {
            g.q += data.loop_jacobian.tr_mul(&DVector::from_column_slice(mu));
        }
    } else {
        crate::algorithms::compute_joint_jacobians(model, data, &pt.q)?;
    }
    if m.sigma != 0.0 {
        let (wf, wp, wv) = cost_weights(p, l, k);
        let mut jac = DMatrix::zeros(6, nv);
        for (f, target) in p.frames.iter().enumerate() {
            let e = frame_placement(model, data, target.frame).translation - target.target;
            frame_jacobian(model, data, target.frame, ReferenceFrame::LocalWorldAligned, &mut jac)?;
            for j in 0..nv {
                let col = jac.fixed_view::<3, 1>(0, j);
                g.q[j] += m.sigma * wf[f] * col.dot(&e);
            }
        }
        for (i, &j) in model.independent_joints().iter().enumerate() {
            g.q[j] += m.sigma * wp[i] * (pt.q[j] - p.posture_reference[i]);
            g.v[j] += m.sigma * wv * pt.v[j];
        }
    }
    Ok(g)
}

/// `∂²ℓ_k/∂v²` at `q` (k ≥ 1): the RNEA's velocity curvature times ν plus the velocity cost.
pub(crate) fn velocity_hessian(
    p: &LiftProblem,
    l: &Layout,
    data: &mut Data,
    k: usize,
    q: &[f64],
    m: &KnotMultipliers<'_>,
) -> Result<DMatrix<f64>, crate::Error> {
    let nv = l.nv;
    let mut h = DMatrix::zeros(nv, nv);
    if let Some(nu) = m.nu {
        compute_rnea_velocity_hessian(&p.model, data, q, nu, &mut h)?;
    }
    let (_, _, wv) = cost_weights(p, l, k);
    for &j in p.model.independent_joints() {
        h[(j, j)] += m.sigma * wv;
    }
    Ok(h)
}

/// The diagonal of `∂²ℓ_k/∂u²` (k < N): the control cost.
pub(crate) fn control_hessian(p: &LiftProblem, sigma: f64) -> DVector<f64> {
    DVector::from_iterator(
        p.control_scale.len(),
        p.control_scale.iter().map(|s| sigma * p.control_weight * p.dt * s * s),
    )
}

/// The Gauss-Newton model of the cost's q-q block at knot k (k ≥ 1):
/// `σ (Σ_f w_f J_fᵀ J_f + W_posture)`, with `data` holding the kinematics of the knot's q as
/// [`knot_gradient`] leaves them.
pub(crate) fn gauss_newton_qq(
    p: &LiftProblem,
    l: &Layout,
    data: &Data,
    k: usize,
    sigma: f64,
) -> Result<DMatrix<f64>, crate::Error> {
    let nv = l.nv;
    let (wf, wp, _) = cost_weights(p, l, k);
    let mut h = DMatrix::zeros(nv, nv);
    let mut jac = DMatrix::zeros(6, nv);
    for (f, target) in p.frames.iter().enumerate() {
        frame_jacobian(&p.model, data, target.frame, ReferenceFrame::LocalWorldAligned, &mut jac)?;
        let jl = jac.rows(0, 3);
        h += jl.transpose() * jl * (sigma * wf[f]);
    }
    for (i, &j) in p.model.independent_joints().iter().enumerate() {
        h[(j, j)] += sigma * wp[i];
    }
    Ok(h)
}

/// The diagonal of the velocity cost's Hessian at knot k (k ≥ 1): `σ W_v`.
pub(crate) fn gauss_newton_vv(p: &LiftProblem, l: &Layout, k: usize, sigma: f64) -> DVector<f64> {
    let (_, _, wv) = cost_weights(p, l, k);
    let mut d = DVector::zeros(l.nv);
    for &j in p.model.independent_joints() {
        d[j] = sigma * wv;
    }
    d
}
