//! Core errors as Python exceptions, with the CLI's messages.
//!
//! The entry point here is [`to_py`]: a file that cannot be read or written raises `OSError`,
//! everything else (malformed files, unknown names, sizes, infeasible starts) `ValueError`. The
//! message is the core error's text, which is what `sqp-solve` prints after `error: `.

use hybrid_trajopt::io::IoError;
use hybrid_trajopt::model::ModelError;
use hybrid_trajopt::Error;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::PyErr;

/// The Python exception for a core error.
pub fn to_py(e: impl Into<Error>) -> PyErr {
    let e = e.into();
    let message = e.to_string();
    match e {
        Error::Io(IoError::File { .. }) | Error::Model(ModelError::Io { .. }) => {
            PyOSError::new_err(message)
        }
        _ => PyValueError::new_err(message),
    }
}

/// `ValueError(message)`: bad input found by the bindings themselves (a bad option value).
pub fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}
