//! `sqp-solve compare PROBLEM.toml`: the full model against the tree abstraction's limit sets.

use super::args::SolveArgs;
use anyhow::Result;
use clap::Args;
use hybrid_trajopt::io::output::{default_dir, write_compare_outputs, OutputDir};
use hybrid_trajopt::io::problem_file::ProblemFile;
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
}

impl CompareCommand {
    /// Solves the variants, prints the comparison and writes `compare.json`, `compare.md` and
    /// `elbow_forces.svg`.
    pub fn run(self) -> Result<ExitCode> {
        let args = &self.args;
        let file = ProblemFile::from_file(&args.problem)?;
        let base = args.options();
        let dir = self.out.unwrap_or_else(|| default_dir(&file.name, "compare"));
        let out = OutputDir::prepare(&dir)?;
        let make = |p: &LiftProblem| -> Result<SolveOptions, hybrid_trajopt::Error> {
            args.solve_options(p).map_err(|e| {
                hybrid_trajopt::Error::Io(IoError::Format {
                    path: args.problem.display().to_string(),
                    reason: format!("{e:#}"),
                })
            })
        };
        let plans = compare_variants_with_plans(&file, &base, &make)?;
        write_compare_outputs(out, &plans)?;
        let c = &plans.comparison;
        println!("{}", c.markdown());
        eprintln!("wrote {}/{{compare.json, compare.md, elbow_forces.svg}}", dir.display());
        let solved = c.rows.iter().all(|r| r.status == "solved" || r.status == "acceptable_solved");
        Ok(if solved { ExitCode::SUCCESS } else { ExitCode::from(2) })
    }
}
