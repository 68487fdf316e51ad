//! Robot models: the immutable [`Model`] and its workspace [`Data`].

use thiserror::Error;

/// Errors while loading or building a model.
#[derive(Debug, Error)]
pub enum ModelError {
    /// Placeholder until the loader lands.
    #[error("{0}")]
    Other(String),
}
