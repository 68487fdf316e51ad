//! The lift OCP end to end: its derivatives against central differences (the shared `numdiff`
//! module, through `nlp::check_derivatives`), and the acceptance properties of a solved plan,
//! each recomputed here from the trajectory with the model's own kinematics rather than read
//! back from the solver's summary: position-level loop closure at every knot, every actuator
//! within its stroke, speed and force limits, the hands at their targets.
//!
//! The Pinocchio evaluation of the same plans is `python_ref/certify.py` (run by `.ci/run`).

use hybrid_trajopt::algorithms::{forward_kinematics, frame_placement, rnea};
use hybrid_trajopt::model::TreeLimitSet;
use hybrid_trajopt::nlp::{check_derivatives, Nlp};
use hybrid_trajopt::ocp::{
    solve_problem, EulerTranscription, LiftProblem, OcpResult, SolveOptions,
};
use hybrid_trajopt::{ProblemFile, ProblemOptions, SolveStatus, VariantKind};
use nalgebra::DVector;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn load(file: &str, options: ProblemOptions) -> LiftProblem {
    let path = format!("{ROOT}/problems/{file}");
    let f = ProblemFile::from_file(&path).unwrap();
    let options = ProblemOptions {
        model_dir: Some(format!("{ROOT}/../shared/models/rh5v2").into()),
        ..options
    };
    LiftProblem::from_file(&f, &options).unwrap()
}

