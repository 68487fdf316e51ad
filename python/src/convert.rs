//! Conversions between numpy arrays and the core crate's vectors and matrices.
//!
//! The entry point here is [`vector`] (any 1-D array-like of numbers in) and [`array1`],
//! [`matrix`], [`rows`] (C-contiguous float64 numpy arrays out). JSON-shaped values (payload lists, settings
//! tables, summaries) cross the boundary through Python's `json` module, so that the core's
//! serde definitions (and their error messages) apply unchanged.

use nalgebra::DMatrix;
use pyo3::buffer::PyBuffer;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict};
use serde::de::DeserializeOwned;

// Arrays cross the boundary through the buffer protocol and numpy's Python API (no numpy crate:
// it would change the feature set of shared dependencies and force a second build of the core
// crate and everything under it).

/// The entries of a 1-D array-like of numbers (list, tuple, numpy array of any real dtype),
/// through `numpy.asarray(x, dtype=float64)`; `what` names the argument in errors.
pub fn vector(x: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let py = x.py();
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let a = py
        .import("numpy")?
        .call_method("ascontiguousarray", (x,), Some(&kwargs))
        .map_err(|e| crate::errors::value_error(format!("{what}: not an array of numbers: {e}")))?;
    let ndim: usize = a.getattr("ndim")?.extract()?;
    if ndim != 1 {
        return Err(crate::errors::value_error(format!(
            "{what}: expected a 1-D array, got {ndim} dimensions"
        )));
    }
    PyBuffer::<f64>::get(&a)?.to_vec(py)
}

/// A float64 numpy array of `shape` from `data` in C order (a writable array owning a copy).
fn array<'py>(py: Python<'py>, data: &[f64], shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_ne_bytes()).collect();
    let buffer = PyByteArray::new(py, &bytes);
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    np.call_method("frombuffer", (buffer,), Some(&kwargs))?
        .call_method1("reshape", (shape.to_vec(),))
}

/// A float64 vector as a numpy array.
pub fn array1<'py>(py: Python<'py>, x: &[f64]) -> PyResult<Bound<'py, PyAny>> {
    array(py, x, &[x.len()])
}

/// A matrix as a C-contiguous float64 numpy array of the same shape.
pub fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyAny>> {
    let (r, c) = m.shape();
    let data: Vec<f64> = (0..r).flat_map(|i| (0..c).map(move |j| m[(i, j)])).collect();
    array(py, &data, &[r, c])
}

/// Rows of equal length (`cols` entries each, also when there are no rows) as a 2-D array.
pub fn rows<'py>(py: Python<'py>, r: &[Vec<f64>], cols: usize) -> PyResult<Bound<'py, PyAny>> {
    if let Some(bad) = r.iter().find(|row| row.len() != cols) {
        return Err(crate::errors::value_error(format!(
            "ragged trajectory rows: {} entries where {cols} were expected",
            bad.len()
        )));
    }
    array(py, &r.concat(), &[r.len(), cols])
}

/// A Python value (dicts, lists, numbers, strings) deserialized into a core type through JSON;
/// `what` names the argument in the error.
pub fn from_python<T: DeserializeOwned>(value: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let json = value.py().import("json")?;
    let text: String = json
        .call_method1("dumps", (value,))
        .map_err(|e| crate::errors::value_error(format!("{what}: not JSON-like data: {e}")))?
        .extract()?;
    serde_json::from_str(&text).map_err(|e| crate::errors::value_error(format!("{what}: {e}")))
}

/// A serializable core value as a Python object (dicts, lists, numbers, strings), through JSON.
pub fn to_python<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| crate::errors::value_error(format!("cannot convert to Python: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}
