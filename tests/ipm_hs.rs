//! The interior-point solver (dense KKT backend) on the Hock-Schittkowski suite against IPOPT
//! from the same starts (`tests/data/hs_ipopt.json`, written by `python_ref/hs_ipopt.py`).
//! Inequality rows become equalities with a bounded slack (`g(x) − s = 0`, `g_l ≤ s ≤ g_u`),
//! as IPOPT itself treats them.

mod common;

use common::hs::{problems, HsNlp};
use common::reference::load;
use common::suite::{NO_KKT_POINT, WORSE_LOCAL_OPTIMA};
use hybrid_trajopt::ipm::{DenseKkt, Ipm, IpmSettings, IpmStatus, MuStrategy};
use hybrid_trajopt::nlp::{EvalError, HessianKind, Nlp, SparsityPattern};

/// `inner` with a slack variable per inequality row.
struct Slacked {
    inner: HsNlp,
    n: usize,
    /// Rows with a slack, and the slack's variable index.
    slack_of: Vec<Option<usize>>,
    gl: Vec<f64>,
    gu: Vec<f64>,
}

impl Slacked {
    fn new(inner: HsNlp) -> Self {
        let n = inner.num_variables();
        let m = inner.num_constraints();
        let (mut gl, mut gu) = (vec![0.0; m], vec![0.0; m]);
        inner.constraint_bounds(&mut gl, &mut gu);
        let mut next = n;
        let slack_of = (0..m)
            .map(|i| {
                (gl[i] != gu[i]).then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect();
        Self { inner, n: next, slack_of, gl, gu }
    }

    fn n_inner(&self) -> usize {
        self.inner.num_variables()
    }
}

impl Nlp for Slacked {
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_constraints(&self) -> usize {
        self.inner.num_constraints()
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let ni = self.n_inner();
        self.inner.variable_bounds(&mut lower[..ni], &mut upper[..ni]);
        for (i, s) in self.slack_of.iter().enumerate() {
            if let Some(j) = s {
                lower[*j] = self.gl[i];
                upper[*j] = self.gu[i];
            }
        }
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for (i, s) in self.slack_of.iter().enumerate() {
            let v = if s.is_some() { 0.0 } else { self.gl[i] };
            lower[i] = v;
            upper[i] = v;
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        let ni = self.n_inner();
        self.inner.initial_point(&mut x[..ni]);
        let mut g = vec![0.0; self.num_constraints()];
        let x0 = x[..ni].to_vec();
        let mut inner = HsNlp::new(self.inner.p.clone());
        let _ = inner.constraints(&x0, &mut g);
        for (i, s) in self.slack_of.iter().enumerate() {
            if let Some(j) = s {
                x[*j] = g[i];
            }
        }
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        let ni = self.n_inner();
        self.inner.objective(&x[..ni])
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        let ni = self.n_inner();
        grad.fill(0.0);
        self.inner.gradient(&x[..ni], &mut grad[..ni])
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        let ni = self.n_inner();
        self.inner.constraints(&x[..ni], g)?;
        for (i, s) in self.slack_of.iter().enumerate() {
            if let Some(j) = s {
                g[i] -= x[*j];
            }
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> SparsityPattern {
        let mut p = self.inner.jacobian_pattern();
        for (i, s) in self.slack_of.iter().enumerate() {
            if let Some(j) = s {
                p.push(i, *j);
            }
        }
        p
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        let ni = self.n_inner();
        let k = self.inner.jacobian_pattern().len();
        self.inner.jacobian_values(&x[..ni], &mut values[..k])?;
        values[k..].fill(-1.0);
        Ok(())
    }
    fn hessian_pattern(&self) -> Option<(HessianKind, SparsityPattern)> {
        self.inner.hessian_pattern()
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        let ni = self.n_inner();
        self.inner.hessian_values(&x[..ni], obj_factor, lambda, values)
    }
}

/// Largest violation of the original problem's constraints and bounds at `x`.
fn violation(name: &str, x: &[f64]) -> f64 {
    let p = problems().into_iter().find(|p| p.name == name).unwrap();
    let (_, g) = p.eval(x);
    let (gl, gu) = p.con_bounds();
    let mut v = 0.0f64;
    for i in 0..g.len() {
        v = v.max(gl[i] - g[i]).max(g[i] - gu[i]);
    }
    for (j, &xj) in x.iter().enumerate() {
        v = v.max(p.xl[j] - xj).max(xj - p.xu[j]);
    }
    v
}

fn solve(name: &str, strategy: MuStrategy) -> (IpmStatus, f64, usize, Vec<f64>) {
    let p = problems().into_iter().find(|p| p.name == name).unwrap();
    let ni = p.n();
    let mut nlp = Slacked::new(HsNlp::new(p));
    let mut backend = DenseKkt::new(&nlp).unwrap();
    let settings = IpmSettings { mu_strategy: strategy, max_iter: 500, ..IpmSettings::default() };
    let r = Ipm::new(settings).unwrap().solve(&mut nlp, &mut backend).unwrap();
    (r.status, r.objective, r.iterations, r.x[..ni].to_vec())
}

/// Every problem IPOPT solves is solved to IPOPT's objective (1e-6 relative), with both barrier
/// strategies, or to another feasible local minimizer that is better (marked `*` in the table,
/// with the documented worse one of hs016); the iteration counts are printed next to IPOPT's.
#[test]
fn hs_suite_matches_ipopt() {
    let reference = load();
    let mut failures = Vec::new();
    let mut table = String::from("problem      IPOPT  monotone  adaptive\n");
    for p in problems() {
        let r = &reference.problems[p.name];
        if !r.success || NO_KKT_POINT.iter().any(|(n, _, _)| *n == p.name) {
            continue;
        }
        let mut row = format!("{:<12} {:5}", p.name, r.iterations);
        for strategy in [MuStrategy::Monotone, MuStrategy::Adaptive] {
            let (status, f, it, x) = solve(p.name, strategy);
            row += &format!("  {it:8}");
            let tol = 1e-6 * r.objective.abs().max(1.0);
            // Another local minimizer is fine if it is feasible and better than IPOPT's, or
            // the documented worse one (the same as the SQP's, see `WORSE_LOCAL_OPTIMA`).
            let better = f < r.objective - tol && violation(p.name, &x) < 1e-7;
            let known = WORSE_LOCAL_OPTIMA
                .iter()
                .any(|(n, fk, _)| *n == p.name && (f - fk).abs() <= 1e-6 * fk.abs());
            if better || known {
                row += "*";
            }
            if !status.is_success() || ((f - r.objective).abs() > tol && !better && !known) {
                failures.push(format!(
                    "{} ({strategy:?}): {} f = {f:.10e}, IPOPT {:.10e}",
                    p.name,
                    status.name(),
                    r.objective
                ));
            }
        }
        table += &row;
        table.push('\n');
    }
    println!("{table}");
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}
