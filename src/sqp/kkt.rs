//! KKT residuals of the scaled problem and the termination test.
//!
//! The entry point here is [`measures`]. With scaled `f̃ = s_f f`, `g̃ = D g` and multipliers
//! `λ̃, z̃` of the scaled problem (convention of [`crate::nlp`]):
//!
//! ```text
//!   inf_pr = max_i max(0, g̃_l,i − g̃_i, g̃_i − g̃_u,i)                  (bounds on x always hold)
//!   inf_du = ‖∇f̃ + J̃ᵀλ̃ + z̃‖∞ / s_d
//!   inf_co = max over finite sides of  λ̃⁺ (g̃_u − g̃),  λ̃⁻ (g̃ − g̃_l),  z̃⁺ (x_u − x),  z̃⁻ (x − x_l),
//!            divided by s_d
//!   s_d    = max(1, (‖λ̃‖₁ + ‖z̃‖₁) / (100 (m + n)))                      (IPOPT's s_max = 100)
//! ```

use crate::qp::is_finite_bound;

/// Scaled KKT residuals at one point.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Measures {
    pub(crate) inf_pr: f64,
    pub(crate) inf_du: f64,
    pub(crate) inf_co: f64,
}

impl Measures {
    pub(crate) fn within(&self, pr: f64, du: f64, co: f64) -> bool {
        self.inf_pr <= pr && self.inf_du <= du && self.inf_co <= co
    }

    /// `max(inf_pr / pr, inf_du / du, inf_co / co)`.
    pub(crate) fn score(&self, pr: f64, du: f64, co: f64) -> f64 {
        (self.inf_pr / pr).max(self.inf_du / du).max(self.inf_co / co)
    }
}

/// l1 and max violation of `lo ≤ c ≤ hi`.
pub(crate) fn violation(c: &[f64], lo: &[f64], hi: &[f64]) -> (f64, f64) {
    let mut l1 = 0.0;
    let mut mx = 0.0f64;
    for ((&ci, &l), &u) in c.iter().zip(lo).zip(hi) {
        let v = (l - ci).max(ci - u).max(0.0);
        l1 += v;
        mx = mx.max(v);
    }
    (l1, mx)
}

/// Zeroes the parts of multipliers that belong to infinite bound sides (a backend may return
/// tiny values there) so that signs match the bounds.
pub(crate) fn sanitize(mult: &mut [f64], lo: &[f64], hi: &[f64]) {
    for ((y, &l), &u) in mult.iter_mut().zip(lo).zip(hi) {
        if *y > 0.0 && !is_finite_bound(u) {
            *y = 0.0;
        }
        if *y < 0.0 && !is_finite_bound(l) {
            *y = 0.0;
        }
    }
}

fn compl(mult: &[f64], v: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    let mut mx = 0.0f64;
    for (((&y, &vi), &l), &u) in mult.iter().zip(v).zip(lo).zip(hi) {
        if l == u {
            continue;
        }
        let c = if y > 0.0 {
            y * (u - vi).max(0.0)
        } else if y < 0.0 {
            -y * (vi - l).max(0.0)
        } else {
            0.0
        };
        mx = mx.max(c);
    }
    mx
}

/// Residuals at `x`; `grad_lag` must hold `∇f̃ + J̃ᵀλ̃ + z̃`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn measures(
    grad_lag: &[f64],
    c: &[f64],
    cl: &[f64],
    cu: &[f64],
    x: &[f64],
    xl: &[f64],
    xu: &[f64],
    lam: &[f64],
    z: &[f64],
) -> Measures {
    let (_, inf_pr) = violation(c, cl, cu);
    let nm = (lam.len() + z.len()).max(1) as f64;
    let l1: f64 = lam.iter().chain(z).map(|v| v.abs()).sum();
    let sd = (l1 / (100.0 * nm)).max(1.0);
    let du = grad_lag.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let co = compl(lam, c, cl, cu).max(compl(z, x, xl, xu));
    Measures { inf_pr, inf_du: du / sd, inf_co: co / sd }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn violation_and_complementarity() {
        let c = [1.0, -2.0, 0.5];
        let lo = [0.0, -1.0, f64::NEG_INFINITY];
        let hi = [0.5, 1.0, f64::INFINITY];
        let (l1, mx) = violation(&c, &lo, &hi);
        assert_eq!(l1, 1.5);
        assert_eq!(mx, 1.0);
        let mut y = [2.0, -3.0, 1e-12];
        sanitize(&mut y, &lo, &hi);
        assert_eq!(y[2], 0.0);
        // y0 > 0 on the upper side: 2 * max(0, 0.5 - 1) = 0; y1 < 0 on the lower: 3 * 0 = 0.
        assert_eq!(compl(&y, &c, &lo, &hi), 0.0);
        let y = [-2.0, 0.0, 0.0];
        // Wrong side active: lower-bound multiplier with slack 1 - 0 = 1.
        assert_eq!(compl(&y, &c, &lo, &hi), 2.0);
    }
}
