//! The subcommands of `sqp-solve`, one file each, over the shared pieces: [`args`] (how a model
//! and a problem are named on the command line), [`options`] (the choices as `clap::ValueEnum`s
//! and their translation into library options) and [`output`] (the files and the summary a solve
//! writes).
//!
//! The entry point here is [`Cli`]. A new subcommand is one new file with an `Args` struct and
//! a `run` method, plus one variant of [`Command`] and its arm in [`Command::run`].

pub mod args;
pub mod capacity;
pub mod compare;
pub mod dynamics;
pub mod model;
pub mod mpc;
pub mod options;
pub mod output;
pub mod recording;
pub mod solve;
pub mod view;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// `sqp-solve`'s command line.
#[derive(Parser)]
#[command(
    name = "sqp-solve",
    version,
    about = "Trajectory optimization for closed-loop robots",
    after_help = "Exit codes: 0 solved (`solve`, `compare`: status solved or acceptable_solved; \
                  other subcommands: done), 2 not solved (the solve ended without converging; \
                  its best iterate is written), 1 an input or I/O error (bad file, bad command \
                  line, output not writable, problem too large)."
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

impl Cli {
    /// Runs the chosen subcommand; the exit code says how it ended (errors are `Err`).
    pub fn run(self) -> Result<ExitCode> {
        self.command.run()
    }
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Solve a lift problem file and write trajectory.json, summary.json and SVG plots.
    Solve(solve::SolveCommand),
    /// Solve the full model and the tree abstraction (lower, middle, upper limit sets), map the
    /// tree plans into actuator space and print and write the comparison (compare.json,
    /// compare.md, elbow_forces.svg).
    Compare(compare::CompareCommand),
    /// The largest payload each variant (full, tree-lower, tree-middle, tree-upper) can lift:
    /// bracket and bisect the mass of every payload, each solve warm-started from the nearest
    /// solved mass; write capacity.json, capacity.md, capacity.svg and the plans at and just
    /// above each variant's capacity.
    Capacity(capacity::CapacityCommand),
    /// Print the model's structure as JSON; optionally assemble the loops, sweep a joint, or
    /// print the Table II-style limits table.
    Model(model::ModelCommand),
    /// Evaluate dynamics and frame placements at states given in a JSON file.
    Dynamics(dynamics::DynamicsCommand),
    /// Write the Rerun recording (plan.rrd) of an existing result, or open it (feature `rerun`).
    View(view::ViewCommand),
    /// Solve the plan, then run the receding-horizon controller in closed loop against the
    /// plant simulator (and the plan open loop on the same plant); write both runs, their
    /// summary and plots.
    Mpc(mpc::MpcCommand),
}

impl Command {
    /// Runs the subcommand.
    pub fn run(self) -> Result<ExitCode> {
        match self {
            Self::Solve(c) => c.run(),
            Self::Compare(c) => c.run(),
            Self::Capacity(c) => c.run(),
            Self::Model(c) => c.run(),
            Self::Dynamics(c) => c.run(),
            Self::View(c) => c.run(),
            Self::Mpc(c) => c.run(),
        }
    }
}
