//! The output directory of a solve: `trajectory.json`, `summary.json`, the SVG plots and
//! `poses.svg`.
//!
//! The entry point here is [`write_solution`], shared by every front end that writes a solve's
//! results (the CLI's `solve --out DIR`, the Python bindings' `Result.save(dir)`).

use super::plots::{poses, write_plots, write_poses};
use super::IoError;
use crate::ocp::{actuator_plan, LiftProblem, Summary, Trajectory};
use std::path::Path;

/// Writes `trajectory.json`, `summary.json` (pretty-printed), the SVG plots of [`write_plots`]
/// and `poses.svg` ([`write_poses`], the plan drawn on the full model) into `dir`, creating it if
/// needed. Errors name the file that could not be written. A tree plan that cannot be assembled
/// on the full model gets a `poses.svg` that says so.
pub fn write_solution(
    dir: &Path,
    problem: &LiftProblem,
    trajectory: &Trajectory,
    summary: &Summary,
) -> Result<(), IoError> {
    let file_err =
        |path: &Path, reason: String| IoError::File { path: path.display().to_string(), reason };
    std::fs::create_dir_all(dir).map_err(|e| file_err(dir, e.to_string()))?;
    let json = |path: &Path, text: serde_json::Result<String>| -> Result<(), IoError> {
        let text = text.map_err(|e| file_err(path, e.to_string()))?;
        std::fs::write(path, text).map_err(|e| file_err(path, e.to_string()))
    };
    let path = dir.join("trajectory.json");
    json(&path, serde_json::to_string(trajectory))?;
    let path = dir.join("summary.json");
    json(&path, serde_json::to_string_pretty(summary))?;
    write_plots(dir, problem, trajectory).map_err(|e| file_err(dir, format!("plots: {e}")))?;
    let path = dir.join("poses.svg");
    match actuator_plan(problem, trajectory) {
        Ok(plan) => write_poses(dir, problem, trajectory, &plan),
        Err(e) => std::fs::write(&path, poses::unavailable_svg(&e.to_string())),
    }
    .map_err(|e| file_err(&path, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::problem_file::{ProblemFile, ProblemOptions};
    use crate::ocp::{solve_problem, SolveOptions};

    #[test]
    fn the_written_trajectory_reads_back_equal() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/hybrid_arm_lift.toml");
        let file = ProblemFile::from_file(path).unwrap();
        let options = ProblemOptions { intervals: Some(10), ..ProblemOptions::default() };
        let problem = LiftProblem::from_file(&file, &options).unwrap();
        let r = solve_problem(problem.clone(), SolveOptions::default()).unwrap();
        let dir = std::env::temp_dir().join(format!("ht_write_solution_{}", std::process::id()));
        write_solution(&dir, &problem, &r.trajectory, &r.summary).unwrap();
        let text = std::fs::read_to_string(dir.join("trajectory.json")).unwrap();
        let back: Trajectory = serde_json::from_str(&text).unwrap();
        assert_eq!(back, r.trajectory);
        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        let back: Summary = serde_json::from_str(&text).unwrap();
        assert_eq!(back.objective, r.summary.objective);
        assert!(dir.join("tracking.svg").is_file());
        assert!(dir.join("poses.svg").is_file());
        std::fs::remove_dir_all(&dir).unwrap();
        // A directory that cannot be created is an error naming it.
        let blocked = dir.with_extension("file");
        std::fs::write(&blocked, "").unwrap();
        let e = write_solution(&blocked.join("sub"), &problem, &r.trajectory, &r.summary)
            .unwrap_err()
            .to_string();
        std::fs::remove_file(&blocked).unwrap();
        assert!(e.contains("sub"), "{e}");
    }
}
