//! How solves end when they cannot succeed: infeasible problems are reported as locally
//! infeasible, NaN/Inf or errors from callbacks as numerical errors (with a good iterate), limits
//! and user stops as such; bad input is an error. Nothing here may panic.

mod common;

use common::ad::Scalar;
use common::hs::{problem, Con, Hs, HsNlp};
use hybrid_trajopt::nlp::{EvalError, HessianKind, Nlp, SparsityPattern};
use hybrid_trajopt::qp::QpBackend;
use hybrid_trajopt::sqp::{solve, Solver, SqpError, SqpSettings, SqpStatus};
use std::ops::ControlFlow;

fn backends() -> Vec<QpBackend> {
    let mut v = vec![QpBackend::Clarabel];
    if QpBackend::Osqp.is_available() {
        v.push(QpBackend::Osqp);
    }
    v
}

fn settings(b: QpBackend) -> SqpSettings {
    SqpSettings { backend: b, ..SqpSettings::default() }
}

/// min x0² + x1²  s.t.  x0² + x1² ≤ 1,  x0 + x1 ≥ 3 (disjoint).
fn disjoint<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = T::k(1.0) - x[0] * x[0] - x[1] * x[1];
    c[1] = x[0] + x[1] - 3.0;
    x[0] * x[0] + x[1] * x[1]
}

/// min (x0 − 1)² + x1²  s.t.  x0² + 1 = 0 (no real solution; least violation at x0 = 0).
fn no_root<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * x[0] + 1.0;
    (x[0] - 1.0).powi(2) + x[1] * x[1]
}

#[test]
fn infeasible_problems_are_locally_infeasible() {
    let cases = [
        Hs::new("disjoint", "x", &[2.0, -1.0], &[Con::Ge, Con::Ge], disjoint::<f64>, disjoint),
        Hs::new("no_root", "x", &[0.7, 0.3], &[Con::Eq], no_root::<f64>, no_root),
    ];
    for b in backends() {
        for p in &cases {
            let mut nlp = HsNlp::new(p.clone());
            let r = solve(&mut nlp, settings(b)).unwrap();
            assert_eq!(r.status, SqpStatus::LocallyInfeasible, "{} with {}", p.name, b.name());
            assert!(
                r.constraint_violation > 0.1,
                "{}: violation {}",
                p.name,
                r.constraint_violation
            );
            // The reported point minimizes the violation locally: for `no_root` x0 → 0 (violation
            // 1); for `disjoint` x0 = x1 = 1/√2 (l1 violation 3 − √2, max 3 − √2).
            if p.name == "no_root" {
                // Violation 1 + x0², flat at its minimum: compare violations, not points.
                assert!(r.constraint_violation - 1.0 < 1e-4 && r.x[0].abs() < 1e-2, "{:?}", r.x);
            } else {
                let s = std::f64::consts::FRAC_1_SQRT_2;
                assert!((r.x[0] - s).abs() < 1e-3 && (r.x[1] - s).abs() < 1e-3, "{:?}", r.x);
            }
        }
    }
}

/// Delegates to an HS problem and injects failures.
struct Faulty {
    inner: HsNlp,
    /// Return NaN from the gradient from this derivative call on (1-based).
    nan_gradient_from: usize,
    /// Return NaN from the objective everywhere except at the starting point.
    nan_objective_off_start: bool,
    /// Return an error from the constraints from this function call on.
    error_constraints_from: usize,
    grad_calls: usize,
    fun_calls: usize,
    good_points: Vec<Vec<f64>>,
}

impl Faulty {
    fn new(name: &str) -> Self {
        Self {
            inner: HsNlp::new(problem(name)),
            nan_gradient_from: usize::MAX,
            nan_objective_off_start: false,
            error_constraints_from: usize::MAX,
            grad_calls: 0,
            fun_calls: 0,
            good_points: Vec::new(),
        }
    }
}

impl Nlp for Faulty {
    fn num_variables(&self) -> usize {
        self.inner.num_variables()
    }
    fn num_constraints(&self) -> usize {
        self.inner.num_constraints()
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.inner.variable_bounds(l, u)
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.inner.constraint_bounds(l, u)
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x)
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        self.fun_calls += 1;
        if self.nan_objective_off_start && self.fun_calls > 1 {
            return Ok(f64::NAN);
        }
        self.inner.objective(x)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.grad_calls += 1;
        self.inner.gradient(x, g)?;
        if self.grad_calls >= self.nan_gradient_from {
            g[0] = f64::NAN;
        } else {
            self.good_points.push(x.to_vec());
        }
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) -> Result<(), EvalError> {
        if self.fun_calls >= self.error_constraints_from {
            return Err(EvalError::Failed { what: "constraints", detail: "model blew up".into() });
        }
        self.inner.constraints(x, c)
    }
    fn jacobian_pattern(&self) -> SparsityPattern {
        self.inner.jacobian_pattern()
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        self.inner.jacobian_values(x, v)
    }
    fn hessian_pattern(&self) -> Option<(HessianKind, SparsityPattern)> {
        self.inner.hessian_pattern()
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        s: f64,
        l: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        self.inner.hessian_values(x, s, l, v)
    }
}

#[test]
fn nan_gradient_ends_with_numerical_error_and_a_good_iterate() {
    for b in backends() {
        let mut nlp = Faulty::new("hs071");
        nlp.nan_gradient_from = 4;
        let r = solve(&mut nlp, settings(b)).unwrap();
        assert_eq!(r.status, SqpStatus::NumericalError, "{}", b.name());
        assert_eq!(r.iterations, 2, "{}: stops at the step whose derivatives failed", b.name());
        assert!(r.x.iter().all(|v| v.is_finite()));
        assert!(r.objective.is_finite() && r.inf_du.is_finite());
        assert!(
            nlp.good_points.iter().any(|p| p == &r.x),
            "{}: the returned iterate must be one where every callback succeeded",
            b.name()
        );
        assert_eq!(r.stats.len(), 3, "rows for iterates 0, 1, 2");
    }
}

