//! QP backends on small QPs: KKT conditions of each backend's solution (with the documented dual
//! sign convention), agreement between backends, infeasibility and unboundedness detection, and
//! in-place value updates matching a fresh setup.

#![allow(clippy::needless_range_loop)]

use hybrid_trajopt::qp::{
    create_solver, CscMatrix, QpBackend, QpSettings, QpSolver, QpStatus, SparseQp,
};

fn backends() -> Vec<QpBackend> {
    let mut v = vec![QpBackend::Clarabel];
    if QpBackend::Osqp.is_available() {
        v.push(QpBackend::Osqp);
    }
    v
}

/// xorshift64*, seeded.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self) -> f64 {
        2.0 * self.next() - 1.0
    }
}

/// A random strictly convex QP with equalities, two-sided and one-sided rows, and bounds, all
/// feasible at a known point `x_feas`.
fn random_qp(rng: &mut Rng, n: usize, m: usize) -> SparseQp {
    // P = L Lᵀ + I with L sparse lower triangular.
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            if i == j || rng.next() < 0.3 {
                l[i * n + j] = rng.sym();
            }
        }
    }
    let (mut rows, mut cols, mut vals) = (vec![], vec![], vec![]);
    for i in 0..n {
        for j in i..n {
            let v: f64 = (0..n).map(|k| l[i * n + k] * l[j * n + k]).sum::<f64>()
                + if i == j { 1.0 } else { 0.0 };
            if v != 0.0 {
                rows.push(i);
                cols.push(j);
                vals.push(v);
            }
        }
    }
    let (mut p, pm, _) = CscMatrix::upper_from_triplets(n, &rows, &cols, true).unwrap();
    p.scatter(&pm, &vals);
    let (mut ar, mut ac, mut av) = (vec![], vec![], vec![]);
    for i in 0..m {
        for j in 0..n {
            if rng.next() < 0.5 || j == i % n {
                ar.push(i);
                ac.push(j);
                av.push(rng.sym());
            }
        }
    }
    let (mut a, am) = CscMatrix::from_triplets(m, n, &ar, &ac).unwrap();
    a.scatter(&am, &av);
    let x_feas: Vec<f64> = (0..n).map(|_| 0.5 * rng.sym()).collect();
    let mut ax = vec![0.0; m];
    a.mul_add(&x_feas, &mut ax);
    let mut qp = SparseQp::new(p, a);
    qp.q = (0..n).map(|_| 3.0 * rng.sym()).collect();
    for i in 0..m {
        match i % 4 {
            0 => {
                qp.l[i] = ax[i];
                qp.u[i] = ax[i];
            }
            1 => {
                qp.l[i] = ax[i] - 0.2;
                qp.u[i] = ax[i] + 0.1;
            }
            2 => qp.u[i] = ax[i] + 0.05,
            _ => qp.l[i] = ax[i] - 0.05,
        }
    }
    for j in 0..n {
        if j % 2 == 0 {
            qp.lb[j] = -1.0;
            qp.ub[j] = 1.0;
        } else if j % 3 == 0 {
            qp.lb[j] = x_feas[j] - 0.1;
        }
    }
    qp
}

/// Max violation of the KKT conditions (stationarity, feasibility, sign/complementarity).
fn kkt_error(qp: &SparseQp, x: &[f64], y: &[f64], z: &[f64]) -> f64 {
    let n = qp.n();
    let mut r = qp.q.clone();
    qp.P.sym_upper_mul_add(x, &mut r);
    qp.A.mul_t_add(y, &mut r);
    for j in 0..n {
        r[j] += z[j];
    }
    let mut err = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut ax = vec![0.0; qp.m()];
    qp.A.mul_add(x, &mut ax);
    let mut side = |v: f64, lo: f64, hi: f64, mult: f64| {
        err = err.max(lo - v).max(v - hi);
        // y > 0 only at the upper bound, y < 0 only at the lower bound.
        if mult > 0.0 {
            err = err.max(mult.min(1.0) * (hi - v).min(1.0));
        } else if mult < 0.0 {
            err = err.max((-mult).min(1.0) * (v - lo).min(1.0));
        }
    };
    for i in 0..qp.m() {
        side(ax[i], qp.l[i], qp.u[i], y[i]);
    }
    for j in 0..n {
        side(x[j], qp.lb[j], qp.ub[j], z[j]);
    }
    err
}

