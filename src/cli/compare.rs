//! `sqp-solve compare PROBLEM.toml`: the full model against the tree abstraction's limit sets.

use super::args::SolveArgs;
use anyhow::Result;
use clap::Args;
use hybrid_trajopt::io::plots::write_compare_plots;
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
        let dir = self.out.unwrap_or_else(|| PathBuf::from(format!("out/{}-compare", file.name)));
        std::fs::create_dir_all(&dir)?;
        let make = |p: &LiftProblem| -> Result<SolveOptions, hybrid_trajopt::Error> {
            args.solve_options(p).map_err(|e| {
                hybrid_trajopt::Error::Io(IoError::Format {
                    path: args.problem.display().to_string(),
                    reason: format!("{e:#}"),
                })
            })
        };
        let plans = compare_variants_with_plans(&file, &base, &make)?;
        let c = &plans.comparison;
        std::fs::write(dir.join("compare.json"), serde_json::to_string_pretty(c)?)?;
        write_compare_plots(&dir, &plans.full_problem, &plans.plans)?;
        let md = c.markdown();
        std::fs::write(dir.join("compare.md"), &md)?;
        println!("{md}");
        eprintln!("wrote {}/{{compare.json, compare.md, elbow_forces.svg}}", dir.display());
        Ok(ExitCode::SUCCESS)
    }
}
