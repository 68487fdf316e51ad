//! The examples do what they say: `examples/hybrid_arm_lift.rs` builds the hybrid arm's lift in
//! code and reaches the same optimum as the problem file it transcribes (1e-9 relative), solved
//! through the file path (`ProblemFile` + `LiftProblem::from_file`, as `sqp-solve solve`).

#[path = "../examples/hybrid_arm_lift.rs"]
mod hybrid_arm_lift;

use hybrid_trajopt::{
    solve_problem, LiftProblem, ProblemFile, ProblemOptions, SolveOptions, SolveStatus,
};

#[test]
fn the_hybrid_arm_built_in_code_reaches_the_toml_objective() {
    let root = env!("CARGO_MANIFEST_DIR");
    let file = ProblemFile::from_file(format!("{root}/problems/hybrid_arm_lift.toml")).unwrap();
    let from_file = LiftProblem::from_file(&file, &ProblemOptions::default()).unwrap();
    let in_code = hybrid_arm_lift::hybrid_arm_lift().unwrap();
    let a = solve_problem(from_file, SolveOptions::default()).unwrap();
    let b = solve_problem(in_code, SolveOptions::default()).unwrap();
    assert_eq!(a.summary.status, SolveStatus::Solved);
    assert_eq!(b.summary.status, SolveStatus::Solved);
    let (fa, fb) = (a.summary.objective, b.summary.objective);
    assert!((fa - fb).abs() <= 1e-9 * fa.abs(), "file {fa} vs code {fb}");
    assert_eq!(a.summary.iterations, b.summary.iterations);
}
