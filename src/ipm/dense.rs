//! A dense KKT backend for small problems (tests and examples): the whole system as one dense
//! matrix, the inertia from the reduced Hessian on the null space of the Jacobian.
//!
//! The entry point here is [`DenseKkt`]. It needs the problem's exact Lagrangian Hessian
//! ([`crate::nlp::HessianKind::Lagrangian`]). Cost O((n + m)³) per factorization: for problems
//! with up to a few hundred variables. `D = I`; every row is relaxable; no convex model of the
//! Hessian (a curvature weight below 1 would blend toward the objective's Hessian).

use super::backend::{Inertia, KktBackend, KktDiagonal, KktError, KktPoint};
use crate::nlp::{HessianKind, Nlp, SparsityPattern};
use nalgebra::{DMatrix, DVector};

/// Dense KKT backend for small problems: the whole system as one dense matrix, the inertia
/// from the reduced Hessian on the null space of the Jacobian; needs the exact Lagrangian
/// Hessian; `D = I`; every row is relaxable; O((n + m)³) per factorization.
pub struct DenseKkt {
    n: usize,
    m: usize,
    jac_pattern: SparsityPattern,
    hess_pattern: Option<SparsityPattern>,
    jac: DMatrix<f64>,
    /// Exact Hessian and its model (the objective's part).
    hess: DMatrix<f64>,
    hess_obj: DMatrix<f64>,
    lu: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
}

impl DenseKkt {
    /// A backend for `nlp`; errors if it declares no exact Lagrangian Hessian.
    pub fn new<P: Nlp + ?Sized>(nlp: &P) -> Result<Self, KktError> {
        let (n, m) = (nlp.num_variables(), nlp.num_constraints());
        let hess_pattern = match nlp.hessian_pattern() {
            Some((HessianKind::Lagrangian, p)) => Some(p),
            Some((HessianKind::GaussNewton, _)) | None => {
                return Err(KktError::Unsupported(
                    "the dense backend needs the problem's exact Lagrangian Hessian".into(),
                ))
            }
        };
        Ok(Self {
            n,
            m,
            jac_pattern: nlp.jacobian_pattern(),
            hess_pattern,
            jac: DMatrix::zeros(m, n),
            hess: DMatrix::zeros(n, n),
            hess_obj: DMatrix::zeros(n, n),
            lu: None,
        })
    }
}

/// An orthonormal basis of the null space of `a` (rows with singular values below
/// `1e-10 · σ_max` are dependent): `None` if `a` is rank deficient.
fn null_space(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let (m, n) = a.shape();
    if m == 0 {
        return Some(DMatrix::identity(n, n));
    }
    if m > n {
        return None;
    }
    let svd = a.transpose().svd(true, false);
    let smax = svd.singular_values.max();
    if svd.singular_values.min() <= 1e-10 * smax.max(1e-300) {
        return None;
    }
    // Columns of U (n × m) span the row space; complete them to a basis by QR of [U I].
    let u = svd.u?;
    let mut full = DMatrix::zeros(n, m + n);
    full.view_mut((0, 0), (n, m)).copy_from(&u);
    full.view_mut((0, m), (n, n)).copy_from(&DMatrix::identity(n, n));
    let q = full.qr().q();
    Some(q.columns(m, n - m).into_owned())
}

impl<P: Nlp + ?Sized> KktBackend<P> for DenseKkt {
    fn name(&self) -> &'static str {
        "dense"
    }

    fn relaxable_rows(&self) -> Vec<bool> {
        vec![true; self.m]
    }

    fn update(&mut self, nlp: &mut P, point: &KktPoint<'_>) -> Result<(), KktError> {
        self.jac.fill(0.0);
        let jp = &self.jac_pattern;
        for (e, (&r, &c)) in jp.rows.iter().zip(&jp.cols).enumerate() {
            self.jac[(r, c)] += point.jacobian[e];
        }
        self.hess.fill(0.0);
        self.hess_obj.fill(0.0);
        if point.hessian {
            if let Some(hp) = &self.hess_pattern {
                let zero = vec![0.0; self.m];
                for (lambda, obj) in [(point.lambda, true), (&zero[..], false)] {
                    let mut vals = vec![0.0; hp.len()];
                    nlp.hessian_values(point.x, point.obj_factor, lambda, &mut vals)
                        .map_err(|e| KktError::Evaluation(e.to_string()))?;
                    let target = if obj { &mut self.hess } else { &mut self.hess_obj };
                    for (e, (&r, &c)) in hp.rows.iter().zip(&hp.cols).enumerate() {
                        target[(r, c)] += vals[e];
                        if r != c {
                            target[(c, r)] += vals[e];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    fn factor(&mut self, diag: &KktDiagonal<'_>) -> Result<Inertia, KktError> {
        let (n, m) = (self.n, self.m);
        let b = diag.curvature.clamp(0.0, 1.0);
        let mut w = &self.hess_obj + (&self.hess - &self.hess_obj) * b;
        for i in 0..n {
            w[(i, i)] += diag.sigma[i] + diag.delta_w;
        }
        let rows = diag.rows.map(|r| r.to_vec()).unwrap_or_else(|| vec![0.0; m]);
        // Inertia: the Schur complement on the relaxed rows, on the null space of the others.
        let hard: Vec<usize> = (0..m).filter(|&i| rows[i] == 0.0).collect();
        let mut wr = w.clone();
        for i in (0..m).filter(|&i| rows[i] > 0.0) {
            let ji = self.jac.row(i);
            wr += ji.transpose() * ji / rows[i];
        }
        let jh = DMatrix::from_fn(hard.len(), n, |r, c| self.jac[(hard[r], c)]);
        let Some(z) = null_space(&jh) else {
            self.lu = None;
            return Ok(Inertia::Singular);
        };
        let reduced = z.transpose() * &wr * &z;
        if reduced.nrows() > 0 && reduced.cholesky().is_none() {
            self.lu = None;
            return Ok(Inertia::Wrong { detail: "reduced Hessian not positive definite".into() });
        }
        let mut k = DMatrix::zeros(n + m, n + m);
        k.view_mut((0, 0), (n, n)).copy_from(&w);
        k.view_mut((n, 0), (m, n)).copy_from(&self.jac);
        k.view_mut((0, n), (n, m)).copy_from(&self.jac.transpose());
        for i in 0..m {
            k[(n + i, n + i)] = -rows[i];
        }
        self.lu = Some(k.lu());
        Ok(Inertia::Correct)
    }

    fn solve(
        &mut self,
        _nlp: &mut P,
        rx: &[f64],
        rc: &[f64],
        dx: &mut [f64],
        dlam: &mut [f64],
    ) -> Result<(), KktError> {
        let lu = self.lu.as_ref().ok_or_else(|| KktError::Numerical("no factorization".into()))?;
        let (n, m) = (self.n, self.m);
        let rhs = DVector::from_iterator(n + m, rx.iter().chain(rc).map(|v| -v));
        let sol =
            lu.solve(&rhs).ok_or_else(|| KktError::Numerical("singular KKT matrix".into()))?;
        if sol.iter().any(|v| !v.is_finite()) {
            return Err(KktError::Numerical("non-finite KKT solution".into()));
        }
        dx.copy_from_slice(&sol.as_slice()[..n]);
        dlam.copy_from_slice(&sol.as_slice()[n..]);
        Ok(())
    }
}
