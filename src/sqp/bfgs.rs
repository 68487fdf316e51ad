//! Damped BFGS approximation of the Lagrangian Hessian (dense).
//!
//! The entry point here is [`Bfgs`]. Powell's damping keeps the matrix positive definite:
//! with `s = x⁺ − x`, `y = ∇ₓL(x⁺, λ⁺) − ∇ₓL(x, λ⁺)`, if `sᵀy < 0.2 sᵀBs` then `y` is replaced by
//! `r = θ y + (1 − θ) B s` with `θ = 0.8 sᵀBs / (sᵀBs − sᵀy)`, so that `sᵀr = 0.2 sᵀBs > 0`.
//! Before the first update `B = I` is rescaled to `(yᵀy / sᵀy) I` when `sᵀy > 0`.

use nalgebra::{DMatrix, DVector};

pub(crate) struct Bfgs {
    b: DMatrix<f64>,
    bs: DVector<f64>,
    r: DVector<f64>,
    updated: bool,
}

impl Bfgs {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            b: DMatrix::identity(n, n),
            bs: DVector::zeros(n),
            r: DVector::zeros(n),
            updated: false,
        }
    }

    /// Back to the identity.
    pub(crate) fn reset(&mut self) {
        self.b.fill_with_identity();
        self.updated = false;
    }

    /// Damped update with step `s` and gradient difference `y`; skipped if `s` is negligible.
    pub(crate) fn update(&mut self, s: &[f64], y: &[f64]) {
        let n = s.len();
        let s = DVector::from_column_slice(s);
        let y = DVector::from_column_slice(y);
        let ss = s.dot(&s);
        if ss <= f64::EPSILON * f64::EPSILON {
            return;
        }
        let sy = s.dot(&y);
        if !self.updated && sy > 0.0 {
            let scale = y.dot(&y) / sy;
            if scale.is_finite() && scale > 0.0 {
                self.b.fill_with_identity();
                self.b *= scale;
            }
        }
        self.b.mul_to(&s, &mut self.bs);
        let sbs = s.dot(&self.bs);
        if !(sbs > 0.0 && sbs.is_finite()) {
            self.reset();
            return;
        }
        let theta = if sy >= 0.2 * sbs { 1.0 } else { 0.8 * sbs / (sbs - sy) };
        for i in 0..n {
            self.r[i] = theta * y[i] + (1.0 - theta) * self.bs[i];
        }
        let sr = s.dot(&self.r);
        if !(sr > 0.0 && sr.is_finite()) {
            return;
        }
        for j in 0..n {
            for i in 0..n {
                self.b[(i, j)] += -self.bs[i] * self.bs[j] / sbs + self.r[i] * self.r[j] / sr;
            }
        }
        self.updated = true;
    }

    /// Writes the upper triangle column by column (the order of a dense upper CSC pattern).
    pub(crate) fn write_upper(&self, out: &mut [f64]) {
        let n = self.b.nrows();
        let mut k = 0;
        for j in 0..n {
            for i in 0..=j {
                out[k] = 0.5 * (self.b[(i, j)] + self.b[(j, i)]);
                k += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn secant_condition_and_positive_definiteness() {
        let mut b = Bfgs::new(3);
        let s = [0.3, -0.2, 0.5];
        let y = [1.0, 0.4, 0.9];
        b.update(&s, &y);
        // Undamped (sᵀy > 0.2 sᵀBs): B s = y exactly.
        let bs = &b.b * DVector::from_column_slice(&s);
        for i in 0..3 {
            assert!((bs[i] - y[i]).abs() < 1e-12);
        }
        // A negative-curvature pair is damped and keeps B positive definite.
        b.update(&[1.0, 0.0, 0.0], &[-1.0, 0.0, 0.0]);
        let eig = b.b.clone().symmetric_eigen().eigenvalues;
        assert!(eig.iter().all(|&e| e > 0.0), "{eig}");
    }
}
