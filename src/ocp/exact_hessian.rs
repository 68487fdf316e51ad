//! The exact Hessian of the transcription's Lagrangian (constraint curvature from central
//! differences of the analytic first derivatives), plus the Gauss-Newton Hessian of the costs.
//!
//! The entry point here is [`ExactHessianPlan`]. Per knot k the constraint part of the Lagrangian
//! is
//!
//! ```text
//!   ℓ_k = ν_kᵀ (RNEA(q, v, a) − Sᵀu − J_c(q)ᵀ λ) + μ_kᵀ φ(q)
//! ```
//!
//! with analytic gradients `∇_q ℓ = ∂τ/∂qᵀ ν − ∇²(λᵀφ) ν + J_cᵀ μ`, `∇_v ℓ = ∂τ/∂vᵀ ν`,
//! `∇_a ℓ = M ν`, `∇_λ ℓ = −J_c ν`. Central differences of these along every q_j and v_j give the
//! blocks (q,q), (q,v), (v,v), (a,q) and (λ,q) of the Hessian (the others vanish: ℓ is linear in u,
//! and in a, λ apart from their coupling with q). Entries are kept on the structural patterns of
//! [`super::layout::BlockPatterns`]. The matrix is indefinite: the SQP convexifies it.

use super::layout::{BlockPatterns, Layout};
use super::problem::LiftProblem;
use crate::algorithms::{
    compute_loop_jacobian, compute_loop_jacobian_transpose_derivative, compute_rnea_derivatives,
};
use crate::model::Data;
use crate::nlp::SparsityPattern;
use nalgebra::{DMatrix, DVector};

/// The Hessian pattern (lower triangle) and offsets of each knot's entries.
#[derive(Clone, Debug)]
pub struct ExactHessianPlan {
    /// The pattern: constraint-curvature entries knot by knot, then the Gauss-Newton entries.
    pub pattern: SparsityPattern,
    /// Start of each knot's entries (knots 1..N; N + 1 entries with a leading 0 for knot 0).
    pub offsets: Vec<usize>,
    /// Start of the Gauss-Newton entries.
    pub gn_offset: usize,
    /// Lower-triangle q-q pairs `(i ≥ j)`.
    qq: Vec<(usize, usize)>,
    /// Ancestor pairs `(i, j)` (both orders).
    anc: Vec<(usize, usize)>,
    /// Lower-triangle ancestor pairs.
    anc_lower: Vec<(usize, usize)>,
    /// `(row, joint)` of J_c.
    jc: Vec<(usize, usize)>,
    /// Project each knot's block onto the PSD cone (dense block over q, v, a, λ).
    pub project: bool,
}

impl ExactHessianPlan {
    /// The plan for `layout`, with the Gauss-Newton pattern `gn` appended.
    pub fn new(
        patterns: &BlockPatterns,
        layout: &Layout,
        gn: &SparsityPattern,
        project: bool,
    ) -> Self {
        let qq: Vec<(usize, usize)> =
            patterns.dq.iter().copied().filter(|&(i, j)| i >= j).collect();
        let anc = patterns.ancestor.clone();
        let anc_lower: Vec<(usize, usize)> = anc.iter().copied().filter(|&(i, j)| i >= j).collect();
        let jc = patterns.jc.clone();
        let mut p = SparsityPattern::new();
        let mut offsets = vec![0usize];
        for k in 1..=layout.n {
            if project {
                let vars = knot_vars(layout, k);
                for (x, &va) in vars.iter().enumerate() {
                    for &vb in &vars[..=x] {
                        p.push(va.max(vb), va.min(vb));
                    }
                }
                offsets.push(p.len());
                continue;
            }
            let (q, v) = (layout.q(k), layout.v(k));
            for &(i, j) in &qq {
                p.push(q + i, q + j);
            }
            // v-q: the full block on ancestor pairs (v after q in the variable order).
            for &(i, j) in &anc {
                p.push(v + i, q + j);
            }
            for &(i, j) in &anc_lower {
                p.push(v + i, v + j);
            }
            if k < layout.n {
                let (a, l) = (layout.a(k), layout.lambda(k));
                // a_k and λ_k come after q_k in the variable order: entries (a/λ row, q column).
                for &(i, j) in &anc {
                    p.push(a + i, q + j);
                }
                for &(r, j) in &jc {
                    p.push(l + r, q + j);
                }
            }
            offsets.push(p.len());
        }
        let gn_offset = p.len();
        for (&r, &c) in gn.rows.iter().zip(&gn.cols) {
            p.push(r, c);
        }
        Self { pattern: p, offsets, gn_offset, qq, anc, anc_lower, jc, project }
    }