#[test]
fn nan_objective_at_every_trial_point_is_a_numerical_error() {
    let mut nlp = Faulty::new("hs071");
    nlp.nan_objective_off_start = true;
    let r = solve(&mut nlp, SqpSettings::default()).unwrap();
    assert_eq!(r.status, SqpStatus::NumericalError);
    assert_eq!(r.iterations, 0);
    assert_eq!(r.best_iteration, 0);
    // The start (pushed inside the bounds) is the last good iterate.
    assert!(r.x.iter().all(|v| v.is_finite()));
}

#[test]
fn callback_error_at_the_start_is_a_numerical_error() {
    let mut nlp = Faulty::new("hs071");
    nlp.error_constraints_from = 1;
    let r = solve(&mut nlp, SqpSettings::default()).unwrap();
    assert_eq!(r.status, SqpStatus::NumericalError);
    assert_eq!(r.iterations, 0);
    assert!(r.stats.is_empty());
    assert!(r.objective.is_nan(), "no evaluation succeeded, so no objective value");
}

#[test]
fn limits_and_user_stop_end_with_their_status() {
    let mut nlp = HsNlp::new(problem("hs071"));
    let s = SqpSettings { max_iter: 2, ..SqpSettings::default() };
    let r = solve(&mut nlp, s).unwrap();
    assert_eq!(r.status, SqpStatus::MaxIterations);
    assert_eq!(r.iterations, 2);
    assert!(r.best_iteration <= 2);

    let s = SqpSettings { max_time: 1e-9, ..SqpSettings::default() };
    let r = solve(&mut nlp, s).unwrap();
    assert_eq!(r.status, SqpStatus::TimeLimit);

    let mut solver = Solver::new(&nlp, SqpSettings::default()).unwrap();
    let mut seen = Vec::new();
    let (tx, rx) = std::sync::mpsc::channel();
    solver.set_progress_callback(Box::new(move |st| {
        let _ = tx.send(st.iter);
        if st.iter >= 3 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }));
    let r = solver.solve(&mut nlp).unwrap();
    seen.extend(rx.try_iter());
    assert_eq!(r.status, SqpStatus::UserStop);
    assert_eq!(seen, vec![0, 1, 2, 3]);
}

#[test]
fn bad_input_is_an_error() {
    let nlp = HsNlp::new(problem("hs071"));
    let s = SqpSettings { tol_primal: 0.0, ..SqpSettings::default() };
    assert!(matches!(Solver::new(&nlp, s), Err(SqpError::Settings(_))));
    let mut nlp = HsNlp::new(problem("hs071"));
    let mut solver = Solver::new(&nlp, SqpSettings::default()).unwrap();
    assert!(matches!(
        solver.solve_from(&mut nlp, &[1.0, 2.0]),
        Err(SqpError::Dimension { what: "x0", expected: 4, got: 2 })
    ));
    assert!(solver.solve_from(&mut nlp, &[1.0, f64::NAN, 1.0, 1.0]).is_err());
    // Inconsistent bounds.
    let mut p = problem("hs071");
    p.xl[2] = 6.0;
    let mut nlp = HsNlp::new(p);
    let err = solve(&mut nlp, SqpSettings::default()).unwrap_err();
    assert!(err.to_string().contains("variable 2"), "{err}");
    // BFGS beyond its size limit.
    let nlp = HsNlp::new(problem("hs071"));
    let s = SqpSettings {
        hessian: hybrid_trajopt::sqp::HessianMode::Bfgs,
        bfgs_max_variables: 3,
        ..SqpSettings::default()
    };
    assert!(matches!(Solver::new(&nlp, s), Err(SqpError::BfgsTooLarge { n: 4, max: 3 })));
}

/// With a main-QP factory (the lift's structured backend) the elastic QP, which has no
/// structured form, is never handed to the settings' sparse backend unless allowed: an
/// infeasible linearization then ends the solve at once with `qp_failed` (issue 12: an elastic
/// QP on the unreduced RH5 QP ran for more than 9 minutes). Allowed, the same problem is found
/// locally infeasible through the elastic QPs as without a factory.
#[test]
fn with_a_qp_factory_the_elastic_qp_needs_permission() {
    let p = Hs::new("no_root", "x", &[0.7, 0.3], &[Con::Eq], no_root::<f64>, no_root);
    for allow in [false, true] {
        let mut nlp = HsNlp::new(p.clone());
        let mut solver = Solver::new(&nlp, settings(QpBackend::Clarabel)).unwrap();
        let qp = hybrid_trajopt::qp::QpSettings::default();
        solver.set_qp_factory(
            "clarabel (as a factory)",
            Box::new(move |q| hybrid_trajopt::qp::create_solver(QpBackend::Clarabel, q, &qp)),
        );
        solver.allow_unstructured_elastic(allow);
        let r = solver.solve(&mut nlp).unwrap();
        let expected = if allow { SqpStatus::LocallyInfeasible } else { SqpStatus::QpFailed };
        assert_eq!(r.status, expected, "allow_unstructured_elastic({allow})");
        assert!(r.timing.longest_qp_solve > 0.0 && r.timing.longest_qp_solve <= r.timing.qp_solve);
    }
}
