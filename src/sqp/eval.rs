//! Scaled, checked evaluation of the problem callbacks.
//!
//! The entry point here is [`Evaluator`]. It applies the gradient-based scaling (objective factor
//! `s_f`, one factor `d_i` per constraint row, computed once at the starting point as in IPOPT:
//! `min(1, g_max / ‖∇(·)‖∞)`, floored), checks every returned value for NaN/Inf, counts calls and
//! times them.

use super::status::EvalCounts;
use crate::nlp::{first_non_finite, EvalError, Nlp};
use std::time::Instant;

pub(crate) struct Evaluator {
    n: usize,
    /// Objective scale `s_f`.
    pub(crate) obj_scale: f64,
    /// Constraint row scales `d_i`.
    pub(crate) con_scale: Vec<f64>,
    /// Row of each Jacobian entry.
    jac_rows: Vec<usize>,
    /// `d_i λ̃_i`: multipliers passed to the problem's Hessian.
    lambda_buf: Vec<f64>,
    pub(crate) counts: EvalCounts,
    pub(crate) time: f64,
}

fn check(what: &'static str, v: &[f64]) -> Result<(), EvalError> {
    match first_non_finite(v) {
        Some(index) => Err(EvalError::NonFinite { what, index }),
        None => Ok(()),
    }
}

impl Evaluator {
    pub(crate) fn new(n: usize, m: usize, jac_rows: Vec<usize>) -> Self {
        Self {
            n,
            obj_scale: 1.0,
            con_scale: vec![1.0; m],
            jac_rows,
            lambda_buf: vec![0.0; m],
            counts: EvalCounts::default(),
            time: 0.0,
        }
    }

    /// Back to unit scaling, zero counts and time.
    pub(crate) fn reset(&mut self) {
        self.obj_scale = 1.0;
        self.con_scale.fill(1.0);
        self.counts = EvalCounts::default();
        self.time = 0.0;
    }

    /// Scaled `f(x)`; writes scaled `g(x)` into `c`.
    pub(crate) fn functions<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        x: &[f64],
        c: &mut [f64],
    ) -> Result<f64, EvalError> {
        let t = Instant::now();
        self.counts.functions += 1;
        let r = (|| {
            let f = nlp.objective(x)?;
            if !f.is_finite() {
                return Err(EvalError::NonFinite { what: "objective", index: 0 });
            }
            nlp.constraints(x, c)?;
            check("constraints", c)?;
            Ok(f)
        })();
        self.time += t.elapsed().as_secs_f64();
        let f = r?;
        for (ci, &d) in c.iter_mut().zip(&self.con_scale) {
            *ci *= d;
        }
        Ok(f * self.obj_scale)
    }

    /// Scaled `∇f(x)` into `grad` and scaled Jacobian values into `jac`.
    pub(crate) fn derivatives<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        x: &[f64],
        grad: &mut [f64],
        jac: &mut [f64],
    ) -> Result<(), EvalError> {
        let t = Instant::now();
        self.counts.derivatives += 1;
        let r = (|| {
            nlp.gradient(x, grad)?;
            check("gradient", grad)?;
            nlp.jacobian_values(x, jac)?;
            check("jacobian_values", jac)
        })();
        self.time += t.elapsed().as_secs_f64();
        r?;
        self.scale_derivatives(grad, jac);
        Ok(())
    }

    fn scale_derivatives(&self, grad: &mut [f64], jac: &mut [f64]) {
        for g in grad.iter_mut() {
            *g *= self.obj_scale;
        }
        for (v, &r) in jac.iter_mut().zip(&self.jac_rows) {
            *v *= self.con_scale[r];
        }
    }

    /// Computes the scaling from unscaled first derivatives and rescales `f`, `c`, `grad`, `jac`
    /// in place.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn set_scaling(
        &mut self,
        max_gradient: f64,
        min_factor: f64,
        f: &mut f64,
        c: &mut [f64],
        grad: &mut [f64],
        jac: &mut [f64],
    ) {
        let gmax = grad.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        self.obj_scale =
            if gmax > max_gradient { (max_gradient / gmax).max(min_factor) } else { 1.0 };
        let mut rowmax = vec![0.0f64; self.con_scale.len()];
        for (v, &r) in jac.iter().zip(&self.jac_rows) {
            rowmax[r] = rowmax[r].max(v.abs());
        }
        for (d, &rm) in self.con_scale.iter_mut().zip(&rowmax) {
            *d = if rm > max_gradient { (max_gradient / rm).max(min_factor) } else { 1.0 };
        }
        *f *= self.obj_scale;
        for (ci, &d) in c.iter_mut().zip(&self.con_scale) {
            *ci *= d;
        }
        self.scale_derivatives(grad, jac);
    }

    /// Problem Hessian at `x` for scaled multipliers `lambda` (of the scaled constraints).
    pub(crate) fn hessian<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        x: &[f64],
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        for ((b, &l), &d) in self.lambda_buf.iter_mut().zip(lambda).zip(&self.con_scale) {
            *b = l * d;
        }
        let t = Instant::now();
        self.counts.hessians += 1;
        let r = nlp.hessian_values(x, self.obj_scale, &self.lambda_buf, values);
        self.time += t.elapsed().as_secs_f64();
        r?;
        check("hessian_values", values)
    }

    /// Least-squares weights and residual Jacobian at `x` (unscaled; the caller applies `s_f`).
    pub(crate) fn least_squares<N: Nlp + ?Sized>(
        &mut self,
        nlp: &mut N,
        x: &[f64],
        weights: &mut [f64],
        jac: &mut [f64],
    ) -> Result<(), EvalError> {
        let t = Instant::now();
        self.counts.hessians += 1;
        let r = nlp.least_squares_values(x, weights, jac);
        self.time += t.elapsed().as_secs_f64();
        r?;
        check("least_squares weights", weights)?;
        check("least_squares_values", jac)?;
        if let Some(i) = weights.iter().position(|&w| w < 0.0) {
            return Err(EvalError::Failed {
                what: "least_squares_values",
                detail: format!("weight {i} is negative ({})", weights[i]),
            });
        }
        Ok(())
    }

    /// Unscaled multipliers from scaled ones: `λ = d λ̃ / s_f`, `z = z̃ / s_f`.
    pub(crate) fn unscale_multipliers(&self, lam: &[f64], z: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let l = lam.iter().zip(&self.con_scale).map(|(&l, &d)| l * d / self.obj_scale).collect();
        let zz = z.iter().map(|&v| v / self.obj_scale).collect();
        debug_assert_eq!(z.len(), self.n);
        (l, zz)
    }
}
