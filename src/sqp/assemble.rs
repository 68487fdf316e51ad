//! Assembly of the QP subproblems with patterns fixed at setup.
//!
//! The entry point here is [`QpAssembly`]. The SQP subproblem at `x` (scaled problem) is
//!
//! ```text
//!   min_d  ½ dᵀ P d + ∇f(x)ᵀ d
//!   s.t.   g_l − g(x) ≤ J(x) d ≤ g_u − g(x),     x_l − x ≤ d ≤ x_u − x.
//! ```
//!
//! The step is also boxed, `|d_j| ≤ step_bound · max(1, |x_j|)` (a safeguard, not a trust
//! region: it is inactive near a solution, but a nearly inconsistent linearization then makes
//! the QP infeasible, hence elastic, instead of producing a huge step). With it every variable
//! has finite QP bounds, so the bound structure the backends fix at setup never changes.
//!
//! `A = J` gets its pattern from the problem's Jacobian triplets once (with a value map, so
//! [`QpAssembly::set_jacobian`] is one `O(nnz)` scatter); `P` is written by
//! [`super::hessian::QpHessian`]. The elastic QP ([`ElasticQp`]) adds slacks `v, w ≥ 0` per row,
//! `g_l − g ≤ J d + v − w ≤ g_u − g`, with cost `ν Σ (vᵢ + wᵢ)`; its `A = [J  I  −I]` shares the
//! first `n` columns' layout with `J`, so its values are a copy.

use super::SqpError;
use crate::nlp::SparsityPattern;
use crate::qp::{is_finite_bound, CscMatrix, QpSolver, SparseQp};

pub(crate) struct QpAssembly {
    pub(crate) qp: SparseQp,
    /// The QP handed to the backend: `qp` in the variables `d̃ = D⁻¹ d` (see
    /// [`QpAssembly::refresh_scaled`]).
    pub(crate) scaled: SparseQp,
    /// Column scaling `D` (length n).
    pub(crate) col_scale: Vec<f64>,
    jac_map: Vec<usize>,
    jac_rows: Vec<usize>,
    jac_cols: Vec<usize>,
}

impl QpAssembly {
    pub(crate) fn new(m: usize, p: CscMatrix, jac: &SparsityPattern) -> Result<Self, SqpError> {
        let n = p.ncols;
        let (a, jac_map) = CscMatrix::from_triplets(m, n, &jac.rows, &jac.cols)
            .map_err(|e| SqpError::Pattern { what: "Jacobian", detail: e.to_string() })?;
        let qp = SparseQp::new(p, a);
        Ok(Self {
            scaled: qp.clone(),
            qp,
            col_scale: vec![1.0; n],
            jac_map,
            jac_rows: jac.rows.clone(),
            jac_cols: jac.cols.clone(),
        })
    }

    /// Writes [`QpAssembly::scaled`] from `qp`: the QP in the variables `d̃_j = d_j / D_j`,
    /// with `D` the problem's typical magnitudes ([`crate::nlp::Nlp::variable_scales`], 1 if
    /// it gives none): `P̃ = D P D`, `q̃ = D q`, `Ã = A D`, bounds divided by `D`.
    pub(crate) fn refresh_scaled(&mut self) {
        let d = &self.col_scale;
        let (src, dst) = (&self.qp, &mut self.scaled);
        for c in 0..src.P.ncols {
            for k in src.P.colptr[c]..src.P.colptr[c + 1] {
                dst.P.nzval[k] = src.P.nzval[k] * d[src.P.rowval[k]] * d[c];
            }
            for k in src.A.colptr[c]..src.A.colptr[c + 1] {
                dst.A.nzval[k] = src.A.nzval[k] * d[c];
            }
            dst.q[c] = src.q[c] * d[c];
            let div = |v: f64| if is_finite_bound(v) { v / d[c] } else { v };
            dst.lb[c] = div(src.lb[c]);
            dst.ub[c] = div(src.ub[c]);
        }
        dst.l.copy_from_slice(&src.l);
        dst.u.copy_from_slice(&src.u);
    }

    /// Step `d = D d̃` and bound multipliers `z = z̃ / D` from a backend solution.
    pub(crate) fn unscale(&self, xs: &[f64], zs: &[f64], d: &mut [f64], z: &mut [f64]) {
        for (j, &dj) in self.col_scale.iter().enumerate() {
            d[j] = xs[j] * dj;
            z[j] = zs[j] / dj;
        }
    }

    /// Scatters (scaled) Jacobian values into `A`.
    pub(crate) fn set_jacobian(&mut self, jac: &[f64]) {
        self.qp.A.scatter(&self.jac_map, jac);
    }