fn solve(b: QpBackend, qp: &SparseQp) -> (QpStatus, Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut s = create_solver(b, qp, &QpSettings::default()).unwrap();
    let st = s.solve();
    let sol = s.solution();
    (st, sol.x.to_vec(), sol.y.to_vec(), sol.z.to_vec())
}

#[test]
fn random_qps_satisfy_kkt_and_backends_agree() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    for case in 0..20 {
        let n = 3 + case % 6;
        let m = 2 + case % 5;
        let qp = random_qp(&mut rng, n, m);
        let mut xs = Vec::new();
        for b in backends() {
            let (st, x, y, z) = solve(b, &qp);
            assert!(st.is_solved(), "case {case} {}: {st:?}", b.name());
            let e = kkt_error(&qp, &x, &y, &z);
            assert!(e < 1e-6, "case {case} {}: KKT error {e}", b.name());
            xs.push(x);
        }
        for x in &xs[1..] {
            let d = x.iter().zip(&xs[0]).fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
            assert!(d < 1e-5, "case {case}: backends differ by {d}");
        }
    }
}

/// min ½(x0² + x1²) − x0 − x1  s.t.  x0 + x1 ≤ 1, −1 ≤ x ≤ 0.8: x = (0.5, 0.5), y = 0.5.
fn small_qp() -> SparseQp {
    let (mut p, pm, _) = CscMatrix::upper_from_triplets(2, &[0, 1], &[0, 1], true).unwrap();
    p.scatter(&pm, &[1.0, 1.0]);
    let (mut a, am) = CscMatrix::from_triplets(1, 2, &[0, 0], &[0, 1]).unwrap();
    a.scatter(&am, &[1.0, 1.0]);
    let mut qp = SparseQp::new(p, a);
    qp.q = vec![-1.0, -1.0];
    qp.u = vec![1.0];
    qp.lb = vec![-1.0, -1.0];
    qp.ub = vec![0.8, 0.8];
    qp
}

#[test]
fn closed_form_solution_and_dual_signs() {
    for b in backends() {
        let (st, x, y, z) = solve(b, &small_qp());
        assert_eq!(st, QpStatus::Solved, "{}", b.name());
        assert!((x[0] - 0.5).abs() < 1e-6 && (x[1] - 0.5).abs() < 1e-6, "{}: {x:?}", b.name());
        // Upper side active: y > 0 (x + q + y·1 = 0 gives y = 0.5).
        assert!((y[0] - 0.5).abs() < 1e-6, "{}: y = {y:?}", b.name());
        assert!(z.iter().all(|v| v.abs() < 1e-6), "{}: z = {z:?}", b.name());
        // Now make the lower variable bound active: min ½x0² + 2 x0 on x0 >= -1 gives z0 = -1.
        let mut qp = small_qp();
        qp.q = vec![2.0, -1.0];
        let (_, x, _, z) = solve(b, &qp);
        assert!((x[0] + 1.0).abs() < 1e-6, "{}: {x:?}", b.name());
        assert!((z[0] + 1.0).abs() < 1e-5, "{}: z = {z:?}", b.name());
    }
}

