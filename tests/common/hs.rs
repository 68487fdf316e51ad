//! The Hock-Schittkowski test set: problem definitions and an [`Nlp`] wrapper with exact
//! derivatives (hyper-dual AD).
//!
//! Each problem is one generic function `fn(x, c) -> f` (see `hs_a.rs`, `hs_b.rs`) written from
//! Hock & Schittkowski (1981), plus its start, bounds and constraint types. The same problems
//! are written independently in `python_ref/hs_ipopt.py` (CasADi), which records `f(x0)` and
//! `g(x0)`; the suite checks that both transcriptions agree there before comparing optima.

#![allow(dead_code)]

use super::ad::{Hd, Scalar};
use hybrid_trajopt::nlp::{EvalError, HessianKind, Nlp, SparsityPattern};

pub const INF: f64 = f64::INFINITY;

/// Constraint type of one row `c_i(x)`.
#[derive(Debug, Clone, Copy)]
pub enum Con {
    /// `c(x) = 0`.
    Eq,
    /// `c(x) ≥ 0`.
    Ge,
    /// `lo ≤ c(x) ≤ hi`.
    Range(f64, f64),
}

/// One test problem.
#[derive(Clone)]
pub struct Hs {
    pub name: &'static str,
    /// Short classification: bounds / equality / inequality / mixed / degenerate / nonconvex.
    pub class: &'static str,
    pub x0: Vec<f64>,
    pub xl: Vec<f64>,
    pub xu: Vec<f64>,
    pub cons: Vec<Con>,
    pub f64_fn: fn(&[f64], &mut [f64]) -> f64,
    pub hd_fn: fn(&[Hd], &mut [Hd]) -> Hd,
}

impl Hs {
    pub fn new(
        name: &'static str,
        class: &'static str,
        x0: &[f64],
        cons: &[Con],
        f64_fn: fn(&[f64], &mut [f64]) -> f64,
        hd_fn: fn(&[Hd], &mut [Hd]) -> Hd,
    ) -> Self {
        let n = x0.len();
        Self {
            name,
            class,
            x0: x0.to_vec(),
            xl: vec![-INF; n],
            xu: vec![INF; n],
            cons: cons.to_vec(),
            f64_fn,
            hd_fn,
        }
    }

    /// Sets lower bounds.
    pub fn lo(mut self, xl: &[f64]) -> Self {
        self.xl = xl.to_vec();
        self
    }

    /// Sets upper bounds.
    pub fn up(mut self, xu: &[f64]) -> Self {
        self.xu = xu.to_vec();
        self
    }

    pub fn n(&self) -> usize {
        self.x0.len()
    }

    pub fn m(&self) -> usize {
        self.cons.len()
    }

    /// `(f(x), c(x))` in f64.
    pub fn eval(&self, x: &[f64]) -> (f64, Vec<f64>) {
        let mut c = vec![0.0; self.m()];
        let f = (self.f64_fn)(x, &mut c);
        (f, c)
    }

    /// Constraint bounds.
    pub fn con_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.cons
            .iter()
            .map(|c| match *c {
                Con::Eq => (0.0, 0.0),
                Con::Ge => (0.0, INF),
                Con::Range(l, u) => (l, u),
            })
            .unzip()
    }
}

/// All problems of the suite.
pub fn problems() -> Vec<Hs> {
    let mut v = super::hs_a::problems();
    v.extend(super::hs_b::problems());
    v
}

/// Looks a problem up by name.
pub fn problem(name: &str) -> Hs {
    problems().into_iter().find(|p| p.name == name).unwrap_or_else(|| panic!("no problem {name}"))
}

/// [`Nlp`] for an [`Hs`] problem with exact derivatives and AD-detected sparsity.
pub struct HsNlp {
    pub p: Hs,
    jac: SparsityPattern,
    hess: SparsityPattern,
    xs: Vec<Hd>,
    cs: Vec<Hd>,
    /// Number of `objective` calls (for tests that inject failures).
    pub f_calls: usize,
}

/// Seeded sample points around `x0` (inside the bounds) for pattern detection.
fn samples(p: &Hs) -> Vec<Vec<f64>> {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = vec![p.x0.clone()];
    for _ in 0..4 {
        let x: Vec<f64> = (0..p.n())
            .map(|j| {
                let (l, u, s) = (p.xl[j], p.xu[j], 1.0 + p.x0[j].abs());
                match (l.is_finite(), u.is_finite()) {
                    (true, true) => l + (u - l) * (0.1 + 0.8 * rnd()),
                    (true, false) => l + 1e-3 + rnd() * s,
                    (false, true) => u - 1e-3 - rnd() * s,
                    (false, false) => p.x0[j] + (rnd() - 0.5) * s,
                }
            })
            .collect();
        out.push(x);
    }
    out
}

