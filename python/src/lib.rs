//! The native part of the Python package `hybrid_trajopt` (module `hybrid_trajopt._core`).
//!
//! The entry point here is [`_core`], the module definition: [`model::Model`] (rigid-body and
//! loop-closure functions on a robot), [`problem::Problem`] (a lift problem resolved against its
//! model) and [`solve::solve`] with its [`solve::SolveResult`]. The Python package
//! (`python/python/hybrid_trajopt/`) re-exports them, adds `batch.solve_many`, and ships the
//! `.pyi` stubs that document the API.
//!
//! Nothing is computed here: every function converts its arguments, calls the core crate
//! (`hybrid_trajopt`) and converts the result; errors keep the core's messages ([`errors`]).

mod convert;
mod errors;
mod model;
mod problem;
mod solve;

use pyo3::prelude::*;

/// The extension module `hybrid_trajopt._core`.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::Model>()?;
    m.add_class::<model::ActuationMap>()?;
    m.add_class::<problem::Problem>()?;
    m.add_class::<solve::SolveResult>()?;
    m.add_function(wrap_pyfunction!(solve::solve, m)?)?;
    m.add_function(wrap_pyfunction!(problem::problem_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(solve::result_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(solve::rust_api_solve_seconds, m)?)?;
    Ok(())
}
