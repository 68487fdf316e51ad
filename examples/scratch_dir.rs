use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::ocp::{EulerTranscription, Layout, LiftProblem, ProblemOptions};
use hybrid_trajopt::sqp::{Solver, SqpSettings};
fn run(it: usize) -> (Vec<f64>, f64) {
    let file = ProblemFile::from_file("/tmp/ha_tol.toml").unwrap();
    let p = LiftProblem::from_file(
        &file,
        &ProblemOptions { intervals: Some(10), ..Default::default() },
    )
    .unwrap();
    let mut nlp = EulerTranscription::new(p, None).unwrap();
    let mut s = SqpSettings::default();
    s.max_iter = it;
    s.qp.clarabel.tol_feas = 1e-8;
    s.qp.clarabel.tol_gap_abs = 1e-8;
    s.qp.clarabel.tol_gap_rel = 1e-8;
    let mut solver = Solver::new(&nlp, s).unwrap();
    let r = solver.solve(&mut nlp).unwrap();
    (r.x, r.stats.last().unwrap().alpha)
}
fn main() {
    let file = ProblemFile::from_file("/tmp/ha_tol.toml").unwrap();
    let p = LiftProblem::from_file(
        &file,
        &ProblemOptions { intervals: Some(10), ..Default::default() },
    )
    .unwrap();
    let l = Layout::new(&p.model, 10);
    let (x0, _) = run(60);
    let (x1, a) = run(61);
    let d: Vec<f64> = x0.iter().zip(&x1).map(|(a0, b)| (b - a0)).collect();
    println!("alpha {a}");
    let mut idx: Vec<usize> = (0..d.len()).collect();
    idx.sort_by(|&i, &j| d[j].abs().partial_cmp(&d[i].abs()).unwrap());
    let names = p.model.joint_names();
    for &i in idx.iter().take(15) {
        let k = i / l.stage_vars;
        let o = i % l.stage_vars;
        let what = if o < l.nv {
            format!("a[{}]", names[o])
        } else if o < l.nv + l.na {
            format!("u[{}]", names[p.model.active_joints()[o - l.nv]])
        } else if o < l.nv + l.na + l.nc {
            format!("lambda[{}]", p.model.constraint_names()[o - l.nv - l.na])
        } else if o < 2 * l.nv + l.na + l.nc {
            format!("q{}[{}]", k + 1, names[o - l.nv - l.na - l.nc])
        } else {
            format!("v{}[{}]", k + 1, names[o - 2 * l.nv - l.na - l.nc])
        };
        println!("stage {k} {what}: step {:.3e} full-d {:.3e} x {:.3e}", d[i], d[i] / a, x1[i]);
    }
}