/// splitmix64 in [-1, 1).
fn noise(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Gradient, Jacobian and (exact) Lagrangian Hessian of the transcription at a perturbed start
/// guess with random multipliers, against central differences.
fn check_at_random_point(problem: LiftProblem, exact_hessian: bool, seed: u64) {
    let name = format!("{} {:?}", problem.name(), problem.variant());
    let mut nlp = EulerTranscription::new(problem, None).unwrap();
    nlp.set_exact_hessian(exact_hessian, false);
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let mut x = vec![0.0; n];
    nlp.initial_point(&mut x);
    let (mut lo, mut hi) = (vec![0.0; n], vec![0.0; n]);
    nlp.variable_bounds(&mut lo, &mut hi);
    let mut s = seed;
    for j in 0..n {
        if lo[j] < hi[j] {
            // Small relative perturbations keep the point where the model is defined.
            x[j] += 0.02 * noise(&mut s) * x[j].abs().max(0.1);
        }
    }
    let lambda: Vec<f64> = (0..m).map(|_| noise(&mut s)).collect();
    // The "exact" Hessian is exact in the constraints' curvature and Gauss-Newton in the costs
    // (src/ocp/exact_hessian.rs): check the constraint part alone (objective factor 0).
    let obj_factor = if exact_hessian { 0.0 } else { 0.7 };
    let chk = check_derivatives(&mut nlp, &x, obj_factor, &lambda).unwrap();
    println!("{name}: {chk:?}");
    assert!(chk.gradient < 1e-7, "{name}: gradient error {:e}", chk.gradient);
    assert!(chk.jacobian < 1e-7, "{name}: Jacobian error {:e}", chk.jacobian);
    if exact_hessian {
        let h = chk.hessian.expect("exact Hessian requested");
        assert!(h < 1e-6, "{name}: Hessian error {h:e}");
    }
}

#[test]
fn hybrid_arm_derivatives_match_finite_differences() {
    for variant in [VariantKind::Full, VariantKind::Tree] {
        let o = ProblemOptions { variant: Some(variant), intervals: Some(3), ..Default::default() };
        check_at_random_point(load("hybrid_arm_lift.toml", o.clone()), false, 7);
        check_at_random_point(load("hybrid_arm_lift.toml", o), true, 11);
    }
}

#[test]
fn rh5_derivatives_match_finite_differences() {
    let o = ProblemOptions { intervals: Some(2), ..Default::default() };
    check_at_random_point(load("rh5_lift_15kg.toml", o), false, 3);
}

/// Checks a solved full-model plan from the trajectory alone.
fn check_full_plan(problem: &LiftProblem, r: &OcpResult, tracking_tol: f64) {
    let name = &problem.name();
    assert_eq!(r.summary.status, SolveStatus::Solved, "{name}: {}", r.summary.status);
    let model = &problem.model();
    let traj = &r.trajectory;
    let mut data = model.create_data();
    let b = &problem.bounds();
    // Loop closure at every knot, from forward kinematics.
    let mut phi_max = 0.0f64;
    for q in &traj.q {
        let phi = hybrid_trajopt::algorithms::loop_residual(model, &mut data, q).unwrap();
        phi_max = phi_max.max(phi.amax());
    }
    assert!(phi_max <= 1e-9, "{name}: loop residual {phi_max:e} m");
    // Every actuator within stroke, speed and force (the limits the problem imposes).
    let tol = 1e-6;
    for (a, &j) in model.active_joints().iter().enumerate() {
        let jn = &model.joints()[j].name;
        for (k, (q, v)) in traj.q.iter().zip(&traj.v).enumerate() {
            assert!(
                q[j] >= b.q_lower[j] - tol && q[j] <= b.q_upper[j] + tol,
                "{name}: {jn} stroke at {k}"
            );
            assert!(
                v[j] >= b.v_lower[j] - tol && v[j] <= b.v_upper[j] + tol,
                "{name}: {jn} speed at {k}"
            );
        }
        for (k, u) in traj.u.iter().enumerate() {
            let slack = tol * b.u_upper[a].abs().max(1.0);
            assert!(
                u[a] >= b.u_lower[a] - slack && u[a] <= b.u_upper[a] + slack,
                "{name}: {jn} force {} at {k}",
                u[a]
            );
        }
    }
    // The limits are the limits file's: the elbow actuators' force bound equals the table value.
    if let Some(lim) = &problem.actuator_limits() {
        for (a, &j) in model.active_joints().iter().enumerate() {
            let fj = problem.full_model().joint_index(&model.joints()[j].name).unwrap();
            if let Some(l) = lim.actuator(fj) {
                if l.linear {
                    assert!(
                        (b.u_upper[a] - l.effort).abs() <= 1e-12 * l.effort,
                        "{name}: force bound"
                    );
                }
            }
        }
    }
    // Dynamics: RNEA(q, v, a) = Sᵀu + J_cᵀλ at every interval.
    for k in 0..problem.intervals() {
        let mut r = rnea(model, &mut data, &traj.q[k], &traj.v[k], &traj.a[k]).unwrap().clone();
        for (a, &j) in model.active_joints().iter().enumerate() {
            r[j] -= traj.u[k][a];
        }
        hybrid_trajopt::algorithms::compute_loop_jacobian(model, &mut data, &traj.q[k]).unwrap();
        r -= data.loop_jacobian.tr_mul(&DVector::from_column_slice(&traj.lambda[k]));
        assert!(r.amax() <= 1e-6, "{name}: dynamics residual {:e} at {k}", r.amax());
    }
    // The tracked frames end at their targets.
    forward_kinematics(model, &mut data, &traj.q[problem.intervals()]).unwrap();
    for f in problem.frames() {
        let e = (frame_placement(model, &data, f.frame).translation - f.target).norm();
        assert!(e <= tracking_tol, "{name}: {} ends {:.3} mm from its target", f.name, e * 1e3);
    }
}

#[test]
fn hybrid_arm_lift_full_solves_within_the_actuator_limits() {
    let problem = load("hybrid_arm_lift.toml", ProblemOptions::default());
    let r = solve_problem(problem.clone(), SolveOptions::default()).unwrap();
    check_full_plan(&problem, &r, 1e-3);
    // The structured QP backend and plain Clarabel reach the same optimum.
    let sparse = SolveOptions { structured_qp: false, ..Default::default() };
    let r2 = solve_problem(problem.clone(), sparse).unwrap();
    assert_eq!(r2.summary.status, SolveStatus::Solved);
    let (f1, f2) = (r.summary.objective, r2.summary.objective);
    assert!((f1 - f2).abs() <= 1e-6 * f2.abs(), "objectives {f1} (structured) vs {f2} (Clarabel)");
}

/// The tree abstraction replaces closed loops only: a serial motor keeps its own effort limit
/// (problems/hybrid_arm_limits.toml: shoulder pitch 40, roll 30, yaw 15 N m), not the tree default
/// of 400 N m, in every limit set.
#[test]
fn tree_abstraction_keeps_the_serial_motors_effort_limits() {
    for set in [TreeLimitSet::Lower, TreeLimitSet::Middle, TreeLimitSet::Upper] {
        let o = ProblemOptions {
            variant: Some(VariantKind::Tree),
            tree_limits: Some(set),
            ..Default::default()
        };
        let tree = load("hybrid_arm_lift.toml", o);
        for (joint, effort) in
            [("shoulder_pitch", 40.0), ("shoulder_roll", 30.0), ("shoulder_yaw", 15.0)]
        {
            let j = tree.model().joint_index(joint).unwrap();
            let a = tree.model().active_joints().iter().position(|&x| x == j).unwrap();
            assert_eq!(
                (tree.bounds().u_lower[a], tree.bounds().u_upper[a]),
                (-effort, effort),
                "{set:?}: {joint}"
            );
        }
    }
}

/// The paper's result on the 15 kg lift: the full model with actuator limits plans a lift that
/// uses the elbow actuators up to their force limit; the tree abstraction with the upper limit
/// set plans one that needs more force than the actuators have.
#[test]
fn rh5_lift_full_is_executable_and_tree_upper_overestimates() {
    let problem = load("rh5_lift_15kg.toml", ProblemOptions::default());
    let r = solve_problem(problem.clone(), SolveOptions::default()).unwrap();
    check_full_plan(&problem, &r, 1e-3);
    let o = ProblemOptions {
        variant: Some(VariantKind::Tree),
        tree_limits: Some(TreeLimitSet::Upper),
        ..Default::default()
    };
    let tree = load("rh5_lift_15kg.toml", o);
    let rt = solve_problem(tree.clone(), SolveOptions::default()).unwrap();
    assert_eq!(rt.summary.status, SolveStatus::Solved);
    let row = hybrid_trajopt::ocp::compare::evaluate(&tree, &rt).unwrap();
    println!("tree-upper mapped: {row:?}");
    assert!(
        row.max_force_ratio > 1.0,
        "tree-upper plan needs {} of the force limit",
        row.max_force_ratio
    );
}

/// The SQP's globalization does not depend on the horizon length: the full 15 kg lift takes
/// (nearly) as many SQP iterations with 240 intervals as with 30, and both optima are certified
/// plans. (With an l1 cap on the trial points' violation, as IPOPT's `θ_max`, the first steps at
/// N = 240 were cut to α = 0.125 and it took 9 iterations against 7 at N = 30.)
#[test]
fn rh5_lift_iterations_do_not_grow_with_the_horizon() {
    let solve = |n: usize| {
        let o = ProblemOptions { intervals: Some(n), ..Default::default() };
        let problem = load("rh5_lift_15kg.toml", o);
        let r = solve_problem(problem.clone(), SolveOptions::default()).unwrap();
        check_full_plan(&problem, &r, 1e-3);
        r.summary.iterations
    };
    let (coarse, fine) = (solve(30), solve(240));
    assert!(fine <= coarse + 1, "{fine} SQP iterations at N = 240, {coarse} at N = 30");
}
