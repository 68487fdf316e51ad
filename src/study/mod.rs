//! Studies over many solves of a lift problem.
//!
//! The entry point here is [`capacity()`]: the largest payload each model variant (the full
//! closed-loop model, the tree abstraction with each limit set) can lift on a task, found by
//! bracketing and bisection over warm-started solves ([`capacity_search`]).
//!
//! This layer uses [`crate::ocp`] (solve, evaluate in actuator space) and sits below the file
//! layer (`io`), which reads problem files into builders and writes the reports.

pub mod capacity;
pub mod capacity_options;
pub mod capacity_records;
pub mod capacity_search;

pub use capacity::{
    capacity, capacity_with_progress, check_payload_mass, free_limit_usage, judge, start_guard_top,
    with_payload_mass,
};
pub use capacity_options::{
    CapacityJudge, CapacityOptions, CapacitySolver, CapacityVariant, MassRange, WarmIpm,
};
pub use capacity_records::{
    CapacityPlan, CapacityReport, FirstAttempt, Reason, Saturation, SolveRecord, VariantCapacity,
    Verdict,
};
pub use capacity_search::{Class, Phase, Resolution};

use thiserror::Error;

/// Errors of a study's input.
#[derive(Debug, Error)]
pub enum StudyError {
    /// An option makes no sense.
    #[error("{option}: {reason}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The problem has no payload whose mass could be varied.
    #[error("problem `{problem}` has no payloads ([model] payloads): there is no mass to vary")]
    NoPayloads {
        /// The problem (its file, or its name).
        problem: String,
    },
    /// The worker threads could not be started or failed.
    #[error("capacity study threads: {reason}")]
    Threads {
        /// What failed.
        reason: String,
    },
    /// Another variant's search failed, and this one stopped.
    #[error("stopped because another variant's search failed")]
    Aborted,
}
