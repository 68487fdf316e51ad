//! `sqp-solve`: the command-line interface of hybrid-trajopt.
//!
//! Subcommands:
//! - `model --urdf U [--loops L]`: the model's structure as JSON (counts, joint categories,
//!   loop constraints, submechanisms).
//! - `dynamics --urdf U [--loops L] --states S.json [--frames F1,F2]`: τ, M, ∂τ/∂q, ∂τ/∂v and
//!   frame placements at the given states, as JSON.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use hybrid_trajopt::io::{
    assembly_report, dynamics_report, limits_table, limits_table_markdown, model_report,
    sweep_report, StatesFile,
};
use hybrid_trajopt::model::{LimitsFile, Model, ModelOptions};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "sqp-solve", version, about = "Trajectory optimization for closed-loop robots")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// How to load a model.
#[derive(Args)]
struct ModelArgs {
    /// URDF spanning tree.
    #[arg(long)]
    urdf: PathBuf,
    /// Loop-closure description: the makers' submechanisms.yml or our .toml format.
    #[arg(long)]
    loops: Option<PathBuf>,
    /// Joints to lock, `NAME=VALUE,...` (rad or m).
    #[arg(long, value_delimiter = ',')]
    lock: Vec<String>,
}

impl ModelArgs {
    fn load(&self) -> Result<Model> {
        let mut locked = BTreeMap::new();
        for item in &self.lock {
            let Some((name, value)) = item.split_once('=') else {
                bail!("--lock expects NAME=VALUE, got `{item}`");
            };
            let value: f64 = value
                .trim()
                .parse()
                .with_context(|| format!("--lock {name}: bad value `{value}`"))?;
            locked.insert(name.trim().to_string(), value);
        }
        let options = ModelOptions { locked, ..ModelOptions::default() };
        Ok(Model::from_files(&self.urdf, self.loops.as_deref(), options)?)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Print the model's structure as JSON; optionally assemble the loops, sweep a joint, or
    /// print the Table II-style limits table.
    Model {
        #[command(flatten)]
        model: ModelArgs,
        /// Assemble at independent-joint values `{"ALElbow": -1.0, ...}` (others 0) and add
        /// `assembly` (q, loop residual, actuator positions and Jacobian) to the output.
        #[arg(long)]
        assemble: Option<String>,
        /// Sweep an independent joint `JOINT:FROM:TO:STEPS` (rad or m; STEPS intervals), the
        /// others at 0: actuator positions, lever arms, implied torque and speed limits.
        #[arg(long, allow_hyphen_values = true)]
        sweep: Option<String>,
        /// Actuator limits file (TOML; see problems/rh5v2_limits.toml).
        #[arg(long)]
        actuator_limits: Option<PathBuf>,
        /// Print, for every independent joint of a closed-loop submechanism, the implied torque
        /// and speed ranges next to the limits file's values (Markdown). Needs --actuator-limits.
        #[arg(long)]
        table: bool,
    },
    /// Evaluate dynamics and frame placements at states given in a JSON file.
    Dynamics {
        #[command(flatten)]
        model: ModelArgs,
        /// `{"gravity": [0,0,-9.81], "cases": [{"q": {joint: value}, "v": {...}, "a": {...}}]}`.
        #[arg(long)]
        states: PathBuf,
        /// Frames to report (default: all).
        #[arg(long, value_delimiter = ',')]
        frames: Option<Vec<String>>,
    },
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = run(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Model { model, assemble, sweep, actuator_limits, table } => {
            let m = model.load()?;
            let limits = match &actuator_limits {
                Some(p) => {
                    let file = LimitsFile::from_file(p)?;
                    Some(file.resolve(&m, &p.display().to_string())?)
                }
                None => None,
            };
            if table {
                let Some(limits) = &limits else {
                    bail!("--table needs --actuator-limits FILE");
                };
                let rows = limits_table(&m, limits, 90)?;
                print!("{}", limits_table_markdown(&rows));
                return Ok(());
            }
            if let Some(spec) = &sweep {
                let parts: Vec<&str> = spec.split(':').collect();
                let [joint, from, to, steps] = parts.as_slice() else {
                    bail!("--sweep expects JOINT:FROM:TO:STEPS, got `{spec}`");
                };
                let num = |s: &str| -> Result<f64> {
                    s.parse().with_context(|| format!("--sweep: `{s}` is not a number"))
                };
                let steps: usize = steps
                    .parse()
                    .with_context(|| format!("--sweep: STEPS `{steps}` is not a count"))?;
                let r = sweep_report(&m, joint, num(from)?, num(to)?, steps, limits.as_ref())?;
                println!("{}", serde_json::to_string_pretty(&r)?);
                return Ok(());
            }
            let mut report = serde_json::to_value(model_report(&m))?;
            if let Some(text) = &assemble {
                let values: BTreeMap<String, f64> =
                    serde_json::from_str(text).with_context(|| {
                        format!("--assemble expects a JSON object of joint values, got `{text}`")
                    })?;
                let a = assembly_report(&m, &values, limits.as_ref())?;
                report["assembly"] = serde_json::to_value(a)?;
            }
            println!("{}", serde_json::to_string_pretty(&report)?);
        }
        Command::Dynamics { model, states, frames } => {
            let m = model.load()?;
            let s = StatesFile::from_file(&states)?;
            let report = dynamics_report(&m, &s, frames.as_deref())?;
            println!("{}", serde_json::to_string(&report)?);
        }
    }
    Ok(())
}
