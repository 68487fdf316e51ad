use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::nlp::Nlp;
use hybrid_trajopt::ocp::{EulerTranscription, LiftProblem, ProblemOptions};
use hybrid_trajopt::sqp::{Solver, SqpSettings};
fn main() {
    let path = std::env::args().nth(1).unwrap_or("problems/hybrid_arm_lift.toml".into());
    let n: Option<usize> = std::env::args().nth(2).map(|s| s.parse().unwrap());
    let file = ProblemFile::from_file(&path).unwrap();
    let t = std::time::Instant::now();
    let p = LiftProblem::from_file(&file, &ProblemOptions { intervals: n, ..Default::default() })
        .unwrap();
    println!(
        "problem built in {:?}: nv {} na {} nc {}",
        t.elapsed(),
        p.model.nv(),
        p.model.active_joints().len(),
        p.model.n_loop_rows()
    );
    let mut nlp = EulerTranscription::new(p, None).unwrap();
    println!("vars {} cons {}", nlp.num_variables(), nlp.num_constraints());
    if std::env::var("CHECK").is_ok() {
        let mut x = vec![0.0; nlp.num_variables()];
        nlp.initial_point(&mut x);
        for (i, xi) in x.iter_mut().enumerate() {
            *xi += 1e-2 * ((i as f64 * 0.37).sin());
        }
        let lam: Vec<f64> = (0..nlp.num_constraints()).map(|i| (i as f64 * 0.11).cos()).collect();
        let c = hybrid_trajopt::nlp::check_derivatives(&mut nlp, &x, 0.0, &lam).unwrap();
        println!("{:?}", c);
        return;
    }
    let mut s = SqpSettings::default();
    s.print_level = 1;
    s.max_iter = 200;
    let mut solver = Solver::new(&nlp, s).unwrap();
    let r = solver.solve(&mut nlp).unwrap();
    println!(
        "status {:?} obj {} iters {} time {:?}",
        r.status, r.objective, r.iterations, r.timing
    );
}
