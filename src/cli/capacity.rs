//! `sqp-solve capacity PROBLEM.toml`: the largest payload each variant can lift
//! ([`hybrid_trajopt::study::capacity()`]).

use super::options::default_model_dir;
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use hybrid_trajopt::io::capacity_report::{capacity_markdown, progress_line};
use hybrid_trajopt::io::output::{default_dir, write_capacity_outputs, OutputDir};
use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::io::problem_file::ProblemOptions;
use hybrid_trajopt::study::{
    capacity_with_progress, CapacityJudge, CapacityOptions, CapacitySolver, CapacityVariant,
};
use hybrid_trajopt::{LiftProblem, LiftProblemBuilder};
use std::path::PathBuf;
use std::process::ExitCode;

/// `capacity --solver`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum CapacitySolverArg {
    /// Gauss-Newton SQP with structured QPs.
    Sqp,
    /// Interior point with the exact Hessian.
    Ipm,
    /// The SQP, then the interior point once an SQP solve does not converge.
    Auto,
}

impl From<CapacitySolverArg> for CapacitySolver {
    fn from(v: CapacitySolverArg) -> Self {
        match v {
            CapacitySolverArg::Sqp => Self::Sqp,
            CapacitySolverArg::Ipm => Self::Ipm,
            CapacitySolverArg::Auto => Self::Auto,
        }
    }
}

/// `capacity --judge`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum CapacityJudgeArg {
    /// Every variant's plan must be executable by the actuators (force, speed, stroke of every
    /// actuator in actuator space, imposed by the problem or not), as `compare` decides.
    Executable,
    /// Tree plans as `executable`; the full model's plan only on the limits its problem imposes.
    Imposed,
}

impl From<CapacityJudgeArg> for CapacityJudge {
    fn from(v: CapacityJudgeArg) -> Self {
        match v {
            CapacityJudgeArg::Executable => Self::Executable,
            CapacityJudgeArg::Imposed => Self::Imposed,
        }
    }
}

/// `capacity`'s arguments.
#[derive(Args)]
pub struct CapacityCommand {
    /// Problem file (TOML) with at least one payload.
    problem: PathBuf,
    /// Directory that `${RH5V2_DIR}` in the problem file stands for (default: the environment
    /// variable RH5V2_DIR, else `../shared/models/rh5v2`).
    #[arg(long, env = "RH5V2_DIR")]
    model_dir: Option<PathBuf>,
    /// Number of intervals instead of the file's (same duration).
    #[arg(long)]
    intervals: Option<usize>,
    /// Variants, comma-separated: full, tree-lower, tree-middle, tree-upper (default: all four).
    #[arg(long)]
    variants: Option<String>,
    /// Masses searched, `FROM:TO` kg per payload, or `FROM:` for no top (default `0:`:
    /// bracket upward from the file's mass until the variant fails).
    #[arg(long)]
    mass_range: Option<String>,
    /// Width of the final bracket (kg per payload; default 0.25).
    #[arg(long)]
    tolerance: Option<f64>,
    /// Largest final distance of a tracked frame from its target for a liftable plan, in mm
    /// (default 5; `solve --target-tolerance` is in m).
    #[arg(long)]
    target_tolerance: Option<f64>,
    /// What makes a solved plan liftable besides the targets: `executable` (default: every
    /// variant's plan, the full model's included, within every actuator's force, speed and
    /// stroke limits in actuator space, as `compare` decides) or `imposed` (the full model's
    /// plan on the limits its problem imposes only; tree plans as `executable`).
    #[arg(long, value_enum)]
    judge: Option<CapacityJudgeArg>,
    /// Variants solved at the same time (default: as many as cores, at most one per variant).
    #[arg(long)]
    jobs: Option<usize>,
    /// Iteration limit of every solve, either solver (default 150).
    #[arg(long)]
    max_iter: Option<usize>,
    /// NLP solver: `sqp`, `ipm`, or `auto` (default: the SQP until one of its solves stalls or
    /// does not converge, then the interior-point solver for that mass, from the SQP's best
    /// iterate, and for the variant's later solves).
    #[arg(long, value_enum)]
    solver: Option<CapacitySolverArg>,
    /// Interior-point solves start from the nearest solution's plan only (with the default
    /// barrier start), in steps of any length. By default they also take its multipliers, with
    /// a small initial barrier (1e-4) and bound push (1e-6), at most 150 iterations, in steps
    /// of at most the reach (5 % of the solved mass at first, adapted to the solves'
    /// iterations; ladder solves lead to farther masses): see `CapacityOptions::warm_ipm`.
    #[arg(long)]
    no_warm_multipliers: bool,
    /// Wall-time limit of every solve (s; default 120).
    #[arg(long)]
    max_time: Option<f64>,
    /// At most this many solves per variant (default 100).
    #[arg(long)]
    max_solves: Option<usize>,
    /// Output directory (default `out/<problem>-capacity`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// No progress line per solve.
    #[arg(long)]
    quiet: bool,
}

