//! `sqp-solve`: the command-line interface of hybrid-trajopt, a thin layer over the library.
//!
//! Subcommands (one file each under `src/cli/`):
//! - `solve PROBLEM.toml`: solve a lift problem; write `trajectory.json`, `summary.json` and SVG
//!   plots ([`cli::solve`]).
//! - `compare PROBLEM.toml`: the full model against the tree abstraction's three limit sets;
//!   write `compare.json`, `compare.md` and `elbow_forces.svg` ([`cli::compare`]).
//! - `capacity PROBLEM.toml`: the largest payload each variant can lift; write `capacity.json`,
//!   `capacity.md`, `capacity.svg` and the plans at the capacities ([`cli::capacity`]).
//! - `model --urdf U [--loops L]`: the model's structure as JSON (counts, joint categories, loop
//!   constraints, submechanisms); optionally assembly, a joint sweep or the limits table
//!   ([`cli::model`]).
//! - `dynamics --urdf U [--loops L] --states S.json [--frames F1,F2]`: τ, M, ∂τ/∂q, ∂τ/∂v and
//!   frame placements at the given states, as JSON ([`cli::dynamics`]).
//! - `view OUT_DIR`: the Rerun recording `plan.rrd` of a result (cargo feature `rerun`;
//!   `solve --rerun` and `compare --rerun` write it too) ([`cli::view`]).
//! - `mpc PROBLEM.toml [--mismatch payload=+20%] [--push FRAME:N:T0:DT] [--duration S]`: the
//!   offline plan, the receding-horizon controller in closed loop against the plant simulator,
//!   and the plan open loop on the same plant ([`cli::mpc`]).
//!
//! Exit codes (also in `--help` and the README): 0 solved (`solved` or `acceptable_solved`; for
//! `model` and `dynamics`: done), 2 not solved (a solve that ended without converging; its best
//! iterate is still written), 1 an input or I/O error (bad input, a bad command line, a missing
//! file, an output directory that cannot be written, a problem beyond the memory bound).

mod cli;

use clap::Parser;
use std::process::ExitCode;

/// Restores the default action of SIGPIPE (Rust ignores it), so that writing into a closed pipe
/// (`sqp-solve model ... | head -1`) ends the process quietly, as for any Unix tool, instead of a
/// panic in `println!`.
#[cfg(unix)]
fn default_sigpipe() {
    // SAFETY: `signal` with SIG_DFL installs no handler; called once, before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn default_sigpipe() {}

fn main() -> ExitCode {
    default_sigpipe();
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        // `--help` and `--version` print to stdout and succeed; a bad command line is an error
        // (exit code 1, as for any other bad input: 2 means "not converged").
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(1) } else { ExitCode::SUCCESS };
        }
    };
    match cli.run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
