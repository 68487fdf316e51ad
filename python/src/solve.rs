//! `hybrid_trajopt.solve` and its `Result`.
//!
//! The entry point here is [`solve`]: it builds the core's `SolveOptions` from the keyword
//! arguments, releases the GIL and calls `hybrid_trajopt::ocp::solve_problem`, then wraps the
//! trajectory and summary in a [`SolveResult`] (numpy arrays on access, `save(dir)` through the
//! core's `io::write_solution`, the files `sqp-solve solve --out DIR` writes).

use crate::convert::{array1, from_python, rows, to_python};
use crate::errors::{to_py, value_error};
use crate::problem::{Problem, ProblemInput};
use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::io::write_solution;
use hybrid_trajopt::ipm::IpmSettings;
use hybrid_trajopt::ocp::{
    problem_settings, solve_problem, LiftProblem, NlpSolver, SolveOptions, Summary, Trajectory,
};
use hybrid_trajopt::ProblemOptions;
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

/// The result of a solve: status, trajectory and summary.
#[pyclass(name = "Result", frozen, module = "hybrid_trajopt")]
pub struct SolveResult {
    state: ResultState,
    /// The resolved problem, for `save` (resolved again from `state.input` after unpickling).
    problem: OnceLock<Arc<LiftProblem>>,
}

/// The pickled state of a [`SolveResult`] (as JSON).
#[derive(Serialize, Deserialize)]
struct ResultState {
    input: ProblemInput,
    trajectory: Trajectory,
    summary: Summary,
    success: bool,
}

/// The warm start of `solve`: a previous `Result`, or the path of a `trajectory.json`.
fn warm_start_trajectory(w: &Bound<'_, PyAny>) -> PyResult<Trajectory> {
    if let Ok(r) = w.cast::<SolveResult>() {
        return Ok(r.get().state.trajectory.clone());
    }
    let path: PathBuf = w.extract().map_err(|_| {
        value_error("warm_start: expected a Result, or the path of a trajectory.json")
    })?;
    let text = std::fs::read_to_string(&path)
        .map_err(|e| PyOSError::new_err(format!("cannot read {}: {e}", path.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| value_error(format!("{} is not a trajectory.json: {e}", path.display())))
}

/// Solves a lift problem. Releases the GIL while solving, so threads can solve in parallel.
#[pyfunction]
#[pyo3(signature = (
    problem, *, solver="auto", max_iter=None, max_time=None, warm_start=None, log=false,
    settings=None
))]
#[allow(clippy::too_many_arguments)]
pub fn solve(
    py: Python<'_>,
    problem: &Bound<'_, Problem>,
    solver: &str,
    max_iter: Option<usize>,
    max_time: Option<f64>,
    warm_start: Option<&Bound<'_, PyAny>>,
    log: bool,
    settings: Option<&Bound<'_, PyAny>>,
) -> PyResult<SolveResult> {
    let nlp_solver = match solver {
        "sqp" => NlpSolver::Sqp,
        "ipm" => NlpSolver::Ipm,
        "auto" => NlpSolver::Auto,
        _ => {
            return Err(value_error(format!(
                "solver: expected `auto`, `sqp` or `ipm`, got `{solver}`"
            )))
        }
    };
    let p = problem.get();
    // Settings over the file's [solver] table: the table edited, the problem resolved again (so
    // the settings are read and checked exactly as a problem file's).
    let lift = match settings {
        None => p.problem.clone(),
        Some(s) => p.input.with_solver_table(from_python(s, "settings")?).resolve()?.problem,
    };
    let mut sqp = problem_settings(&lift).map_err(to_py)?;
    if let Some(m) = max_iter {
        sqp.max_iter = m;
    }
    if let Some(t) = max_time {
        sqp.max_time = t;
    }
    let warm_start = warm_start.filter(|w| !w.is_none()).map(warm_start_trajectory).transpose()?;
    // The interior point's iteration limit; its other settings are the defaults.
    let ipm_settings = max_iter.map(|m| IpmSettings { max_iter: m, ..IpmSettings::default() });
    let options = SolveOptions {
        settings: Some(sqp),
        warm_start,
        log,
        solver: nlp_solver,
        ipm_settings,
        max_time,
        ..SolveOptions::default()
    };
    let lift = (*lift).clone();
    let r = py.detach(move || solve_problem(lift, options)).map_err(to_py)?;
    let success = r.summary.status.is_success();
    let state = ResultState {
        input: p.input.clone(),
        trajectory: r.trajectory,
        summary: r.summary,
        success,
    };
    Ok(SolveResult { state, problem: OnceLock::from(p.problem.clone()) })
}

impl SolveResult {
    fn problem(&self) -> PyResult<&Arc<LiftProblem>> {
        if let Some(p) = self.problem.get() {
            return Ok(p);
        }
        let resolved = self.state.input.clone().resolve()?.problem;
        Ok(self.problem.get_or_init(|| resolved))
    }
}

