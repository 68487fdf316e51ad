//! Forward-mode automatic differentiation with hyper-dual numbers, for exact first and second
//! derivatives of the test problems.
//!
//! A hyper-dual number `a + b ε₁ + c ε₂ + d ε₁ε₂` with `ε₁² = ε₂² = 0`: evaluating `f` at
//! `x + eᵢ ε₁ + eⱼ ε₂` gives `f`, `∂f/∂xᵢ` (b), `∂f/∂xⱼ` (c) and `∂²f/∂xᵢ∂xⱼ` (d) exactly (no
//! truncation error). Problems are written once, generic over [`Scalar`].

#![allow(dead_code)]

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The operations the test problems use.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant.
    fn k(v: f64) -> Self;
    /// Real part.
    fn re(self) -> f64;
    /// `self^n`.
    fn powi(self, n: i32) -> Self;
    /// `self^p` for a constant `p` (`self > 0`).
    fn powf(self, p: f64) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Exponential.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
}

impl Scalar for f64 {
    fn k(v: f64) -> Self {
        v
    }
    fn re(self) -> f64 {
        self
    }
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    fn powf(self, p: f64) -> Self {
        f64::powf(self, p)
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn exp(self) -> Self {
        f64::exp(self)
    }
    fn ln(self) -> Self {
        f64::ln(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// Hyper-dual number `a + b ε₁ + c ε₂ + d ε₁ε₂`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hd {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
}

impl Hd {
    /// A variable with value `v` and seeds `b`, `c`.
    pub fn var(v: f64, b: f64, c: f64) -> Self {
        Self { a: v, b, c, d: 0.0 }
    }

    /// `g(self)` given `g(a)`, `g'(a)`, `g''(a)`.
    fn chain(self, g: f64, g1: f64, g2: f64) -> Self {
        Self { a: g, b: g1 * self.b, c: g1 * self.c, d: g1 * self.d + g2 * self.b * self.c }
    }
}

impl Add for Hd {
    type Output = Hd;
    fn add(self, o: Hd) -> Hd {
        Hd { a: self.a + o.a, b: self.b + o.b, c: self.c + o.c, d: self.d + o.d }
    }
}
impl Sub for Hd {
    type Output = Hd;
    fn sub(self, o: Hd) -> Hd {
        Hd { a: self.a - o.a, b: self.b - o.b, c: self.c - o.c, d: self.d - o.d }
    }
}
impl Mul for Hd {
    type Output = Hd;
    fn mul(self, o: Hd) -> Hd {
        Hd {
            a: self.a * o.a,
            b: self.a * o.b + self.b * o.a,
            c: self.a * o.c + self.c * o.a,
            d: self.a * o.d + self.b * o.c + self.c * o.b + self.d * o.a,
        }
    }
}
impl Div for Hd {
    type Output = Hd;
    fn div(self, o: Hd) -> Hd {
        let inv = o.chain(1.0 / o.a, -1.0 / (o.a * o.a), 2.0 / (o.a * o.a * o.a));
        self * inv
    }
}
impl Neg for Hd {
    type Output = Hd;
    fn neg(self) -> Hd {
        Hd { a: -self.a, b: -self.b, c: -self.c, d: -self.d }
    }
}
impl Add<f64> for Hd {
    type Output = Hd;
    fn add(self, o: f64) -> Hd {
        Hd { a: self.a + o, ..self }
    }
}
impl Sub<f64> for Hd {
    type Output = Hd;
    fn sub(self, o: f64) -> Hd {
        Hd { a: self.a - o, ..self }
    }
}
impl Mul<f64> for Hd {
    type Output = Hd;
    fn mul(self, o: f64) -> Hd {
        Hd { a: self.a * o, b: self.b * o, c: self.c * o, d: self.d * o }
    }
}
impl Div<f64> for Hd {
    type Output = Hd;
    fn div(self, o: f64) -> Hd {
        self * (1.0 / o)
    }
}

impl Scalar for Hd {
    fn k(v: f64) -> Self {
        Hd { a: v, b: 0.0, c: 0.0, d: 0.0 }
    }
    fn re(self) -> f64 {
        self.a
    }
    fn powi(self, n: i32) -> Self {
        let a = self.a;
        let nf = f64::from(n);
        let g1 = if n == 0 { 0.0 } else { nf * a.powi(n - 1) };
        let g2 = if (0..=1).contains(&n) { 0.0 } else { nf * (nf - 1.0) * a.powi(n - 2) };
        self.chain(a.powi(n), g1, g2)
    }
    fn powf(self, p: f64) -> Self {
        let a = self.a;
        self.chain(a.powf(p), p * a.powf(p - 1.0), p * (p - 1.0) * a.powf(p - 2.0))
    }
    fn sin(self) -> Self {
        let (s, c) = self.a.sin_cos();
        self.chain(s, c, -s)
    }
    fn cos(self) -> Self {
        let (s, c) = self.a.sin_cos();
        self.chain(c, -s, -c)
    }
    fn exp(self) -> Self {
        let e = self.a.exp();
        self.chain(e, e, e)
    }
    fn ln(self) -> Self {
        let a = self.a;
        self.chain(a.ln(), 1.0 / a, -1.0 / (a * a))
    }
    fn sqrt(self) -> Self {
        let s = self.a.sqrt();
        self.chain(s, 0.5 / s, -0.25 / (s * self.a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f<T: Scalar>(x: T, y: T) -> T {
        (x * y).sin() + (x / y).exp() - (x * x + 1.0).ln() * y.sqrt() + x.powi(3) * y.powf(1.5)
    }

    #[test]
    fn second_derivatives_match_central_differences() {
        let (x, y) = (0.7, 1.3);
        let hd = f(Hd::var(x, 1.0, 0.0), Hd::var(y, 0.0, 1.0));
        let h = 1e-4;
        let fd =
            (f(x + h, y + h) - f(x + h, y - h) - f(x - h, y + h) + f(x - h, y - h)) / (4.0 * h * h);
        assert!((hd.d - fd).abs() < 1e-6, "{} vs {fd}", hd.d);
        let hxx = f(Hd::var(x, 1.0, 1.0), Hd::var(y, 0.0, 0.0)).d;
        let fdxx = (f(x + h, y) - 2.0 * f(x, y) + f(x - h, y)) / (h * h);
        assert!((hxx - fdxx).abs() < 1e-5, "{hxx} vs {fdxx}");
        let gx = (f(x + 1e-6, y) - f(x - 1e-6, y)) / 2e-6;
        assert!((hd.b - gx).abs() < 1e-8);
    }
}
