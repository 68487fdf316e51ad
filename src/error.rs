//! The crate-wide error type.
//!
//! Each concern has its own `thiserror` enum ([`crate::model::ModelError`], ...); [`Error`]
//! aggregates them so that callers can use `?` across modules. How a solve *ended* is never an
//! error: solvers report a status enum.

use thiserror::Error as ThisError;

/// Any error of this crate.
#[derive(Debug, ThisError)]
pub enum Error {
    /// Loading or building a robot model failed.
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// Reading an input file or writing an output failed.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    /// A lift problem is inconsistent in itself or with its model.
    #[error(transparent)]
    Problem(#[from] crate::ocp::ProblemError),
    /// Loops could not be closed.
    #[error(transparent)]
    Assembly(#[from] Box<crate::algorithms::AssemblyError>),
    /// An actuation map is not defined at this configuration.
    #[error(transparent)]
    Actuation(#[from] crate::algorithms::ActuationError),
    /// Constrained dynamics or a loop projection failed at a configuration.
    #[error(transparent)]
    ConstrainedDynamics(#[from] crate::algorithms::ConstrainedDynamicsError),
    /// A problem definition is inconsistent.
    #[error(transparent)]
    Nlp(#[from] crate::nlp::NlpError),
    /// QP setup or update failed.
    #[error(transparent)]
    Qp(#[from] crate::qp::QpError),
    /// Bad input to the SQP solver.
    #[error(transparent)]
    Sqp(#[from] crate::sqp::SqpError),
    /// A warm start does not fit its own name lists.
    #[error(transparent)]
    WarmStart(#[from] crate::ocp::WarmStartError),
    /// A problem that cannot start (singular mass matrix, actuators far too weak).
    #[error(transparent)]
    Start(#[from] Box<crate::ocp::checks::StartError>),
    /// A problem too large for the memory bound.
    #[error(transparent)]
    TooLarge(#[from] Box<crate::ocp::TooLarge>),
    /// A study's input makes no sense.
    #[error(transparent)]
    Study(#[from] crate::study::StudyError),
    /// Bad input to the interior-point solver.
    #[error(transparent)]
    Ipm(#[from] crate::ipm::IpmError),
    /// A vector or matrix argument has the wrong size.
    #[error("wrong size for {what}: expected {expected}, got {got}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// The size the callee expects.
        expected: usize,
        /// The size it was given.
        got: usize,
    },
}