#[test]
fn infeasible_and_unbounded_qps_are_detected() {
    for b in backends() {
        let mut qp = small_qp();
        qp.l = vec![3.0];
        qp.u = vec![4.0]; // x0 + x1 >= 3 but x <= 0.8
        let (st, ..) = solve(b, &qp);
        assert_eq!(st, QpStatus::PrimalInfeasible, "{}", b.name());
        // P = 0, q = (-1, 0), x0 unbounded above (no bound, row x0 + x1 <= inf).
        let (p, _, _) = CscMatrix::upper_from_triplets(2, &[], &[], true).unwrap();
        let mut qp = SparseQp::new(p, small_qp().A);
        qp.q = vec![-1.0, 0.0];
        qp.lb = vec![0.0, 0.0];
        qp.ub = vec![f64::INFINITY, 1.0];
        let (st, ..) = solve(b, &qp);
        assert_eq!(st, QpStatus::DualInfeasible, "{}", b.name());
    }
}

#[test]
fn value_updates_match_a_fresh_setup() {
    let mut rng = Rng(42);
    for b in backends() {
        let qp0 = random_qp(&mut rng, 6, 4);
        let mut solver = create_solver(b, &qp0, &QpSettings::default()).unwrap();
        assert!(solver.solve().is_solved());
        // Same pattern, new values (and new finite bounds of the same kinds).
        let mut qp1 = qp0.clone();
        for v in qp1.P.nzval.iter_mut() {
            *v *= 1.5;
        }
        for v in qp1.A.nzval.iter_mut() {
            *v = -*v + 0.1;
        }
        for (i, v) in qp1.q.iter_mut().enumerate() {
            *v += i as f64 * 0.3;
        }
        let mut ax = vec![0.0; qp1.m()];
        qp1.A.mul_add(&vec![0.1; qp1.n()], &mut ax);
        for i in 0..qp1.m() {
            let w = qp1.u[i] - qp1.l[i];
            if qp1.l[i].is_finite() {
                qp1.l[i] = ax[i] - if w.is_finite() { w * 0.5 } else { 0.1 };
            }
            if qp1.u[i].is_finite() {
                qp1.u[i] = if qp0.l[i] == qp0.u[i] { qp1.l[i] } else { ax[i] + 0.2 };
            }
        }
        solver.update_values(&qp1).unwrap();
        assert!(solver.solve().is_solved(), "{}", b.name());
        let (st, x, ..) = solve(b, &qp1);
        assert!(st.is_solved());
        let d = x.iter().zip(solver.solution().x).fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
        assert!(d < 1e-6, "{}: updated vs fresh differ by {d}", b.name());
        // A changed pattern is rejected.
        let mut qp2 = qp1.clone();
        qp2.A = CscMatrix::empty(qp1.m(), qp1.n());
        assert!(solver.update_values(&qp2).is_err());
        // A changed bound structure is rejected.
        let mut qp3 = qp1.clone();
        qp3.lb[1] = f64::NEG_INFINITY;
        qp3.ub[1] = f64::INFINITY;
        qp3.lb[0] = f64::NEG_INFINITY;
        assert!(solver.update_values(&qp3).is_err());
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let mut qp = small_qp();
    qp.q = vec![1.0];
    assert!(create_solver(QpBackend::Clarabel, &qp, &QpSettings::default()).is_err());
    let mut qp = small_qp();
    qp.lb[0] = 2.0; // lb > ub
    assert!(create_solver(QpBackend::Clarabel, &qp, &QpSettings::default()).is_err());
    let mut qp = small_qp();
    qp.P.rowval[0] = 1; // entry below the diagonal
    assert!(create_solver(QpBackend::Clarabel, &qp, &QpSettings::default()).is_err());
    if !QpBackend::Osqp.is_available() {
        assert!(create_solver(QpBackend::Osqp, &small_qp(), &QpSettings::default()).is_err());
    }
}

#[test]
fn iterations_are_reported() {
    for b in backends() {
        let qp = small_qp();
        let mut s = create_solver(b, &qp, &QpSettings::default()).unwrap();
        assert_eq!(s.solve(), QpStatus::Solved);
        assert!(s.info().iterations > 0, "{}", b.name());
        assert_eq!(s.name(), b.name());
    }
}

#[allow(dead_code)]
fn assert_object_safe(_: &dyn QpSolver) {}
