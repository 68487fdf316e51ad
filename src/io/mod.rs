//! File formats and reports: what the `sqp-solve` command line reads and prints.
//!
//! The entry point here is [`model_report`] (the JSON of `sqp-solve model`) and
//! [`dynamics_report`] (the JSON of `sqp-solve dynamics`); [`output::write_capacity_outputs`]
//! writes a payload capacity study.

mod actuation_report;
pub mod capacity_figure;
pub mod capacity_report;
pub mod groups;
pub mod mpc_plots;
pub mod mpc_report;
pub mod multipliers;
pub mod output;
mod outputs;
pub mod plots;
pub mod problem_file;
#[cfg(feature = "rerun")]
pub mod recording;
mod reports;
pub mod scene;
mod states;

pub use crate::algorithms::{
    limits_table, sweep_report, LimitsTableRow, SweepPoint, SweepReport, MAX_SWEEP_STEPS,
};
pub use actuation_report::{assembly_report, limits_table_markdown, AssemblyReport, NamedMatrix};
pub use outputs::write_solution;
pub use reports::{
    dynamics_report, model_report, ConstraintInfo, DynamicsCase, DynamicsReport, FrameOut,
    ModelCounts, ModelReport, SubmechanismInfo,
};
pub use states::{StateCase, StatesFile};

use thiserror::Error;

/// Errors reading input files or producing reports.
#[derive(Debug, Error)]
pub enum IoError {
    /// A file could not be read or written.
    #[error("cannot access `{path}`: {reason}")]
    File {
        /// The file.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// A file is malformed.
    #[error("invalid file `{path}`: {reason}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
}
