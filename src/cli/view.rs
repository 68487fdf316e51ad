//! `sqp-solve view OUT_DIR`: the Rerun recording of an existing result (`plan.rrd`), written from
//! its `trajectory.json` if missing, and opened in the Rerun viewer with `--open`.

use super::options::default_model_dir;
use super::recording::{check_available, write_plan_recording};
use anyhow::{bail, Context, Result};
use clap::Args;
use hybrid_trajopt::io::problem_file::{ProblemFile, ProblemOptions, VariantKind};
use hybrid_trajopt::ocp::{actuator_plan, LiftProblem, Trajectory};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `view`'s arguments.
#[derive(Args)]
pub struct ViewCommand {
    /// Output directory of `sqp-solve solve` (with `trajectory.json`).
    pub dir: PathBuf,
    /// Problem file of the result (default: the one recorded in `trajectory.json`).
    #[arg(long)]
    pub problem: Option<PathBuf>,
    /// Directory that `${RH5V2_DIR}` stands for (default: the one recorded in
    /// `trajectory.json`, else as for `solve`).
    #[arg(long)]
    pub model_dir: Option<PathBuf>,
    /// Write `plan.rrd` again even if it exists.
    #[arg(long)]
    pub force: bool,
    /// Open the recording in the Rerun viewer (the `rerun` binary of the `rerun-sdk` pip
    /// package, found on PATH).
    #[arg(long)]
    pub open: bool,
}

/// The problem of a trajectory, rebuilt from its problem file; checked to have the
/// trajectory's joints and horizon.
fn problem_of(
    traj: &Trajectory,
    problem: Option<&Path>,
    model_dir: Option<&Path>,
) -> Result<LiftProblem> {
    let path = match (problem, &traj.model.problem_file) {
        (Some(p), _) => p.to_path_buf(),
        (None, Some(p)) => PathBuf::from(p),
        (None, None) => {
            bail!("trajectory.json does not name its problem file: give --problem PROBLEM.toml")
        }
    };
    let file = ProblemFile::from_file(&path)?;
    let variant = match traj.variant.as_str() {
        "full" => VariantKind::Full,
        "tree" => VariantKind::Tree,
        other => bail!("trajectory.json: unknown variant `{other}`"),
    };
    let options = ProblemOptions {
        variant: Some(variant),
        tree_limits: traj.tree_limits,
        model_dir: model_dir
            .map(Path::to_path_buf)
            .or_else(|| traj.model.model_dir.as_ref().map(PathBuf::from))
            .or_else(|| Some(default_model_dir())),
        intervals: Some(traj.t.len().saturating_sub(1)),
    };
    let problem = LiftProblem::from_file(&file, &options)?;
    if problem.model().joint_names() != traj.joint_names {
        bail!(
            "{}: its model's joints differ from trajectory.json's (the problem file or model changed \
             since the solve, or --model-dir points elsewhere)",
            path.display()
        );
    }
    Ok(problem)
}

impl ViewCommand {
    /// Writes `DIR/plan.rrd` if needed and prints how to open it (or opens it).
    pub fn run(self) -> Result<ExitCode> {
        let rrd = self.dir.join("plan.rrd");
        if self.force || !rrd.is_file() {
            check_available()?;
            let path = self.dir.join("trajectory.json");
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            let traj: Trajectory = serde_json::from_str(&text)
                .with_context(|| format!("{} is not a trajectory.json", path.display()))?;
            let problem = problem_of(&traj, self.problem.as_deref(), self.model_dir.as_deref())?;
            let plan = actuator_plan(&problem, &traj)?;
            // Written beside and moved into place: never a half-written plan.rrd.
            let partial = self.dir.join(".plan.partial.rrd");
            write_plan_recording(&partial, &problem, &[plan])?;
            std::fs::rename(&partial, &rrd)
                .with_context(|| format!("cannot move {} into place", rrd.display()))?;
            eprintln!("wrote {}", rrd.display());
        }
        if self.open {
            let status = std::process::Command::new("rerun").arg(&rrd).status().context(
                "cannot start the Rerun viewer `rerun`: install it with \
                 `pip install -r python_ref/requirements-viz.txt` and put it on PATH",
            )?;
            if !status.success() {
                bail!("the Rerun viewer exited with {status}");
            }
        } else {
            eprintln!("open it with: rerun {}", rrd.display());
        }
        Ok(ExitCode::SUCCESS)
    }
}
