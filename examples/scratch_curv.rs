use hybrid_trajopt::algorithms::*;
use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::ocp::{EulerTranscription, Layout, LiftProblem, ProblemOptions};
use hybrid_trajopt::sqp::{Solver, SqpSettings};
fn main() {
    let file = ProblemFile::from_file("/tmp/ha_tol.toml").unwrap();
    let p = LiftProblem::from_file(
        &file,
        &ProblemOptions { intervals: Some(20), ..Default::default() },
    )
    .unwrap();
    let model = p.model.clone();
    let mut nlp = EulerTranscription::new(p, None).unwrap();
    let mut s = SqpSettings::default();
    s.max_iter = 30;
    s.qp.clarabel.tol_feas = 1e-8;
    s.qp.clarabel.tol_gap_abs = 1e-8;
    s.qp.clarabel.tol_gap_rel = 1e-8;
    let mut solver = Solver::new(&nlp, s).unwrap();
    let r = solver.solve(&mut nlp).unwrap();
    let l = Layout::new(&model, 20);
    let mut data = model.create_data();
    println!("status {:?} obj {}", r.status, r.objective);
    let (mut mu_max, mut nu_max, mut h_max, mut lam_max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 0..20 {
        let nu = &r.lambda[l.dyn_row(k)..l.dyn_row(k) + l.nv];
        let mu = &r.lambda[l.dyn_row(k) + 3 * l.nv..l.dyn_row(k) + 3 * l.nv + l.nc];
        let q = &r.x[l.q(k + 1)..l.q(k + 1) + l.nv];
        let lam = &r.x[l.lambda(k)..l.lambda(k) + l.nc];
        compute_loop_jacobian_transpose_derivative(&model, &mut data, q, mu).unwrap();
        mu_max = mu_max.max(mu.iter().fold(0.0f64, |a, b| a.max(b.abs())));
        nu_max = nu_max.max(nu.iter().fold(0.0f64, |a, b| a.max(b.abs())));
        lam_max = lam_max.max(lam.iter().fold(0.0f64, |a, b| a.max(b.abs())));
        h_max = h_max.max(data.djtl_dq.amax());
    }
    println!("max|mu| {mu_max:.3e} max|nu| {nu_max:.3e} max|lambda| {lam_max:.3e} max|mu^T d2phi| {h_max:.3e}");
    let d: Vec<f64> = r.x.iter().zip(&r.stats).map(|_| 0.0).collect();
    let _ = d;
}
