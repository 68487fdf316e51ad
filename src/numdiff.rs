//! Finite differences shared by every derivative test and by `--check-derivatives`.
//!
//! The entry point here is [`jacobian_central`]. Steps are relative: `h = step · max(1, |x_i|)`.
//! With the default central step `eps^(1/3)` the truncation and rounding errors balance at about
//! `eps^(2/3) ≈ 4e-11` relative to the scale of the function.

use nalgebra::{DMatrix, DVector};

/// Default relative step for central differences: `eps^(1/3)`.
pub const CENTRAL_STEP: f64 = 6.055_454_452_393_343e-6;

/// Default relative step for forward differences: `sqrt(2 eps)`.
pub const FORWARD_STEP: f64 = 2.107_342_425_544_702e-8;

/// The absolute step used for coordinate `x` with relative step `step`.
#[inline]
pub fn step_for(x: f64, step: f64) -> f64 {
    step * x.abs().max(1.0)
}

/// Central-difference Jacobian of `f: R^n -> R^m` at `x` (`m × n`).
///
/// `f(x, out)` writes `f(x)` into `out` (length `m`).
pub fn jacobian_central<F>(mut f: F, x: &DVector<f64>, m: usize) -> DMatrix<f64>
where
    F: FnMut(&DVector<f64>, &mut DVector<f64>),
{
    let n = x.len();
    let mut jac = DMatrix::zeros(m, n);
    let mut xp = x.clone();
    let mut fp = DVector::zeros(m);
    let mut fm = DVector::zeros(m);
    for i in 0..n {
        let h = step_for(x[i], CENTRAL_STEP);
        xp[i] = x[i] + h;
        f(&xp, &mut fp);
        xp[i] = x[i] - h;
        f(&xp, &mut fm);
        xp[i] = x[i];
        jac.column_mut(i).copy_from(&((&fp - &fm) / (2.0 * h)));
    }
    jac
}

/// Forward-difference Jacobian of `f: R^n -> R^m` at `x` (`m × n`).
pub fn jacobian_forward<F>(mut f: F, x: &DVector<f64>, m: usize) -> DMatrix<f64>
where
    F: FnMut(&DVector<f64>, &mut DVector<f64>),
{
    let n = x.len();
    let mut jac = DMatrix::zeros(m, n);
    let mut xp = x.clone();
    let mut f0 = DVector::zeros(m);
    let mut fp = DVector::zeros(m);
    f(x, &mut f0);
    for i in 0..n {
        let h = step_for(x[i], FORWARD_STEP);
        xp[i] = x[i] + h;
        f(&xp, &mut fp);
        xp[i] = x[i];
        jac.column_mut(i).copy_from(&((&fp - &f0) / h));
    }
    jac
}

/// Largest entry of `|a - b|` divided by `max(1, max |b|)`: the relative error measure used in
/// every comparison with a reference.
pub fn relative_error(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = b.amax().max(1.0);
    (a - b).amax() / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_differences_of_a_smooth_map_are_accurate() {
        let x = DVector::from_vec(vec![0.3, -1.2, 2.5]);
        let f = |x: &DVector<f64>, out: &mut DVector<f64>| {
            out[0] = x[0].sin() * x[1];
            out[1] = x[2].exp() + x[0] * x[0];
        };
        let j = jacobian_central(f, &x, 2);
        let exact = DMatrix::from_row_slice(
            2,
            3,
            &[x[0].cos() * x[1], x[0].sin(), 0.0, 2.0 * x[0], 0.0, x[2].exp()],
        );
        assert!(relative_error(&j, &exact) < 1e-9);
        let jf = jacobian_forward(f, &x, 2);
        assert!(relative_error(&jf, &exact) < 1e-6);
    }
}
