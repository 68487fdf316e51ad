//! The interior point's local infeasibility certificate on small problems whose infeasibility
//! and least-violation points are known in closed form, and that it does not fire on their
//! feasible counterparts.
//!
//! `min (x₁ − 0.5)² + (x₂ − 0.3)²` within the box `|xᵢ| ≤ b`, with one equality row:
//! - *circle*: `x₁² + x₂² = 4`. For `b = 1` the largest `x₁² + x₂²` in the box is 2 (at the
//!   corners), so no point is feasible; the l1 violation `|x₁² + x₂² − 4|` is stationary in the
//!   box only at the corners, where it is 2 (elsewhere the gradient `2x` has a component that
//!   can still grow `|x|`). For `b = 3` the problem is feasible.
//! - *line*: `x₁ + x₂ = 10`. For `b = 1`, `x₁ + x₂ ≤ 2`: infeasible, the only stationary point
//!   of `|x₁ + x₂ − 10|` in the box is `(1, 1)`, violation 8. For `b = 6` it is feasible.

use hybrid_trajopt::ipm::{DenseKkt, Ipm, IpmResult, IpmSettings, IpmStatus};
use hybrid_trajopt::nlp::{EvalError, HessianKind, Nlp, SparsityPattern};

/// The equality row of the problem.
#[derive(Clone, Copy)]
enum Row {
    Circle,
    Line,
}

struct Boxed {
    row: Row,
    b: f64,
}

impl Nlp for Boxed {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(-self.b);
        upper.fill(self.b);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(0.0);
        upper.fill(0.0);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[0.2, -0.1]);
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        Ok((x[0] - 0.5).powi(2) + (x[1] - 0.3).powi(2))
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        grad[0] = 2.0 * (x[0] - 0.5);
        grad[1] = 2.0 * (x[1] - 0.3);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = match self.row {
            Row::Circle => x[0] * x[0] + x[1] * x[1] - 4.0,
            Row::Line => x[0] + x[1] - 10.0,
        };
        Ok(())
    }
    fn jacobian_pattern(&self) -> SparsityPattern {
        let mut p = SparsityPattern::new();
        p.push(0, 0);
        p.push(0, 1);
        p
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        match self.row {
            Row::Circle => values.copy_from_slice(&[2.0 * x[0], 2.0 * x[1]]),
            Row::Line => values.copy_from_slice(&[1.0, 1.0]),
        }
        Ok(())
    }
    fn hessian_pattern(&self) -> Option<(HessianKind, SparsityPattern)> {
        let mut p = SparsityPattern::new();
        p.push(0, 0);
        p.push(1, 1);
        Some((HessianKind::Lagrangian, p))
    }
    fn hessian_values(
        &mut self,
        _x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        let curvature = match self.row {
            Row::Circle => 2.0 * lambda[0],
            Row::Line => 0.0,
        };
        values.fill(2.0 * obj_factor + curvature);
        Ok(())
    }
}

fn solve(row: Row, b: f64) -> IpmResult {
    let mut nlp = Boxed { row, b };
    let mut backend = DenseKkt::new(&nlp).unwrap();
    let settings = IpmSettings { max_iter: 500, ..IpmSettings::default() };
    Ipm::new(settings).unwrap().solve(&mut nlp, &mut backend).unwrap()
}

/// Infeasible in the box: `locally_infeasible`, at the closed-form stationary point of the
/// violation, with the checked certificate recorded.
#[test]
fn an_infeasible_box_ends_locally_infeasible_at_the_least_violation_point() {
    for (row, corner_violation) in [(Row::Circle, 2.0), (Row::Line, 8.0)] {
        let r = solve(row, 1.0);
        assert_eq!(r.status, IpmStatus::LocallyInfeasible, "{}", r.message);
        let cert = r.infeasibility.expect("a locally infeasible end records its certificate");
        assert!(cert.stationarity <= cert.stationarity_tol, "{cert:?}");
        assert_eq!(cert.violated_rows, 1, "{cert:?}");
        // At a corner of the box (the line's only stationary point is (1, 1)).
        for &xi in &r.x {
            assert!((xi.abs() - 1.0).abs() <= 1e-6, "x = {:?}", r.x);
        }
        if matches!(row, Row::Line) {
            assert!(r.x.iter().all(|&xi| xi > 0.0), "x = {:?}", r.x);
        }
        assert!((cert.violation_max - corner_violation).abs() <= 1e-5, "{cert:?}");
        assert!((r.constraint_violation - corner_violation).abs() <= 1e-5);
        assert!(r.message.contains("stationary point"), "{}", r.message);
    }
}

/// The same problems with a box that holds feasible points are solved, without a certificate.
#[test]
fn the_feasible_counterparts_are_solved_without_a_certificate() {
    for (row, b) in [(Row::Circle, 3.0), (Row::Line, 6.0)] {
        let r = solve(row, b);
        assert_eq!(r.status, IpmStatus::Solved, "{}", r.message);
        assert!(r.infeasibility.is_none());
        assert!(r.constraint_violation <= 1e-8);
    }
}
