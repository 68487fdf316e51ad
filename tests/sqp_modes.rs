//! Hessian modes (Gauss-Newton from residuals, the problem's own Gauss-Newton, damped BFGS), the
//! iteration log, and re-solving with one solver (patterns fixed once).

#![allow(clippy::needless_range_loop)]

mod common;

use common::hs::{problem, HsNlp};
use common::reference::load;
use hybrid_trajopt::nlp::{EvalError, HessianKind, LeastSquaresPattern, Nlp, SparsityPattern};
use hybrid_trajopt::sqp::{solve, HessianMode, Solver, SqpSettings, SqpStatus};
use std::io::Write;
use std::sync::{Arc, Mutex};

/// Fit `y = a exp(b t) + c` to noise-free data of `(a, b, c) = (2, -0.7, 0.5)` with the
/// constraint `a + c = 2.5` and `b >= -5`: `f = ½ Σ w_i r_i²`, solution at the true parameters.
struct ExpFit {
    t: Vec<f64>,
    y: Vec<f64>,
    w: Vec<f64>,
    /// Offer the Gauss-Newton Hessian through `hessian_values` instead of residuals.
    as_problem_hessian: bool,
}

const TRUE: [f64; 3] = [2.0, -0.7, 0.5];

impl ExpFit {
    fn new(as_problem_hessian: bool) -> Self {
        let t: Vec<f64> = (0..12).map(|i| 0.25 * i as f64).collect();
        let y = t.iter().map(|&t| TRUE[0] * (TRUE[1] * t).exp() + TRUE[2]).collect();
        let w = (0..12).map(|i| 1.0 + 0.1 * i as f64).collect();
        Self { t, y, w, as_problem_hessian }
    }
    fn residuals(&self, x: &[f64]) -> Vec<f64> {
        self.t.iter().zip(&self.y).map(|(&t, &y)| x[0] * (x[1] * t).exp() + x[2] - y).collect()
    }
    fn jac(&self, x: &[f64]) -> Vec<[f64; 3]> {
        self.t.iter().map(|&t| [(x[1] * t).exp(), x[0] * t * (x[1] * t).exp(), 1.0]).collect()
    }
}

impl Nlp for ExpFit {
    fn num_variables(&self) -> usize {
        3
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l.copy_from_slice(&[f64::NEG_INFINITY, -5.0, f64::NEG_INFINITY]);
        u.fill(f64::INFINITY);
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l[0] = 2.5;
        u[0] = 2.5;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[1.0, -0.2, 1.0]);
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(0.5 * self.residuals(x).iter().zip(&self.w).map(|(r, w)| w * r * r).sum::<f64>())
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g.fill(0.0);
        for ((r, j), w) in self.residuals(x).iter().zip(self.jac(x)).zip(&self.w) {
            for k in 0..3 {
                g[k] += w * r * j[k];
            }
        }
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) -> Result<(), EvalError> {
        c[0] = x[0] + x[2];
        Ok(())
    }
    fn jacobian_pattern(&self) -> SparsityPattern {
        let mut p = SparsityPattern::new();
        p.push(0, 0);
        p.push(0, 2);
        p
    }
    fn jacobian_values(&mut self, _x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        v.fill(1.0);
        Ok(())
    }
    fn hessian_pattern(&self) -> Option<(HessianKind, SparsityPattern)> {
        self.as_problem_hessian.then(|| (HessianKind::GaussNewton, SparsityPattern::dense_lower(3)))
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        s: f64,
        _lambda: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        // Lower triangle column by column: (0,0) (1,0) (2,0) (1,1) (2,1) (2,2).
        let idx = [(0, 0), (1, 0), (2, 0), (1, 1), (2, 1), (2, 2)];
        v.fill(0.0);
        for (j, w) in self.jac(x).iter().zip(&self.w) {
            for (k, &(a, b)) in idx.iter().enumerate() {
                v[k] += s * w * j[a] * j[b];
            }
        }
        Ok(())
    }
    fn least_squares_pattern(&self) -> Option<LeastSquaresPattern> {
        (!self.as_problem_hessian).then(|| LeastSquaresPattern {
            n_residuals: self.t.len(),
            jacobian: SparsityPattern::dense(self.t.len(), 3),
        })
    }
    fn least_squares_values(
        &mut self,
        x: &[f64],
        weights: &mut [f64],
        jac: &mut [f64],
    ) -> Result<(), EvalError> {
        weights.copy_from_slice(&self.w);
        let m = self.t.len();
        for (i, j) in self.jac(x).iter().enumerate() {
            for k in 0..3 {
                jac[k * m + i] = j[k]; // dense pattern is column by column
            }
        }
        Ok(())
    }
}

