//! `sqp-solve dynamics --urdf U [--loops L] --states S.json [--frames F1,F2]`: dynamics and frame
//! placements at given states.

use super::args::ModelArgs;
use anyhow::Result;
use clap::Args;
use hybrid_trajopt::io::{dynamics_report, StatesFile};
use std::path::PathBuf;
use std::process::ExitCode;

/// `dynamics`' arguments.
#[derive(Args)]
pub struct DynamicsCommand {
    #[command(flatten)]
    model: ModelArgs,
    /// `{"gravity": [0,0,-9.81], "cases": [{"q": {joint: value}, "v": {...}, "a": {...}}]}`.
    #[arg(long)]
    states: PathBuf,
    /// Frames to report (default: all).
    #[arg(long, value_delimiter = ',')]
    frames: Option<Vec<String>>,
}

impl DynamicsCommand {
    /// Prints τ, M, ∂τ/∂q, ∂τ/∂v and the frame placements per state as JSON.
    pub fn run(self) -> Result<ExitCode> {
        let m = self.model.load()?;
        let s = StatesFile::from_file(&self.states)?;
        let report = dynamics_report(&m, &s, self.frames.as_deref())?;
        println!("{}", serde_json::to_string(&report)?);
        Ok(ExitCode::SUCCESS)
    }
}
