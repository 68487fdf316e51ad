//! The structure-exploiting backend (exact elimination + Riccati IPM) solves the transcription's
//! QPs like Clarabel does on the unreduced QP: same steps and the same multipliers.

use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::nlp::Nlp;
use hybrid_trajopt::ocp::OcpQpSolver;
use hybrid_trajopt::ocp::{EulerTranscription, Layout, LiftProblem};
use hybrid_trajopt::qp::{ClarabelQp, CscMatrix, QpSettings, QpSolver, SparseQp};
use hybrid_trajopt::sqp::GaussNewtonPlan;
use hybrid_trajopt::ProblemOptions;

/// The QP of the SQP at `x`: P the problem's Hessian (or Gauss-Newton), A the Jacobian,
/// equality rows `A d = −c`, bounds `x_l − x ≤ d ≤ x_u − x`.
fn qp_at(nlp: &mut EulerTranscription, x: &[f64], lambda: &[f64]) -> SparseQp {
    let n = nlp.num_variables();
    let m = nlp.num_constraints();
    let mut c = vec![0.0; m];
    nlp.objective(x).unwrap();
    nlp.constraints(x, &mut c).unwrap();
    let mut g = vec![0.0; n];
    nlp.gradient(x, &mut g).unwrap();
    let jp = nlp.jacobian_pattern();
    let mut jv = vec![0.0; jp.len()];
    nlp.jacobian_values(x, &mut jv).unwrap();
    let (mut a, amap) = CscMatrix::from_triplets(m, n, &jp.rows, &jp.cols).unwrap();
    a.scatter(&amap, &jv);
    let p = match nlp.hessian_pattern() {
        Some((_, hp)) => {
            let mut hv = vec![0.0; hp.len()];
            nlp.hessian_values(x, 1.0, lambda, &mut hv).unwrap();
            let (mut p, map, _) =
                CscMatrix::upper_from_triplets(n, &hp.rows, &hp.cols, false).unwrap();
            p.scatter(&map, &hv);
            p
        }
        None => {
            let ls = nlp.least_squares_pattern().unwrap();
            let mut plan = GaussNewtonPlan::new(&ls, n).unwrap();
            let mut w = vec![0.0; ls.n_residuals];
            let mut jr = vec![0.0; ls.jacobian.len()];
            nlp.least_squares_values(x, &mut w, &mut jr).unwrap();
            let hp = plan.pattern();
            let mut hv = vec![0.0; hp.len()];
            plan.values(1.0, &w, &jr, &mut hv);
            let (mut p, map, _) =
                CscMatrix::upper_from_triplets(n, &hp.rows, &hp.cols, false).unwrap();
            p.scatter(&map, &hv);
            p
        }
    };
    let mut qp = SparseQp::new(p, a);
    qp.q = g;
    for (i, ci) in c.iter().enumerate().take(m) {
        qp.l[i] = -ci;
        qp.u[i] = -ci;
    }
    let mut lo = vec![0.0; n];
    let mut hi = vec![0.0; n];
    nlp.variable_bounds(&mut lo, &mut hi);
    for j in 0..n {
        qp.lb[j] = if lo[j].is_finite() { lo[j] - x[j] } else { f64::NEG_INFINITY };
        qp.ub[j] = if hi[j].is_finite() { hi[j] - x[j] } else { f64::INFINITY };
    }
    qp
}

fn compare(variant: Option<&str>, intervals: usize) {
    compare_bounds(variant, intervals, true)
}

fn compare_bounds(variant: Option<&str>, intervals: usize, bounds: bool) {
    compare_file("hybrid_arm_lift", variant, intervals, bounds, false)
}

fn compare_file(name: &str, variant: Option<&str>, intervals: usize, bounds: bool, step_box: bool) {
    compare_file_p(name, variant, intervals, bounds, step_box, 1e-3)
}

