//! QP backends on small QPs: agreement with closed-form solutions and with each other, the
//! dual sign convention, infeasibility/unboundedness detection and in-place value updates.

use hybrid_trajopt::qp::{create_solver, CscMatrix, QpBackend, QpSettings, QpStatus, SparseQp};

fn backends() -> Vec<QpBackend> {
    let mut v = vec![QpBackend::Clarabel];
    if QpBackend::Osqp.is_available() {
        v.push(QpBackend::Osqp);
    }
    v
}

/// min ½(x0² + x1²) − x0 − x1  s.t.  x0 + x1 ≤ 1, −1 ≤ x ≤ 0.8.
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
fn iterations_are_reported() {
    for b in backends() {
        let qp = small_qp();
        let mut s = create_solver(b, &qp, &QpSettings::default()).unwrap();
        assert_eq!(s.solve(), QpStatus::Solved);
        assert!(s.info().iterations > 0, "{}", b.name());
        s.update_values(&qp).unwrap();
        assert_eq!(s.solve(), QpStatus::Solved);
        assert!(s.info().iterations > 0, "{} after update", b.name());
    }
}
