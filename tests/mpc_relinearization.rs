//! The real-time iteration with kept derivatives (`[mpc] relinearize`, see
//! `hybrid_trajopt::ocp::relinearization`): after a shift, the kept linearization of the shifted
//! knots and the kept elimination must be those of the knots they moved to. On a stationary
//! horizon (every knot at the same rest state) the shifted linearization equals a fresh one, so
//! the relinearized step must equal the full step to round-off; a bookkeeping error (a knot
//! paired with another knot's blocks, a stale first or last knot) shows up as a different step
//! on a horizon that is not stationary in its first and last knots, which this test also builds.

use hybrid_trajopt::io::problem_file::{ProblemFile, ProblemOptions};
use hybrid_trajopt::mpc::{MpcSettings, RtiQp};
use hybrid_trajopt::ocp::static_efforts;
use hybrid_trajopt::ocp::{EulerTranscription, Layout, LiftProblem, Relinearization};

fn load(file: &str) -> LiftProblem {
    let root = env!("CARGO_MANIFEST_DIR");
    let file = ProblemFile::from_file(format!("{root}/problems/{file}")).unwrap();
    let model_dir = Some(format!("{root}/../shared/models/rh5v2").into());
    LiftProblem::from_file(&file, &ProblemOptions { model_dir, ..ProblemOptions::default() })
        .unwrap()
}

/// The largest |a − b| relative to the largest |a|.
fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

#[test]
fn shifted_linearization_of_a_stationary_horizon_gives_the_full_step() {
    let n = 6;
    let problem = load("hybrid_arm_lift.toml").with_intervals(n).unwrap();
    let (u, lambda) = static_efforts(&problem).unwrap();
    let l = Layout::new(problem.model(), n);
    assert!(l.nc > 0, "the hybrid arm has loop rows");
    // Every knot at the start configuration at rest, holding it statically.
    let mut x = vec![0.0; l.num_variables()];
    for k in 0..n {
        x[l.u(k)..l.u(k) + l.na].copy_from_slice(u.as_slice());
        x[l.lambda(k)..l.lambda(k) + l.nc].copy_from_slice(lambda.as_slice());
        x[l.q(k + 1)..l.q(k + 1) + l.nv].copy_from_slice(problem.q0().as_slice());
    }
    let settings = MpcSettings::default();
    let mut nlp = EulerTranscription::new(problem, Some(x.clone())).unwrap();
    let mut rti = RtiQp::new(&mut nlp, &settings).unwrap();
    let mut full = vec![0.0; x.len()];
    rti.solve(&mut nlp, &x, &mut full, &Relinearization::all(n)).unwrap();
    assert!(full.iter().any(|d| d.abs() > 1e-3), "the step toward the targets is not trivial");

    // Shift (the stationary iterate is its own shift) and relinearize the first and last knots
    // only: the same QP, hence the same step.
    nlp.shift_knots();
    rti.shift();
    let mut kept = vec![0.0; x.len()];
    rti.solve(&mut nlp, &x, &mut kept, &Relinearization::shifted(n, 1, 0)).unwrap();
    let d = relative_difference(&full, &kept);
    assert!(d < 1e-8, "relinearized step differs from the full one by {d:e} (relative)");

    // Again with the kept linearization shifted twice and one inner knot in turn.
    nlp.shift_knots();
    rti.shift();
    rti.solve(&mut nlp, &x, &mut kept, &Relinearization::shifted(n, 2, 1)).unwrap();
    let d = relative_difference(&full, &kept);
    assert!(d < 1e-8, "second shift: the steps differ by {d:e} (relative)");

    // Without the shift of the kept linearization, the kept knots are those of another time:
    // move the iterate away from rest past the first knot, and the kept (unshifted) blocks no
    // longer match, while a full relinearization of the moved iterate still differs from both.
    let mut moved = x.clone();
    for k in 1..n {
        for i in 0..l.nv {
            moved[l.q(k + 1) + i] += 0.02 * k as f64 * (1.0 + i as f64).sin();
        }
    }
    let mut fresh = vec![0.0; x.len()];
    rti.solve(&mut nlp, &moved, &mut fresh, &Relinearization::all(n)).unwrap();
    nlp.shift_knots();
    rti.shift();
    let mut stale = vec![0.0; x.len()];
    rti.solve(&mut nlp, &moved, &mut stale, &Relinearization::shifted(n, 3, 0)).unwrap();
    let d = relative_difference(&fresh, &stale);
    assert!(d > 1e-6, "kept blocks of other knots gave the same step ({d:e})");
}
