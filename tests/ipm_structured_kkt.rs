//! The structured KKT backend of the interior-point method (stage elimination, the exact
//! Hessian in the reduced directions, Riccati inertia test) against an independent dense
//! reference: the KKT matrix with the Hessian of the Lagrangian by central differences of the
//! NLP's first derivatives, solved by LU, its inertia from the eigenvalues of the reduced
//! Hessian on the null space of the Jacobian.

use hybrid_trajopt::io::problem_file::{ProblemFile, VariantKind};
use hybrid_trajopt::ipm::{Inertia, KktBackend, KktDiagonal, KktPoint};
use hybrid_trajopt::nlp::Nlp;
use hybrid_trajopt::ocp::{EulerTranscription, LiftProblem, StructuredKkt};
use hybrid_trajopt::ProblemOptions;
use nalgebra::{DMatrix, DVector};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Objective factor: small, because the exact curvature of the tracking terms far from the
/// targets (weight 1e5 times a residual of decimetres) is strongly indefinite.
const OBJ: f64 = 1e-3;

fn transcription(file: &str, intervals: usize, tree: bool) -> EulerTranscription {
    let f = ProblemFile::from_file(format!("{ROOT}/problems/{file}")).unwrap();
    let options = ProblemOptions {
        intervals: Some(intervals),
        model_dir: Some(format!("{ROOT}/../shared/models/rh5v2").into()),
        variant: tree.then_some(VariantKind::Tree),
        ..ProblemOptions::default()
    };
    EulerTranscription::new(LiftProblem::from_file(&f, &options).unwrap(), None).unwrap()
}

/// Dense Jacobian at `x`.
fn jacobian(nlp: &mut EulerTranscription, x: &[f64]) -> DMatrix<f64> {
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let jp = nlp.jacobian_pattern();
    let mut v = vec![0.0; jp.len()];
    nlp.objective(x).unwrap();
    nlp.jacobian_values(x, &mut v).unwrap();
    let mut j = DMatrix::zeros(m, n);
    for (e, (&r, &c)) in jp.rows.iter().zip(&jp.cols).enumerate() {
        j[(r, c)] += v[e];
    }
    j
}

/// `σ ∇f + Jᵀ λ`.
fn lagrangian_gradient(
    nlp: &mut EulerTranscription,
    x: &[f64],
    sigma: f64,
    lam: &[f64],
) -> DVector<f64> {
    let n = nlp.num_variables();
    let mut g = vec![0.0; n];
    nlp.objective(x).unwrap();
    nlp.gradient(x, &mut g).unwrap();
    let j = jacobian(nlp, x);
    DVector::from_vec(g) * sigma + j.transpose() * DVector::from_column_slice(lam)
}

/// Central-difference Hessian of the Lagrangian (symmetrized).
fn fd_hessian(nlp: &mut EulerTranscription, x: &[f64], sigma: f64, lam: &[f64]) -> DMatrix<f64> {
    let n = x.len();
    let mut h = DMatrix::zeros(n, n);
    let mut xp = x.to_vec();
    for i in 0..n {
        let step = 1e-6 * x[i].abs().max(1.0);
        xp[i] = x[i] + step;
        let gp = lagrangian_gradient(nlp, &xp, sigma, lam);
        xp[i] = x[i] - step;
        let gm = lagrangian_gradient(nlp, &xp, sigma, lam);
        xp[i] = x[i];
        h.set_column(i, &((gp - gm) / (2.0 * step)));
    }
    (&h + h.transpose()) * 0.5
}

/// `σ Jᵣᵀ W Jᵣ` from the NLP's least-squares residuals.
fn gauss_newton(nlp: &mut EulerTranscription, x: &[f64], sigma: f64) -> DMatrix<f64> {
    let n = x.len();
    let ls = nlp.least_squares_pattern().unwrap();
    let mut w = vec![0.0; ls.n_residuals];
    let mut jv = vec![0.0; ls.jacobian.len()];
    nlp.objective(x).unwrap();
    nlp.least_squares_values(x, &mut w, &mut jv).unwrap();
    let mut jr: DMatrix<f64> = DMatrix::zeros(ls.n_residuals, n);
    for (e, (&r, &c)) in ls.jacobian.rows.iter().zip(&ls.jacobian.cols).enumerate() {
        jr[(r, c)] += jv[e];
    }
    jr.transpose() * DMatrix::from_diagonal(&DVector::from_vec(w)) * jr * sigma
}