    /// Writes the entries of knot k (1 ≤ k ≤ N) for multipliers `lambda_mult` of the constraints.
    #[allow(clippy::too_many_arguments)]
    pub fn knot_values(
        &self,
        problem: &LiftProblem,
        layout: &Layout,
        data: &mut Data,
        x: &[f64],
        lambda_mult: &[f64],
        k: usize,
        out: &mut [f64],
    ) -> Result<(), crate::Error> {
        let point = KnotPoint::of(layout, x, lambda_mult, k);
        let blocks = KnotBlocks::central_differences(&problem.model, data, &point)?;
        if self.project {
            write_projected(&blocks, layout, k, point.running, out);
        } else {
            self.write_structural(&blocks, point.running, out);
        }
        Ok(())
    }

    /// Writes the blocks' entries on the structural pattern (the order of [`Self::new`]),
    /// the diagonal blocks symmetrised.
    fn write_structural(&self, h: &KnotBlocks, running: bool, out: &mut [f64]) {
        let mut e = 0;
        let mut put = |x: f64| {
            out[e] = x;
            e += 1;
        };
        for &(i, j) in &self.qq {
            put(0.5 * (h.qq[(i, j)] + h.qq[(j, i)]));
        }
        for &(i, j) in &self.anc {
            put(h.vq[(i, j)]);
        }
        for &(i, j) in &self.anc_lower {
            put(0.5 * (h.vv[(i, j)] + h.vv[(j, i)]));
        }
        if running {
            for &(i, j) in &self.anc {
                put(h.aq[(i, j)]);
            }
            for &(r, j) in &self.jc {
                put(h.lq[(r, j)]);
            }
        }
    }
}

/// Knot k's variables and multipliers, as the gradient of its Lagrangian needs them.
struct KnotPoint<'a> {
    q: &'a [f64],
    v: &'a [f64],
    /// Accelerations and loop forces (zero at the last knot, which has neither).
    a: Vec<f64>,
    lam: Vec<f64>,
    /// Multipliers of the dynamics rows (running knots only).
    nu: Option<DVector<f64>>,
    /// Multipliers of the loop-closure rows.
    mu: DVector<f64>,
    /// k < N.
    running: bool,
}

impl<'a> KnotPoint<'a> {
    fn of(layout: &Layout, x: &'a [f64], lambda_mult: &[f64], k: usize) -> Self {
        let (nv, nc) = (layout.nv, layout.nc);
        let running = k < layout.n;
        let nu = running.then(|| {
            DVector::from_column_slice(&lambda_mult[layout.dyn_row(k)..layout.dyn_row(k) + nv])
        });
        let mu_start = layout.dyn_row(k - 1) + 3 * nv;
        let mu = DVector::from_column_slice(&lambda_mult[mu_start..mu_start + nc]);
        let (a, lam) = if running {
            (
                x[layout.a(k)..layout.a(k) + nv].to_vec(),
                x[layout.lambda(k)..layout.lambda(k) + nc].to_vec(),
            )
        } else {
            (vec![0.0; nv], vec![0.0; nc])
        };
        Self {
            q: &x[layout.q(k)..layout.q(k) + nv],
            v: &x[layout.v(k)..layout.v(k) + nv],
            a,
            lam,
            nu,
            mu,
            running,
        }
    }

    /// The Lagrangian's gradient blocks at `(q, v)` (the knot's `a`, `λ` and multipliers).
    fn gradient(
        &self,
        model: &crate::model::Model,
        data: &mut Data,
        q: &[f64],
        v: &[f64],
    ) -> Result<GradBlocks, crate::Error> {
        let nv = self.q.len();
        let nc = self.mu.len();
        let mut g = GradBlocks {
            q: DVector::zeros(nv),
            v: DVector::zeros(nv),
            a: DVector::zeros(nv),
            lambda: DVector::zeros(nc),
        };
        if let Some(nu) = &self.nu {
            compute_rnea_derivatives(model, data, q, v, &self.a)?;
            g.q += data.dtau_dq.tr_mul(nu);
            g.v += data.dtau_dv.tr_mul(nu);
            g.a += &data.mass_matrix * nu;
            if nc > 0 {
                compute_loop_jacobian_transpose_derivative(model, data, q, &self.lam)?;
                g.q -= &data.djtl_dq * nu;
            }
        }
        if nc > 0 {
            compute_loop_jacobian(model, data, q)?;
            g.q += data.loop_jacobian.tr_mul(&self.mu);
            if let Some(nu) = &self.nu {
                g.lambda -= &data.loop_jacobian * nu;
            }
        }
        Ok(g)
    }
}

/// Gradient blocks (g_q, g_v, g_a, g_λ) of the Lagrangian at one knot.
struct GradBlocks {
    q: DVector<f64>,
    v: DVector<f64>,
    a: DVector<f64>,
    lambda: DVector<f64>,
}