impl HsNlp {
    pub fn new(p: Hs) -> Self {
        let n = p.n();
        let m = p.m();
        let mut nlp = Self {
            jac: SparsityPattern::new(),
            hess: SparsityPattern::new(),
            xs: vec![Hd::k(0.0); n],
            cs: vec![Hd::k(0.0); m],
            f_calls: 0,
            p,
        };
        let pts = samples(&nlp.p);
        let mut jnz = vec![false; m * n];
        let mut hnz = vec![false; n * n];
        for x in &pts {
            for i in 0..n {
                for j in 0..=i {
                    let (f, c) = nlp.hd_eval(x, i, j);
                    if f.d != 0.0 || c.iter().any(|v| v.d != 0.0) {
                        hnz[i * n + j] = true;
                    }
                    if i == j {
                        for (k, ck) in c.iter().enumerate() {
                            if ck.b != 0.0 {
                                jnz[k * n + i] = true;
                            }
                        }
                    }
                }
            }
        }
        for j in 0..n {
            for k in 0..m {
                if jnz[k * n + j] {
                    nlp.jac.push(k, j);
                }
            }
            for i in j..n {
                if hnz[i * n + j] {
                    nlp.hess.push(i, j);
                }
            }
        }
        nlp
    }

    /// Evaluates at `x` seeded with `e_i ε₁ + e_j ε₂`.
    fn hd_eval(&mut self, x: &[f64], i: usize, j: usize) -> (Hd, Vec<Hd>) {
        for (k, xv) in self.xs.iter_mut().enumerate() {
            *xv = Hd::var(x[k], f64::from(u8::from(k == i)), f64::from(u8::from(k == j)));
        }
        let mut cs = std::mem::take(&mut self.cs);
        let f = (self.p.hd_fn)(&self.xs, &mut cs);
        let out = (f, cs.clone());
        self.cs = cs;
        out
    }

    pub fn jacobian_nnz(&self) -> usize {
        self.jac.len()
    }
}

impl Nlp for HsNlp {
    fn num_variables(&self) -> usize {
        self.p.n()
    }
    fn num_constraints(&self) -> usize {
        self.p.m()
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.p.xl);
        upper.copy_from_slice(&self.p.xu);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let (l, u) = self.p.con_bounds();
        lower.copy_from_slice(&l);
        upper.copy_from_slice(&u);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.p.x0);
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        self.f_calls += 1;
        let mut c = vec![0.0; self.p.m()];
        Ok((self.p.f64_fn)(x, &mut c))
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        for (i, g) in grad.iter_mut().enumerate() {
            *g = self.hd_eval(x, i, i).0.b;
        }
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        (self.p.f64_fn)(x, g);
        Ok(())
    }
    fn jacobian_pattern(&self) -> SparsityPattern {
        self.jac.clone()
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        let n = self.p.n();
        let m = self.p.m();
        let mut dense = vec![0.0; m * n];
        for i in 0..n {
            let (_, c) = self.hd_eval(x, i, i);
            for (k, ck) in c.iter().enumerate() {
                dense[k * n + i] = ck.b;
            }
        }
        let mut covered = vec![false; m * n];
        for (v, (&r, &cc)) in values.iter_mut().zip(self.jac.rows.iter().zip(&self.jac.cols)) {
            *v = dense[r * n + cc];
            covered[r * n + cc] = true;
        }
        for (k, (&d, &cov)) in dense.iter().zip(&covered).enumerate() {
            assert!(cov || d == 0.0, "{}: Jacobian entry {k} outside the pattern", self.p.name);
        }
        Ok(())
    }
    fn hessian_pattern(&self) -> Option<(HessianKind, SparsityPattern)> {
        Some((HessianKind::Lagrangian, self.hess.clone()))
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        let n = self.p.n();
        let mut covered = vec![false; n * n];
        let pat = self.hess.clone();
        for (v, (&i, &j)) in values.iter_mut().zip(pat.rows.iter().zip(&pat.cols)) {
            let (f, c) = self.hd_eval(x, i, j);
            *v = obj_factor * f.d + c.iter().zip(lambda).map(|(ck, l)| l * ck.d).sum::<f64>();
            covered[i * n + j] = true;
        }
        for i in 0..n {
            for j in 0..=i {
                if !covered[i * n + j] {
                    let (f, c) = self.hd_eval(x, i, j);
                    let h = obj_factor * f.d
                        + c.iter().zip(lambda).map(|(ck, l)| l * ck.d).sum::<f64>();
                    assert!(h == 0.0, "{}: Hessian ({i},{j}) outside the pattern", self.p.name);
                }
            }
        }
        Ok(())
    }
}