#[pymethods]
impl SolveResult {
    /// How the solve ended: `"solved"`, `"acceptable_solved"`, `"max_iterations"`,
    /// `"time_limit"`, `"locally_infeasible"`, ... (`SolveStatus::name`).
    #[getter]
    fn status(&self) -> String {
        self.state.summary.status.to_string()
    }

    /// True when the status is `solved`, `acceptable_solved` or `acceptable`
    /// (`SolveStatus::is_success`).
    #[getter]
    fn success(&self) -> bool {
        self.state.success
    }

    /// SQP iterations.
    #[getter]
    fn iterations(&self) -> usize {
        self.state.summary.iterations
    }

    /// Objective value.
    #[getter]
    fn objective(&self) -> f64 {
        self.state.trajectory.objective
    }

    /// Wall time of the solve (s), as `summary.json`'s `wall_time_s`.
    #[getter]
    fn wall_time(&self) -> f64 {
        self.state.summary.wall_time_s
    }

    /// Knot times (s), N + 1.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array1(py, &self.state.trajectory.t)
    }

    /// Joint positions, (N + 1) × nv, columns in `joint_names` order.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.state.trajectory;
        rows(py, &t.q, t.joint_names.len())
    }

    /// Joint velocities, (N + 1) × nv.
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.state.trajectory;
        rows(py, &t.v, t.joint_names.len())
    }

    /// Joint accelerations, N × nv (one row per interval).
    #[getter]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.state.trajectory;
        rows(py, &t.a, t.joint_names.len())
    }

    /// Actuator efforts (N or N m), N × n_actuators, columns in `actuator_names` order.
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.state.trajectory;
        rows(py, &t.u, t.actuator_names.len())
    }

    /// Loop-closure forces, N × n_rows, columns in `constraint_names` order.
    #[getter]
    fn lam<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = &self.state.trajectory;
        rows(py, &t.lambda, t.constraint_names.len())
    }

    /// max |φ(q_k)| per knot (m).
    #[getter]
    fn loop_residual<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array1(py, &self.state.trajectory.loop_residual)
    }

    /// Joint order of `q`, `v`, `a`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.state.trajectory.joint_names.clone()
    }

    /// Column order of `u`.
    #[getter]
    fn actuator_names(&self) -> Vec<String> {
        self.state.trajectory.actuator_names.clone()
    }

    /// Column order of `lam`.
    #[getter]
    fn constraint_names(&self) -> Vec<String> {
        self.state.trajectory.constraint_names.clone()
    }

    /// The summary (`summary.json`) as a dict.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.state.summary)
    }

    /// The trajectory (`trajectory.json`) as a dict.
    #[getter]
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.state.trajectory)
    }

    /// Writes `trajectory.json`, `summary.json` and the SVG plots into `dir` (created if
    /// needed), as `sqp-solve solve --out DIR`.
    fn save(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        let problem = self.problem()?.clone();
        let (t, s) = (&self.state.trajectory, &self.state.summary);
        py.detach(|| write_solution(&dir, &problem, t, s)).map_err(to_py)
    }

    fn __repr__(&self) -> String {
        let s = &self.state.summary;
        format!(
            "Result({:?} {}: {} after {} iterations, objective {:.6e})",
            s.problem, s.variant, s.status, s.iterations, s.objective
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let state = serde_json::to_string(&self.state)
            .map_err(|e| value_error(format!("cannot pickle the result: {e}")))?;
        let f = py.import("hybrid_trajopt._core")?.getattr("_result_from_state")?;
        Ok((f, (state,)))
    }
}

/// Unpickles a [`SolveResult`] (its problem is resolved again only if `save` needs it).
#[pyfunction]
#[pyo3(name = "_result_from_state")]
pub fn result_from_state(state: &str) -> PyResult<SolveResult> {
    let state: ResultState = serde_json::from_str(state)
        .map_err(|e| value_error(format!("not a pickled Result: {e}")))?;
    Ok(SolveResult { state, problem: OnceLock::new() })
}

/// For the overhead benchmark (`python/bench_overhead.py`): reads, resolves and solves a problem
/// file through the Rust API alone (`ProblemFile::from_file`, `LiftProblem::from_file`,
/// `solve_problem` with default options), timed in Rust; returns `(seconds, objective)`.
#[pyfunction]
#[pyo3(name = "_rust_api_solve_seconds", signature = (path, model_dir=None))]
pub fn rust_api_solve_seconds(
    py: Python<'_>,
    path: PathBuf,
    model_dir: Option<PathBuf>,
) -> PyResult<(f64, f64)> {
    py.detach(|| -> Result<(f64, f64), hybrid_trajopt::Error> {
        let start = std::time::Instant::now();
        let file = ProblemFile::from_file(&path)?;
        let model_dir = Some(crate::problem::model_dir_or_default(model_dir));
        let options = ProblemOptions { model_dir, ..ProblemOptions::default() };
        let problem = LiftProblem::from_file(&file, &options)?;
        let r = solve_problem(problem, SolveOptions::default())?;
        Ok((start.elapsed().as_secs_f64(), r.summary.objective))
    })
    .map_err(to_py)
}