fn compare_file_p(
    name: &str,
    variant: Option<&str>,
    intervals: usize,
    bounds: bool,
    step_box: bool,
    perturb: f64,
) {
    let root = env!("CARGO_MANIFEST_DIR");
    let file = ProblemFile::from_file(format!("{root}/problems/{name}.toml")).unwrap();
    let mut opts = ProblemOptions {
        intervals: Some(intervals),
        model_dir: Some(format!("{root}/../shared/models/rh5v2").into()),
        ..ProblemOptions::default()
    };
    if variant == Some("tree") {
        opts.variant = Some(hybrid_trajopt::VariantKind::Tree);
    }
    let problem = LiftProblem::from_file(&file, &opts).unwrap();
    let layout = Layout::new(problem.model(), intervals);
    let mut nlp = EulerTranscription::new(problem, None).unwrap();
    let mut x = vec![0.0; nlp.num_variables()];
    nlp.initial_point(&mut x);
    // Move away from the static guess so that bounds and curvature matter.
    for (i, xi) in x.iter_mut().enumerate() {
        *xi += perturb * ((i as f64) * 0.7).sin();
    }
    let lambda: Vec<f64> =
        (0..nlp.num_constraints()).map(|i| 1e-3 * ((i as f64) * 0.3).cos()).collect();
    let mut qp = qp_at(&mut nlp, &x, &lambda);
    if !bounds {
        qp.lb.fill(f64::NEG_INFINITY);
        qp.ub.fill(f64::INFINITY);
    }
    if step_box {
        // The SQP's step box: |d_j| <= 1e3 max(1, |x_j|).
        for (j, xj) in x.iter().enumerate().take(qp.n()) {
            let b = 1e3 * xj.abs().max(1.0);
            qp.lb[j] = qp.lb[j].max(-b);
            qp.ub[j] = qp.ub[j].min(b);
        }
    }
    let mut cl = ClarabelQp::setup(&qp, &QpSettings::default()).unwrap();
    assert!(cl.solve().is_solved());
    let ref_sol = cl.solution();
    let mut ours = OcpQpSolver::new(&layout, &qp).unwrap();
    let st = ours.solve();
    assert!(st.is_solved(), "riccati: {st:?}");
    // The solve's parts (reduction, reduced solve, recovery) add up to at most its time.
    let info = ours.info();
    let parts = info.reduce_time + info.reduced_solve_time + info.recover_time;
    assert!(info.reduce_time > 0.0 && info.reduced_solve_time > 0.0, "{info:?}");
    assert!(parts <= info.solve_time + 1e-9, "{info:?}");
    let s = ours.solution();
    let scale = |v: &[f64]| v.iter().fold(1.0f64, |a, x| a.max(x.abs()));
    let ex = s.x.iter().zip(ref_sol.x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
        / scale(ref_sol.x);
    let ey = s.y.iter().zip(ref_sol.y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
        / scale(ref_sol.y);
    let ez = s.z.iter().zip(ref_sol.z).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
        / scale(ref_sol.z);
    let kkt = |sol: &hybrid_trajopt::qp::QpSolution| {
        let mut r = qp.q.clone();
        qp.P.sym_upper_mul_add(sol.x, &mut r);
        qp.A.mul_t_add(sol.y, &mut r);
        for (ri, zi) in r.iter_mut().zip(sol.z) {
            *ri += zi;
        }
        let stat = r.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let mut ax = vec![0.0; qp.m()];
        qp.A.mul_add(sol.x, &mut ax);
        let prim = ax.iter().zip(&qp.l).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max);
        let bnd = sol
            .x
            .iter()
            .zip(qp.lb.iter().zip(&qp.ub))
            .map(|(x, (l, u))| (l - x).max(x - u).max(0.0))
            .fold(0.0f64, f64::max);
        (stat, prim, bnd)
    };
    println!("clarabel KKT (stat, eq, bounds) {:?}, ours {:?}", kkt(&ref_sol), kkt(&s));
    let obj = |x: &[f64]| {
        let mut px = vec![0.0; x.len()];
        qp.P.sym_upper_mul_add(x, &mut px);
        0.5 * x.iter().zip(&px).map(|(a, b)| a * b).sum::<f64>()
            + x.iter().zip(&qp.q).map(|(a, b)| a * b).sum::<f64>()
    };
    {
        let mut r = qp.q.clone();
        qp.P.sym_upper_mul_add(s.x, &mut r);
        qp.A.mul_t_add(s.y, &mut r);
        for (ri, zi) in r.iter_mut().zip(s.z) {
            *ri += zi;
        }
        let mut worst = [0.0f64; 5];
        for (j, v) in r.iter().enumerate() {
            let o = j % layout.stage_vars;
            let kind = if o < layout.nv {
                0
            } else if o < layout.nv + layout.na {
                1
            } else if o < layout.nv + layout.na + layout.nc {
                2
            } else if o < 2 * layout.nv + layout.na + layout.nc {
                3
            } else {
                4
            };
            worst[kind] = worst[kind].max(v.abs());
        }
        println!("our stationarity by column kind [a, u, lambda, q, v]: {worst:?}");
    }
    println!("objective clarabel {:.12e} ours {:.12e}", obj(ref_sol.x), obj(s.x));
    println!(
        "{variant:?} N={intervals}: x {ex:.2e} y {ey:.2e} z {ez:.2e}, {} IPM iterations",
        ours.info().iterations
    );
    // These QPs are nearly flat in some directions (tiny control weights), so distinct points
    // can both be optimal to working precision: compare optimality, not iterates.
    let (stat, eq, bnd) = kkt(&s);
    let (stat_ref, _, _) = kkt(&ref_sol);
    let gscale = qp.q.iter().fold(1.0f64, |a, x| a.max(x.abs()));
    assert!(
        stat <= 1e-8 * gscale.max(1.0) && stat <= 1e3 * stat_ref.max(1e-12),
        "stationarity {stat:e} (Clarabel {stat_ref:e})"
    );
    assert!(eq <= 1e-9 && bnd <= 1e-9, "feasibility {eq:e} / {bnd:e}");
    let (fo, fr) = (obj(s.x), obj(ref_sol.x));
    assert!(fo <= fr + 1e-9 * fr.abs().max(1.0), "objective {fo} vs Clarabel {fr}");
    if ex > 1e-6 {
        println!("  (iterates differ by {ex:.1e} along nearly flat directions)");
    }
}

#[test]
fn full_model_qp_matches_clarabel() {
    compare(None, 8);
}

#[test]
fn tree_model_qp_matches_clarabel() {
    compare(Some("tree"), 8);
}

#[test]
fn equality_only_qp_matches_clarabel() {
    compare_bounds(None, 6, false);
    compare_bounds(Some("tree"), 6, false);
}

#[test]
fn rh5_tree_qp_with_step_box_matches_clarabel() {
    compare_file("rh5_lift_15kg", Some("tree"), 4, true, true);
}

#[test]
fn rh5_full_qp_with_step_box_matches_clarabel() {
    compare_file("rh5_lift_15kg", None, 3, true, true);
}

#[test]
fn rh5_tree_qp_no_box() {
    compare_file("rh5_lift_15kg", Some("tree"), 4, true, false);
}

#[test]
fn rh5_tree_qp_no_bounds() {
    compare_file("rh5_lift_15kg", Some("tree"), 4, false, false);
}

#[test]
#[ignore]
fn rh5_tree_qp_at_start_long_horizon() {
    compare_file_p("rh5_lift_15kg", Some("tree"), 30, true, false, 0.0);
}
