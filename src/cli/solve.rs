//! `sqp-solve solve PROBLEM.toml`: solve a lift problem and write its outputs.

use super::args::SolveArgs;
use super::output::{print_mapped, print_summary};
use super::recording::{check_available, write_plan_recording};
use anyhow::Result;
use clap::Args;
use hybrid_trajopt::io::output::{default_dir, write_solve_outputs, OutputDir};
use hybrid_trajopt::io::problem_file::VariantKind;
use hybrid_trajopt::ocp::{actuator_plan, solve_problem};
use std::path::PathBuf;
use std::process::ExitCode;

/// `solve`'s arguments.
#[derive(Args)]
pub struct SolveCommand {
    #[command(flatten)]
    args: SolveArgs,
    /// Output directory (default `out/<problem>-<variant>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the Rerun recording `plan.rrd` (needs the cargo feature `rerun`).
    #[arg(long)]
    rerun: bool,
}

impl SolveCommand {
    /// Solves, writes `trajectory.json`, `summary.json` and the plots, prints the summary; exit
    /// code 2 if the solve did not converge.
    pub fn run(self) -> Result<ExitCode> {
        if self.rerun {
            check_available()?;
        }
        let (_, problem) = self.args.load()?;
        let options = self.args.solve_options(&problem)?;
        let variant = match problem.variant() {
            VariantKind::Full => "full".to_string(),
            VariantKind::Tree => format!("tree-{:?}", problem.tree_limits()).to_lowercase(),
        };
        let dir = self.out.unwrap_or_else(|| default_dir(problem.name(), &variant));
        // Checked before the solve; written only once every file is (a killed run leaves none).
        let out = OutputDir::prepare(&dir)?;
        let result = solve_problem(problem.clone(), options)?;
        if self.rerun {
            // Staged with the other files.
            let plan = actuator_plan(&problem, &result.trajectory)?;
            write_plan_recording(&out.staging().join("plan.rrd"), &problem, &[plan])?;
        }
        write_solve_outputs(out, &problem, &result)?;
        print_summary(&result.summary);
        if problem.variant() == VariantKind::Tree {
            print_mapped(&problem, &result)?;
        }
        eprintln!("  wrote {}/{{trajectory.json, summary.json, *.svg}}", dir.display());
        if self.rerun {
            let rrd = dir.join("plan.rrd");
            eprintln!("  wrote {} (open it with: rerun {})", rrd.display(), rrd.display());
        }
        Ok(if result.success() { ExitCode::SUCCESS } else { ExitCode::from(2) })
    }
}