/// The nonzero Hessian blocks of one knot's Lagrangian (dense, not yet symmetrised): (q,q),
/// (v,q), (v,v), (a,q), (λ,q).
struct KnotBlocks {
    qq: DMatrix<f64>,
    vq: DMatrix<f64>,
    vv: DMatrix<f64>,
    aq: DMatrix<f64>,
    lq: DMatrix<f64>,
}

impl KnotBlocks {
    /// Central differences of the gradient along every q_j (step `1e-6 max(1, |q_j|)`) and,
    /// at running knots, every v_j.
    fn central_differences(
        model: &crate::model::Model,
        data: &mut Data,
        pt: &KnotPoint,
    ) -> Result<Self, crate::Error> {
        let (q, v) = (pt.q, pt.v);
        let nv = q.len();
        let nc = pt.mu.len();
        let mut h = KnotBlocks {
            qq: DMatrix::zeros(nv, nv),
            vq: DMatrix::zeros(nv, nv),
            vv: DMatrix::zeros(nv, nv),
            aq: DMatrix::zeros(nv, nv),
            lq: DMatrix::zeros(nc, nv),
        };
        let mut qp = q.to_vec();
        let mut vp = v.to_vec();
        for j in 0..nv {
            let step = 1e-6 * q[j].abs().max(1.0);
            qp[j] = q[j] + step;
            let p = pt.gradient(model, data, &qp, v)?;
            qp[j] = q[j] - step;
            let m = pt.gradient(model, data, &qp, v)?;
            qp[j] = q[j];
            h.qq.set_column(j, &((p.q - m.q) / (2.0 * step)));
            h.vq.set_column(j, &((p.v - m.v) / (2.0 * step)));
            h.aq.set_column(j, &((p.a - m.a) / (2.0 * step)));
            h.lq.set_column(j, &((p.lambda - m.lambda) / (2.0 * step)));
            if pt.nu.is_some() {
                let step = 1e-6 * v[j].abs().max(1.0);
                vp[j] = v[j] + step;
                let p = pt.gradient(model, data, q, &vp)?;
                vp[j] = v[j] - step;
                let m = pt.gradient(model, data, q, &vp)?;
                vp[j] = v[j];
                h.vv.set_column(j, &((p.v - m.v) / (2.0 * step)));
            }
        }
        Ok(h)
    }
}

/// Writes knot k's dense block over (q, v, a, λ), symmetrised and projected onto the PSD cone,
/// as the lower triangle in [`knot_vars`] order.
fn write_projected(h: &KnotBlocks, layout: &Layout, k: usize, running: bool, out: &mut [f64]) {
    let (nv, nc) = (layout.nv, layout.nc);
    let n = if running { 3 * nv + nc } else { 2 * nv };
    let mut b = DMatrix::zeros(n, n);
    b.view_mut((0, 0), (nv, nv)).copy_from(&(0.5 * (&h.qq + h.qq.transpose())));
    b.view_mut((nv, 0), (nv, nv)).copy_from(&h.vq);
    b.view_mut((0, nv), (nv, nv)).copy_from(&h.vq.transpose());
    b.view_mut((nv, nv), (nv, nv)).copy_from(&(0.5 * (&h.vv + h.vv.transpose())));
    if running {
        b.view_mut((2 * nv, 0), (nv, nv)).copy_from(&h.aq);
        b.view_mut((0, 2 * nv), (nv, nv)).copy_from(&h.aq.transpose());
        b.view_mut((3 * nv, 0), (nc, nv)).copy_from(&h.lq);
        b.view_mut((0, 3 * nv), (nv, nc)).copy_from(&h.lq.transpose());
    }
    let eig = b.symmetric_eigen();
    let vals = eig.eigenvalues.map(|x| x.max(0.0));
    let bp = &eig.eigenvectors * DMatrix::from_diagonal(&vals) * eig.eigenvectors.transpose();
    let vars = knot_vars(layout, k);
    // Local index -> position in `vars` order (q, v, a, λ).
    let mut e = 0;
    for x in 0..vars.len() {
        for y in 0..=x {
            out[e] = bp[(x, y)];
            e += 1;
        }
    }
}

/// Variables of knot k's dense block: q_k, v_k, then a_k, λ_k for k < N.
fn knot_vars(layout: &Layout, k: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..layout.nv).map(|i| layout.q(k) + i).collect();
    v.extend((0..layout.nv).map(|i| layout.v(k) + i));
    if k < layout.n {
        v.extend((0..layout.nv).map(|i| layout.a(k) + i));
        v.extend((0..layout.nc).map(|i| layout.lambda(k) + i));
    }
    v
}
