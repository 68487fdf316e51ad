//! `sqp-solve`: the command-line interface of hybrid-trajopt.
//!
//! Subcommands:
//! - `model --urdf U [--loops L]`: the model's structure as JSON (counts, joint categories,
//!   loop constraints, submechanisms).
//! - `dynamics --urdf U [--loops L] --states S.json [--frames F1,F2]`: τ, M, ∂τ/∂q, ∂τ/∂v and
//!   frame placements at the given states, as JSON.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use hybrid_trajopt::io::{dynamics_report, model_report, StatesFile};
use hybrid_trajopt::model::{Model, ModelOptions};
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
    /// Print the model's structure as JSON.
    Model {
        #[command(flatten)]
        model: ModelArgs,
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
        Command::Model { model } => {
            let m = model.load()?;
            println!("{}", serde_json::to_string_pretty(&model_report(&m))?);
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