impl CapacityCommand {
    /// The study's options from the command line, checked.
    fn options(&self) -> Result<CapacityOptions> {
        let mut o = CapacityOptions::default();
        if let Some(list) = &self.variants {
            o.variants = list
                .split(',')
                .map(|v| CapacityVariant::parse(v.trim()))
                .collect::<Result<_, _>>()
                .context("--variants")?;
        }
        if let Some(r) = &self.mass_range {
            o.mass_range = r.parse().context("--mass-range")?;
        }
        if let Some(t) = self.tolerance {
            o.tolerance = t;
        }
        if let Some(t) = self.target_tolerance {
            // In mm here (`solve --target-tolerance` is in m): a value that reads as metres is
            // refused rather than taken as micrometres.
            if t.is_finite() && t > 0.0 && t < 0.1 {
                bail!(
                    "--target-tolerance is in mm (5 = 5 mm); {t} mm is below 0.1 mm (for {} mm, \
                     write --target-tolerance {})",
                    t * 1e3,
                    t * 1e3
                );
            }
            o.target_tolerance = t * 1e-3;
        }
        if let Some(j) = self.judge {
            o.judge = j.into();
        }
        match self.jobs {
            Some(0) => bail!("--jobs: expected at least 1"),
            Some(j) => o.jobs = j,
            None => {}
        }
        if let Some(m) = self.max_iter {
            o.max_iter = m;
        }
        if let Some(t) = self.max_time {
            o.max_time = t;
        }
        if let Some(v) = self.solver {
            o.solver = v.into();
        }
        if self.no_warm_multipliers {
            o.warm_ipm = None;
        }
        if let Some(m) = self.max_solves {
            o.max_solves = m;
        }
        o.validate().context("capacity options")?;
        Ok(o)
    }

    /// The problem of `file` with the model directory and interval overrides, checked once as
    /// the first variant of the study (so that a mistake in the file is reported naming it).
    fn base(&self, file: &ProblemFile, options: &CapacityOptions) -> Result<LiftProblemBuilder> {
        let problem_options = ProblemOptions {
            model_dir: Some(self.model_dir.clone().unwrap_or_else(default_model_dir)),
            intervals: self.intervals,
            ..ProblemOptions::default()
        };
        if let Some(first) = options.variants.first() {
            let (kind, set) = first.kind();
            let check = ProblemOptions {
                variant: Some(kind),
                tree_limits: Some(set),
                ..problem_options.clone()
            };
            LiftProblem::from_file(file, &check)?;
        }
        Ok(LiftProblem::builder_from_file(file, &problem_options)?)
    }

    /// Runs the study, prints a progress line per solve and the table, and writes the report.
    pub fn run(self) -> Result<ExitCode> {
        let file = ProblemFile::from_file(&self.problem)?;
        let options = self.options()?;
        let base = self.base(&file, &options)?;
        let dir = self.out.clone().unwrap_or_else(|| default_dir(&file.name, "capacity"));
        // Checked before the study; written only once every file is (a failed or killed run
        // leaves none).
        let out = OutputDir::prepare(&dir)?;
        let quiet = self.quiet;
        let report = capacity_with_progress(&base, &options, &|r| {
            if !quiet {
                eprintln!("{}", progress_line(r));
            }
        })?;
        write_capacity_outputs(out, &report)?;
        println!("{}", capacity_markdown(&report));
        eprintln!(
            "{} solves in {:.1} s ({} variants at a time, {} threads); wrote {}/capacity.{{json,md,svg}} \
             and the plans at (<variant>/) and above (<variant>-above/) each capacity",
            report.total_solves,
            report.wall_time_s,
            report.jobs,
            report.threads,
            dir.display()
        );
        Ok(ExitCode::SUCCESS)
    }
}