/// An orthonormal basis of the null space of `a` (full row rank).
fn null_space(a: &DMatrix<f64>) -> DMatrix<f64> {
    let (m, n) = a.shape();
    let qr = a.transpose().qr();
    let mut q = DMatrix::identity(n, n);
    qr.q_tr_mul(&mut q);
    q.transpose().columns(m, n - m).into_owned()
}

/// The regularization metric `D` the backend documents: 1 on q and v, `1/s_u²` on efforts.
fn metric(nlp: &EulerTranscription) -> Vec<f64> {
    let l = nlp.layout().clone();
    let mut scales = vec![1.0; nlp.num_variables()];
    nlp.variable_scales(&mut scales);
    let mut d = vec![0.0; nlp.num_variables()];
    for k in 0..l.n {
        for i in 0..l.nv {
            d[l.q(k + 1) + i] = 1.0;
            d[l.v(k + 1) + i] = 1.0;
        }
        for a in 0..l.na {
            d[l.u(k) + a] = 1.0 / (scales[l.u(k) + a] * scales[l.u(k) + a]);
        }
    }
    d
}

struct Case {
    nlp: EulerTranscription,
    x: Vec<f64>,
    lam: Vec<f64>,
    sigma: Vec<f64>,
    rows: Option<Vec<f64>>,
    delta: f64,
    /// Weight of the curvature beyond the Gauss-Newton model.
    beta: f64,
}

fn case(file: &str, intervals: usize, tree: bool, lam_scale: f64, relaxed: bool) -> Case {
    let nlp = transcription(file, intervals, tree);
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let mut x = vec![0.0; n];
    nlp.initial_point(&mut x);
    for (i, xi) in x.iter_mut().enumerate() {
        *xi += 1e-2 * ((i as f64) * 0.7).sin();
    }
    let lam: Vec<f64> = (0..m).map(|i| lam_scale * ((i as f64) * 0.37).cos()).collect();
    let sigma: Vec<f64> = (0..n).map(|i| 0.5 + 0.4 * ((i as f64) * 1.3).sin()).collect();
    let l = nlp.layout().clone();
    let rows = relaxed.then(|| {
        let mut r = vec![0.0; m];
        for k in 0..l.n {
            for i in 0..l.nv {
                r[l.dyn_row(k) + i] = 1e-2 * (1.5 + ((k * l.nv + i) as f64).sin());
            }
        }
        r
    });
    Case { nlp, x, lam, sigma, rows, delta: 0.3, beta: 1.0 }
}