    /// Sets `q = grad` and the bounds of the QP at `x` with constraint values `c`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn set_vectors(
        &mut self,
        grad: &[f64],
        c: &[f64],
        cl: &[f64],
        cu: &[f64],
        x: &[f64],
        xl: &[f64],
        xu: &[f64],
        step_bound: f64,
    ) {
        self.qp.q.copy_from_slice(grad);
        for i in 0..c.len() {
            self.qp.l[i] = cl[i] - c[i];
            self.qp.u[i] = cu[i] - c[i];
        }
        for j in 0..x.len() {
            if xl[j] == xu[j] {
                self.qp.lb[j] = 0.0;
                self.qp.ub[j] = 0.0;
                continue;
            }
            let box_ = step_bound * x[j].abs().max(1.0);
            self.qp.lb[j] = (xl[j] - x[j]).min(0.0).max(-box_);
            self.qp.ub[j] = (xu[j] - x[j]).max(0.0).min(box_);
        }
    }

    /// Second-order-correction bounds: `g_l − g(x+d) + J d ≤ J d̂ ≤ g_u − g(x+d) + J d`, with
    /// `jd = J d` precomputed.
    pub(crate) fn set_soc_bounds(&mut self, ct: &[f64], jd: &[f64], cl: &[f64], cu: &[f64]) {
        for i in 0..ct.len() {
            self.qp.l[i] = cl[i] - ct[i] + jd[i];
            self.qp.u[i] = cu[i] - ct[i] + jd[i];
        }
        self.scaled.l.copy_from_slice(&self.qp.l);
        self.scaled.u.copy_from_slice(&self.qp.u);
    }

    /// `out = J d` from the triplets (`jac` in pattern order).
    pub(crate) fn jac_mul(&self, jac: &[f64], d: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for ((&r, &c), &v) in self.jac_rows.iter().zip(&self.jac_cols).zip(jac) {
            out[r] += v * d[c];
        }
    }

    /// `q += Jᵀ y` from the triplets.
    pub(crate) fn add_jac_t_to_q(&mut self, jac: &[f64], y: &[f64]) {
        for ((&r, &c), &v) in self.jac_rows.iter().zip(&self.jac_cols).zip(jac) {
            self.qp.q[c] += v * y[r];
        }
    }

    /// `out += Jᵀ y` from the triplets.
    pub(crate) fn jac_t_mul_add(&self, jac: &[f64], y: &[f64], out: &mut [f64]) {
        for ((&r, &c), &v) in self.jac_rows.iter().zip(&self.jac_cols).zip(jac) {
            out[c] += v * y[r];
        }
    }
}

/// The elastic QP and its backend (created on first use).
pub(crate) struct ElasticQp {
    pub(crate) qp: SparseQp,
    pub(crate) solver: Option<Box<dyn QpSolver>>,
    n: usize,
    m: usize,
}

impl ElasticQp {
    /// Pattern of the elastic QP for `base` (values copied by [`ElasticQp::fill`]).
    pub(crate) fn new(base: &SparseQp) -> Self {
        let n = base.n();
        let m = base.m();
        let ne = n + 2 * m;
        let mut pc = base.P.colptr.clone();
        let last = *pc.last().unwrap_or(&0);
        pc.resize(ne + 1, last);
        let p = CscMatrix {
            nrows: ne,
            ncols: ne,
            colptr: pc,
            rowval: base.P.rowval.clone(),
            nzval: base.P.nzval.clone(),
        };
        let nnz = base.A.nnz();
        let mut ac = base.A.colptr.clone();
        let mut rowval = base.A.rowval.clone();
        let mut nzval = base.A.nzval.clone();
        for (block, sign) in [(0usize, 1.0), (1, -1.0)] {
            for i in 0..m {
                rowval.push(i);
                nzval.push(sign);
                ac.push(nnz + block * m + i + 1);
            }
        }
        let a = CscMatrix { nrows: m, ncols: ne, colptr: ac, rowval, nzval };
        let mut qp = SparseQp::new(p, a);
        for j in n..ne {
            qp.lb[j] = 0.0;
        }
        Self { qp, solver: None, n, m }
    }

    /// Copies values from `base` and sets the slack cost `nu`.
    pub(crate) fn fill(&mut self, base: &SparseQp, nu: f64) {
        self.qp.P.nzval.copy_from_slice(&base.P.nzval);
        let nnz = base.A.nnz();
        self.qp.A.nzval[..nnz].copy_from_slice(&base.A.nzval);
        self.qp.q[..self.n].copy_from_slice(&base.q);
        self.set_penalty(nu);
        self.qp.l.copy_from_slice(&base.l);
        self.qp.u.copy_from_slice(&base.u);
        self.qp.lb[..self.n].copy_from_slice(&base.lb);
        self.qp.ub[..self.n].copy_from_slice(&base.ub);
    }

    /// Sets the slack cost `nu` only.
    pub(crate) fn set_penalty(&mut self, nu: f64) {
        for v in &mut self.qp.q[self.n..] {
            *v = nu;
        }
    }

    /// `Σ (vᵢ + wᵢ)` of a solution vector of the elastic QP.
    pub(crate) fn slack_sum(&self, x: &[f64]) -> f64 {
        x[self.n..self.n + 2 * self.m].iter().map(|v| v.max(0.0)).sum()
    }
}
