//! `sqp-solve compare PROBLEM.toml`: the full model against the tree abstraction's limit sets.

use super::args::SolveArgs;
use super::recording::{check_available, write_plan_recording};
use anyhow::Result;
use clap::Args;
use hybrid_trajopt::io::output::{default_dir, write_compare_outputs, OutputDir};
use hybrid_trajopt::io::IoError;
use hybrid_trajopt::ocp::{compare_variants_with_plans, LiftProblem, SolveOptions};
use std::path::PathBuf;
use std::process::ExitCode;

/// `compare`'s arguments.
#[derive(Args)]
pub struct CompareCommand {
    #[command(flatten)]
    args: SolveArgs,
    /// Output directory (default `out/<problem>-compare`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write the Rerun recording `plan.rrd`: every plan side by side (needs the cargo
    /// feature `rerun`).
    #[arg(long)]
    rerun: bool,
}

impl CompareCommand {
    /// Solves the variants, prints the comparison and writes `compare.json`, `compare.md` and
    /// `elbow_forces.svg`.
    pub fn run(self) -> Result<ExitCode> {
        let args = &self.args;
        if self.rerun {
            check_available()?;
        }
        let (_, problem) = args.load()?;
        let dir = self.out.unwrap_or_else(|| default_dir(problem.name(), "compare"));
        let out = OutputDir::prepare(&dir)?;
        let make = |p: &LiftProblem| -> Result<SolveOptions, hybrid_trajopt::Error> {
            args.solve_options(p).map_err(|e| {
                hybrid_trajopt::Error::Io(IoError::Format {
                    path: args.problem.display().to_string(),
                    reason: format!("{e:#}"),
                })
            })
        };
        let plans = compare_variants_with_plans(&problem, &make)?;
        if self.rerun {
            // Staged with the other files.
            let rrd = out.staging().join("plan.rrd");
            write_plan_recording(&rrd, &plans.full_problem, &plans.plans)?;
        }
        write_compare_outputs(out, &plans)?;
        let c = &plans.comparison;
        println!("{}", c.markdown());
        eprintln!("wrote {}/{{compare.json, compare.md, elbow_forces.svg}}", dir.display());
        if self.rerun {
            let rrd = dir.join("plan.rrd");
            eprintln!("wrote {} (open it with: rerun {})", rrd.display(), rrd.display());
        }
        let solved = c.rows.iter().all(|r| r.status.is_success());
        Ok(if solved { ExitCode::SUCCESS } else { ExitCode::from(2) })
    }
}
