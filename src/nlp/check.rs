//! Finite-difference check of an [`Nlp`]'s derivatives (used by tests and the CLI).
//!
//! The entry point here is [`check_derivatives`]: central differences (through
//! [`crate::numdiff`]) of the objective, the constraints and, when the problem has an exact
//! Lagrangian Hessian, of the Lagrangian gradient `∇f + Jᵀλ` for a given `λ`.

use super::{first_non_finite, EvalError, HessianKind, Nlp, NlpError};
use crate::numdiff::jacobian_central;
use nalgebra::{DMatrix, DVector};

/// Largest errors found by [`check_derivatives`], each `max |analytic - fd| / max(1, max |fd|)`.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivativeCheck {
    /// Error of the objective gradient.
    pub gradient: f64,
    /// Error of the constraint Jacobian.
    pub jacobian: f64,
    /// Error of the Lagrangian Hessian (`None` if the problem has no exact Hessian).
    pub hessian: Option<f64>,
}

fn eval_err(what: &'static str) -> impl Fn(usize) -> EvalError {
    move |index| EvalError::NonFinite { what, index }
}

/// Compares analytic derivatives of `nlp` at `x` with central differences; `lambda` (length m)
/// weights the constraint Hessians, `obj_factor` the objective's.
pub fn check_derivatives<N: Nlp + ?Sized>(
    nlp: &mut N,
    x: &[f64],
    obj_factor: f64,
    lambda: &[f64],
) -> Result<DerivativeCheck, NlpError> {
    let n = nlp.num_variables();
    let m = nlp.num_constraints();
    let xv = DVector::from_column_slice(x);
    let mut failure: Option<EvalError> = None;

    let mut grad = vec![0.0; n];
    nlp.gradient(x, &mut grad)?;
    if let Some(i) = first_non_finite(&grad) {
        return Err(eval_err("gradient")(i).into());
    }
    let fd_grad = jacobian_central(
        |xp, out| match nlp.objective(xp.as_slice()) {
            Ok(f) => out[0] = f,
            Err(e) => failure = Some(e),
        },
        &xv,
        1,
    );
    if let Some(e) = failure.take() {
        return Err(e.into());
    }
    let gradient = rel(&DMatrix::from_row_slice(1, n, &grad), &fd_grad);

    let pat = nlp.jacobian_pattern();
    pat.check("Jacobian", m, n)?;
    let mut jv = vec![0.0; pat.len()];
    nlp.jacobian_values(x, &mut jv)?;
    let mut jac = DMatrix::zeros(m, n);
    for k in 0..pat.len() {
        jac[(pat.rows[k], pat.cols[k])] += jv[k];
    }
    let mut g = vec![0.0; m];
    let fd_jac = jacobian_central(
        |xp, out| match nlp.constraints(xp.as_slice(), &mut g) {
            Ok(()) => out.copy_from_slice(&g),
            Err(e) => failure = Some(e),
        },
        &xv,
        m,
    );
    if let Some(e) = failure.take() {
        return Err(e.into());
    }
    let jacobian = if m > 0 { rel(&jac, &fd_jac) } else { 0.0 };

    let hessian = match nlp.hessian_pattern() {
        Some((HessianKind::Lagrangian, hp)) => {
            hp.check("Hessian", n, n)?;
            let mut hv = vec![0.0; hp.len()];
            nlp.hessian_values(x, obj_factor, lambda, &mut hv)?;
            let mut h = DMatrix::zeros(n, n);
            for ((&i, &j), &v) in hp.rows.iter().zip(&hp.cols).zip(&hv) {
                h[(i, j)] += v;
                if i != j {
                    h[(j, i)] += v;
                }
            }
            let pat = nlp.jacobian_pattern();
            let mut jv = vec![0.0; pat.len()];
            let mut gr = vec![0.0; n];
            let fd_h = jacobian_central(
                |xp, out| {
                    let r = nlp
                        .gradient(xp.as_slice(), &mut gr)
                        .and_then(|_| nlp.jacobian_values(xp.as_slice(), &mut jv));
                    if let Err(e) = r {
                        failure = Some(e);
                        return;
                    }
                    for i in 0..n {
                        out[i] = obj_factor * gr[i];
                    }
                    for k in 0..pat.len() {
                        out[pat.cols[k]] += lambda[pat.rows[k]] * jv[k];
                    }
                },
                &xv,
                n,
            );
            if let Some(e) = failure.take() {
                return Err(e.into());
            }
            Some(rel(&h, &fd_h))
        }
        _ => None,
    };
    Ok(DerivativeCheck { gradient, jacobian, hessian })
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    crate::numdiff::relative_error(a, b)
}