/// Solves with both and compares; returns whether the reference's inertia is correct.
fn check(c: &mut Case, label: &str) -> bool {
    let (n, m) = (c.nlp.num_variables(), c.nlp.num_constraints());
    let h_exact = fd_hessian(&mut c.nlp, &c.x, OBJ, &c.lam);
    let h_model = gauss_newton(&mut c.nlp, &c.x, OBJ);
    let h = &h_model + (&h_exact - &h_model) * c.beta;
    let j = jacobian(&mut c.nlp, &c.x);
    let d = metric(&c.nlp);
    let mut w = h.clone();
    for i in 0..n {
        w[(i, i)] += c.sigma[i] + c.delta * d[i];
    }
    let rows = c.rows.clone().unwrap_or_else(|| vec![0.0; m]);
    // Reference inertia: W + Jᵀ R⁻¹ J (relaxed rows) on the null space of the other rows.
    let hard: Vec<usize> = (0..m).filter(|&i| rows[i] == 0.0).collect();
    let mut wr = w.clone();
    for i in (0..m).filter(|&i| rows[i] > 0.0) {
        let ji = j.row(i);
        wr += ji.transpose() * ji / rows[i];
    }
    let jh = DMatrix::from_fn(hard.len(), n, |r, cc| j[(hard[r], cc)]);
    let z = null_space(&jh);
    let eig = (z.transpose() * &wr * &z).symmetric_eigen().eigenvalues;
    let ref_ok = eig.min() > 0.0;
    // Ours.
    let mut kkt = StructuredKkt::new(&c.nlp).unwrap();
    let jp = c.nlp.jacobian_pattern();
    let mut jv = vec![0.0; jp.len()];
    c.nlp.objective(&c.x).unwrap();
    c.nlp.jacobian_values(&c.x, &mut jv).unwrap();
    let point = KktPoint { x: &c.x, jacobian: &jv, obj_factor: OBJ, lambda: &c.lam, hessian: true };
    kkt.update(&mut c.nlp, &point).unwrap();
    let inertia = kkt
        .factor(&KktDiagonal {
            sigma: &c.sigma,
            delta_w: c.delta,
            rows: c.rows.as_deref(),
            curvature: c.beta,
        })
        .unwrap();
    assert_eq!(
        inertia == Inertia::Correct,
        ref_ok,
        "{label}: inertia {inertia:?}, reference smallest eigenvalue {:.3e}",
        eig.min()
    );
    if !ref_ok {
        return false;
    }
    let rx: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.91).sin()).collect();
    let rc: Vec<f64> = (0..m).map(|i| 1e-2 * ((i as f64) * 0.53).cos()).collect();
    let mut dx = vec![0.0; n];
    let mut dl = vec![0.0; m];
    kkt.solve(&mut c.nlp, &rx, &rc, &mut dx, &mut dl).unwrap();
    let mut k = DMatrix::zeros(n + m, n + m);
    k.view_mut((0, 0), (n, n)).copy_from(&w);
    k.view_mut((n, 0), (m, n)).copy_from(&j);
    k.view_mut((0, n), (n, m)).copy_from(&j.transpose());
    for i in 0..m {
        k[(n + i, n + i)] = -rows[i];
    }
    let rhs = DVector::from_iterator(n + m, rx.iter().chain(&rc).map(|v| -v));
    let sol = k.lu().solve(&rhs).unwrap();
    let scale_x = sol.rows(0, n).amax().max(1.0);
    let scale_l = sol.rows(n, m).amax().max(1.0);
    let ex = (0..n).map(|i| (dx[i] - sol[i]).abs()).fold(0.0, f64::max) / scale_x;
    let el = (0..m).map(|i| (dl[i] - sol[n + i]).abs()).fold(0.0, f64::max) / scale_l;
    println!("{label}: relative errors dx {ex:.2e}, dlambda {el:.2e} (|dx| {scale_x:.2e}, |dl| {scale_l:.2e})");
    assert!(ex < 1e-5 && el < 1e-5, "{label}: dx error {ex:e}, dlambda error {el:e}");
    true
}

#[test]
fn hybrid_arm_kkt_solves_match_the_dense_reference() {
    for (lam_scale, relaxed) in [(1e-3, false), (1.0, false), (1.0, true)] {
        let mut c = case("hybrid_arm_lift.toml", 4, false, lam_scale, relaxed);
        assert!(check(&mut c, &format!("arm λ {lam_scale} relaxed {relaxed}")));
        c.delta = 0.0;
        check(&mut c, &format!("arm λ {lam_scale} relaxed {relaxed} δ 0"));
    }
    let mut c = case("hybrid_arm_lift.toml", 4, true, 1.0, false);
    assert!(check(&mut c, "arm tree"));
    for beta in [0.0, 0.3] {
        let mut c = case("hybrid_arm_lift.toml", 4, false, 1.0, false);
        c.beta = beta;
        assert!(check(&mut c, &format!("arm β {beta}")));
    }
}

/// Large multipliers make the Hessian indefinite: the Riccati test must agree with the
/// reference's inertia both ways.
#[test]
fn inertia_test_agrees_with_the_reference_on_indefinite_hessians() {
    let mut seen = [false; 2];
    for lam_scale in [10.0, 100.0, 1000.0, 1e4] {
        for delta in [0.0, 1e-2, 1.0, 100.0] {
            let mut c = case("hybrid_arm_lift.toml", 4, false, lam_scale, false);
            c.delta = delta;
            for s in c.sigma.iter_mut() {
                *s *= 1e-3;
            }
            let ok = check(&mut c, &format!("arm λ {lam_scale} δ {delta}"));
            seen[usize::from(ok)] = true;
        }
    }
    assert!(seen[0] && seen[1], "both inertias must occur among the cases: {seen:?}");
}

#[test]
fn rh5_kkt_solves_match_the_dense_reference() {
    let mut c = case("rh5_lift_15kg.toml", 2, false, 1.0, false);
    assert!(check(&mut c, "rh5 full"));
    let mut c = case("rh5_lift_15kg.toml", 2, false, 1.0, true);
    assert!(check(&mut c, "rh5 full relaxed"));
}
