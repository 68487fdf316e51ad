//! The infeasibility verdict of a lift solve (`summary.json`: `solver.infeasibility`): the
//! joints whose dynamics the returned iterate cannot meet and the limits it is at, by name.
//!
//! Checked on the hybrid arm with 80 kg at the hand, which its actuators cannot hold at the start
//! (`torso_act_right` needs 7.35x its force limit there): the verdict at the start held still with
//! the efforts clipped to their limits, against the summary's own evaluation of the dynamics
//! (RNEA on the trajectory) and against the inverse statics at the start; and the verdict a real
//! solve that does not converge writes into its summary.

use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::nlp::Nlp;
use hybrid_trajopt::ocp::{default_guess, static_efforts};
use hybrid_trajopt::ocp::{
    solve_problem, EulerTranscription, InfeasibilityVerdict, LiftProblem, LimitKind, NlpSolver,
    SolveOptions, SolverStats, Summary, Trajectory,
};
use hybrid_trajopt::{ProblemOptions, SolveStatus};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The hybrid arm lift with `mass` kg at the hand.
fn arm(mass: f64) -> LiftProblem {
    let file = ProblemFile::from_file(format!("{ROOT}/problems/hybrid_arm_lift.toml")).unwrap();
    LiftProblem::from_file(&file, &ProblemOptions::default())
        .unwrap()
        .with_payload("hand", mass)
        .unwrap()
}

#[test]
fn the_verdict_names_the_unmet_joints_and_the_clipped_efforts() {
    let problem = arm(80.0);
    let mut nlp = EulerTranscription::new(problem.clone(), None).unwrap();
    let n = nlp.num_variables();
    let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
    nlp.variable_bounds(&mut xl, &mut xu);
    // The start held still, the hold efforts clipped to their limits.
    let mut x = default_guess(&problem, nlp.layout()).unwrap();
    for ((v, &l), &u) in x.iter_mut().zip(&xl).zip(&xu) {
        *v = v.clamp(l, u);
    }
    let v = InfeasibilityVerdict::at(&mut nlp, &x, None).unwrap();
    assert!(v.certificate.is_none());
    assert!(v.message.contains("not shown"), "{}", v.message);

    // The actuators at their effort limits are exactly those whose hold effort exceeds it, on
    // every interval.
    let (hold, _) = static_efforts(&problem).unwrap();
    let b = problem.bounds();
    let model = problem.model();
    let mut expected: Vec<String> = Vec::new();
    for (a, &j) in model.active_joints().iter().enumerate() {
        if hold[a] > b.u_upper[a] || hold[a] < b.u_lower[a] {
            expected.push(model.joints()[j].name.clone());
        }
    }
    let mut effort: Vec<String> = v
        .saturated
        .iter()
        .filter(|s| s.limit == LimitKind::Effort)
        .map(|s| {
            assert_eq!(s.count, problem.intervals(), "{s:?}");
            s.name.clone()
        })
        .collect();
    expected.sort();
    effort.sort();
    assert!(!expected.is_empty());
    assert_eq!(effort, expected, "{}", v.message);
    assert!(v.message.contains(&expected[0]), "{}", v.message);

    // The largest unmet dynamics residual is the summary's (RNEA on the trajectory, written
    // independently of the transcription's rows), on every stage.
    let traj = Trajectory::from_solution(&problem, &x, 0.0, SolveStatus::MaxIterations).unwrap();
    let stats = SolverStats {
        inf_pr: 0.0,
        inf_du: 0.0,
        variables: n,
        constraints: nlp.num_constraints(),
        longest_linear_solve_s: 0.0,
        message: None,
        continuation: None,
        infeasibility: None,
        runs: Vec::new(),
        detail: hybrid_trajopt::ocp::SolverDetail::Sqp {
            timing_s: Default::default(),
            qp_solves: 0,
            qp_iterations: 0,
        },
    };
    let summary = Summary::new(&problem, &traj, SolveStatus::MaxIterations, 0, 0.0, stats).unwrap();
    let dynamics: Vec<_> = v.unmet.iter().filter(|u| u.kind == "dynamics").collect();
    assert!(!dynamics.is_empty(), "{}", v.message);
    let largest = dynamics.iter().map(|u| u.max_residual).fold(0.0, f64::max);
    let reference = summary.constraint_violation["dynamics"];
    assert!((largest - reference).abs() <= 1e-9 * reference, "{largest} vs {reference}");
    assert!(dynamics.iter().all(|u| u.stages == problem.intervals()));
    // Integration and loop rows hold at the start held still.
    assert!(v.unmet.iter().all(|u| u.kind == "dynamics"), "{}", v.message);
    assert!(model.joints().iter().any(|j| j.name == dynamics[0].name));
}

/// A solve that does not converge at 80 kg (either solver: the SQP's QP becomes infeasible, the
/// interior point's restoration does not converge) writes the verdict without a certificate, and
/// its largest unmet residual is the summary's dynamics violation.
#[test]
fn an_unconverged_solve_writes_the_verdict_into_its_summary() {
    let r = solve_problem(arm(80.0), SolveOptions { solver: NlpSolver::Sqp, ..Default::default() })
        .unwrap();
    let s = &r.summary;
    if s.status.is_success() {
        assert!(s.solver.infeasibility.is_none());
        return;
    }
    let v = s.solver.infeasibility.as_ref().expect("a verdict");
    assert_eq!(v.certificate.is_some(), s.status == SolveStatus::LocallyInfeasible);
    let largest = v.unmet.iter().filter(|u| u.kind == "dynamics").map(|u| u.max_residual);
    let largest = largest.fold(0.0, f64::max);
    let reference = s.constraint_violation["dynamics"];
    assert!((largest - reference).abs() <= 1e-6 * reference, "{largest} vs {reference}");
    assert!(s.solver.message.as_deref().is_some_and(|m| m.contains(&v.message)));
    // Every actuator the summary finds at its effort limit (1e-6 relative) is named.
    for a in s.actuators.iter().filter(|a| !a.effort_active_knots.is_empty()) {
        assert!(
            v.saturated.iter().any(|x| x.name == a.name && x.limit == LimitKind::Effort),
            "{} missing from {}",
            a.name,
            v.message
        );
    }
    let json = serde_json::to_value(s).unwrap();
    assert!(json["solver"]["infeasibility"]["saturated"].is_array());
}