#[test]
fn gauss_newton_from_residuals_and_from_the_problem_agree() {
    for as_problem in [false, true] {
        let mut nlp = ExpFit::new(as_problem);
        let r = solve(&mut nlp, SqpSettings::default()).unwrap();
        assert_eq!(r.status, SqpStatus::Solved, "problem GN: {as_problem}");
        for (xk, tk) in r.x.iter().zip(TRUE) {
            assert!((xk - tk).abs() < 1e-6, "{:?} vs {TRUE:?}", r.x);
        }
        // Zero residual at the solution: Gauss-Newton converges fast.
        assert!(r.iterations <= 15, "{} iterations", r.iterations);
        assert!(r.objective < 1e-12);
    }
}

#[test]
fn bfgs_matches_ipopt_on_hs_problems() {
    let reference = load();
    for name in ["hs071", "hs035", "hs043", "hs076", "hs100", "hs006", "hs028"] {
        let mut nlp = HsNlp::new(problem(name));
        let s = SqpSettings { hessian: HessianMode::Bfgs, ..SqpSettings::default() };
        let r = solve(&mut nlp, s).unwrap();
        let ip = reference.problems[name].objective;
        assert!(r.status.is_success(), "{name}: {:?}", r.status);
        assert!(
            (r.objective - ip).abs() <= 1e-6 * ip.abs().max(1.0),
            "{name}: BFGS {} vs IPOPT {ip}",
            r.objective
        );
    }
}

#[derive(Clone, Default)]
struct Shared(Arc<Mutex<Vec<u8>>>);
impl Write for Shared {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.lock().map_err(|_| std::io::Error::other("poisoned"))?.extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn iteration_log_has_one_row_per_iterate() {
    let mut nlp = HsNlp::new(problem("hs071"));
    let buf = Shared::default();
    let mut solver = Solver::new(&nlp, SqpSettings::default()).unwrap();
    solver.set_log_writer(Box::new(buf.clone()));
    // Quiet by default: nothing written.
    solver.solve(&mut nlp).unwrap();
    assert!(buf.0.lock().unwrap().is_empty());
    solver.set_print_level(1);
    let r = solver.solve(&mut nlp).unwrap();
    let text = String::from_utf8(buf.0.lock().unwrap().clone()).unwrap();
    assert!(text.contains("iter    objective    inf_pr   inf_du"), "{text}");
    let rows = text
        .lines()
        .filter(|l| l.split_whitespace().next().is_some_and(|w| w.parse::<usize>().is_ok()))
        .count();
    assert_eq!(rows, r.iterations + 1, "{text}");
    assert!(text.contains("status: solved"), "{text}");
}

#[test]
fn one_solver_solves_repeatedly_from_different_starts() {
    let mut nlp = HsNlp::new(problem("hs071"));
    let mut solver = Solver::new(&nlp, SqpSettings::default()).unwrap();
    let a = solver.solve(&mut nlp).unwrap();
    let b = solver.solve(&mut nlp).unwrap();
    assert_eq!(a.x, b.x, "a re-solve from the same start is deterministic");
    let c = solver.solve_from(&mut nlp, &[1.5, 4.5, 3.5, 1.5]).unwrap();
    assert_eq!(c.status, SqpStatus::Solved);
    assert!((c.objective - a.objective).abs() < 1e-6);
    assert!(c.timing.qp_setup == 0.0, "the QP backend is set up only once");
}
