//! `hybrid_trajopt.Problem`: a lift problem resolved against its model.
//!
//! The entry point here is [`Problem::from_file`]. A problem keeps the problem file it was
//! resolved from and the overrides applied to it (variant, intervals, model directory); the
//! study methods (`with_payload`, `with_target`, ...) edit a copy of that input and resolve it
//! again with the core's `LiftProblem::from_file`, so a variant is checked exactly like a
//! problem file (same errors). Pickling stores the input, not the resolved problem: a problem
//! sent to another process (`hybrid_trajopt.batch`) is resolved there from the same files.

use crate::convert::{array1, to_python};
use crate::errors::{to_py, value_error};
use crate::model::Model;
use hybrid_trajopt::io::problem_file::{ProblemFile, VariantKind};
use hybrid_trajopt::model::{Payload, TreeLimitSet};
use hybrid_trajopt::ocp::LiftProblem;
use hybrid_trajopt::ProblemOptions;
use pyo3::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

/// A lift problem: the problem file, its overrides, and the resolved problem.
#[pyclass(frozen, module = "hybrid_trajopt")]
pub struct Problem {
    pub(crate) input: ProblemInput,
    pub(crate) problem: Arc<LiftProblem>,
}

/// What a problem is resolved from; also its pickled state (as JSON).
#[derive(Clone, Serialize, Deserialize)]
pub(crate) struct ProblemInput {
    file: ProblemFile,
    /// `file.dir` and `file.path` (not serialized with the file).
    dir: PathBuf,
    path: PathBuf,
    variant: Option<VariantKind>,
    tree_limits: Option<TreeLimitSet>,
    model_dir: Option<PathBuf>,
    intervals: Option<usize>,
}

impl ProblemInput {
    /// The input of a freshly read problem file: no study changes yet.
    fn of_file(file: ProblemFile, model_dir: Option<PathBuf>) -> Self {
        ProblemInput {
            dir: file.dir.clone(),
            path: file.path.clone(),
            file,
            variant: None,
            tree_limits: None,
            model_dir,
            intervals: None,
        }
    }

    fn options(&self) -> ProblemOptions {
        ProblemOptions {
            variant: self.variant,
            tree_limits: self.tree_limits,
            model_dir: Some(model_dir_or_default(self.model_dir.clone())),
            intervals: self.intervals,
        }
    }

    /// A copy with `extra` entries over the file's `[solver]` table.
    pub(crate) fn with_solver_table(&self, extra: toml::Table) -> Self {
        let mut input = self.clone();
        input.file.solver.get_or_insert_with(toml::Table::new).extend(extra);
        input
    }

    pub(crate) fn resolve(mut self) -> PyResult<Problem> {
        self.file.dir = self.dir.clone();
        self.file.path = self.path.clone();
        let problem = LiftProblem::from_file(&self.file, &self.options()).map_err(to_py)?;
        Ok(Problem { input: self, problem: Arc::new(problem) })
    }
}

/// What `${RH5V2_DIR}` stands for: `model_dir`, else the environment variable RH5V2_DIR, else
/// `../shared/models/rh5v2` relative to the current directory (as `sqp-solve --model-dir`; the
/// core library takes the directory from its caller).
pub(crate) fn model_dir_or_default(model_dir: Option<PathBuf>) -> PathBuf {
    model_dir.or_else(|| std::env::var_os("RH5V2_DIR").map(PathBuf::from)).unwrap_or_else(|| {
        let default = PathBuf::from("../shared/models/rh5v2");
        std::env::current_dir().map_or_else(|_| default.clone(), |c| c.join(&default))
    })
}

/// A string option parsed as the core's serde enum (`full`/`tree`, `lower`/`middle`/`upper`),
/// with serde's message naming the accepted values.
fn parse_enum<T: serde::de::DeserializeOwned>(what: &str, value: &str) -> PyResult<T> {
    serde_json::from_value(serde_json::Value::String(value.to_string()))
        .map_err(|e| value_error(format!("{what}: {e}")))
}

#[pymethods]
impl Problem {
    /// Reads and resolves a problem file (TOML). `model_dir` is the directory that
    /// `${RH5V2_DIR}` stands for (default: the environment variable RH5V2_DIR, else
    /// `../shared/models/rh5v2`), as `sqp-solve --model-dir`.
    #[staticmethod]
    #[pyo3(signature = (path, model_dir=None))]
    fn from_file(path: PathBuf, model_dir: Option<PathBuf>) -> PyResult<Self> {
        let file = ProblemFile::from_file(&path).map_err(to_py)?;
        ProblemInput::of_file(file, model_dir).resolve()
    }

    /// Resolves a problem given as TOML text (the format of a problem file). Relative paths in
    /// it (URDF, loops, limits) are relative to `base_dir`; `model_dir` as in [`from_file`].
    #[staticmethod]
    #[pyo3(signature = (text, base_dir, model_dir=None))]
    fn from_toml(text: &str, base_dir: PathBuf, model_dir: Option<PathBuf>) -> PyResult<Self> {
        let file = ProblemFile::from_text(text, &base_dir).map_err(to_py)?;
        ProblemInput::of_file(file, model_dir).resolve()
    }

    /// Resolves a problem given as a dict with the sections of a problem file (`{"model":
    /// {...}, "horizon": {...}, "cost": {...}, ...}`, values as TOML would give them); the
    /// dict goes through the same reader and checks as [`from_toml`].
    #[staticmethod]
    #[pyo3(signature = (sections, base_dir, model_dir=None))]
    fn from_dict(
        py: Python<'_>,
        sections: &Bound<'_, PyAny>,
        base_dir: PathBuf,
        model_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        let json: String = py.import("json")?.call_method1("dumps", (sections,))?.extract()?;
        let value: toml::Table = serde_json::from_str(&json)
            .map_err(|e| value_error(format!("problem dict: not a table of sections: {e}")))?;
        let text = toml::to_string(&value)
            .map_err(|e| value_error(format!("problem dict: cannot be written as TOML: {e}")))?;
        Self::from_toml(&text, base_dir, model_dir)
    }

    /// The same problem with a payload of `mass` kg on `frame`: the mass of the payload already
    /// attached there (its offset kept unless `offset` is given), or a new point mass at
    /// `offset` (m, in the frame; default its origin). `mass = 0` removes the frame's payload.
    #[pyo3(signature = (frame, mass, offset=None))]
    fn with_payload(&self, frame: &str, mass: f64, offset: Option<[f64; 3]>) -> PyResult<Self> {
        let mut input = self.input.clone();
        let payloads = &mut input.file.model.payloads;
        match payloads.iter().position(|p| p.frame == frame) {
            Some(_) if mass == 0.0 => payloads.retain(|p| p.frame != frame),
            Some(i) => {
                payloads[i].mass = mass;
                if let Some(o) = offset {
                    payloads[i].offset = o;
                }
            }
            None if mass == 0.0 => {}
            None => payloads.push(Payload::point_mass(frame, mass, offset.unwrap_or([0.0; 3]))),
        }
        input.resolve()
    }

    /// The same problem with the target of the `[[cost.frame]]` term of `frame` at `xyz` (m, in
    /// the base frame).
    fn with_target(&self, frame: &str, xyz: [f64; 3]) -> PyResult<Self> {
        let mut input = self.input.clone();
        let frames = &mut input.file.cost.frame;
        let Some(term) = frames.iter_mut().find(|f| f.frame == frame) else {
            let tracked: Vec<&str> =
                self.input.file.cost.frame.iter().map(|f| f.frame.as_str()).collect();
            return Err(value_error(format!(
                "with_target: no [[cost.frame]] term tracks frame `{frame}` (tracked: {})",
                tracked.join(", ")
            )));
        };
        if xyz.iter().any(|x| !x.is_finite()) {
            return Err(value_error(format!("with_target: target {xyz:?} is not finite")));
        }
        term.target = xyz;
        input.resolve()
    }

    /// The same problem with `n` intervals over the same duration (as `sqp-solve --intervals`).
    fn with_intervals(&self, n: usize) -> PyResult<Self> {
        let mut input = self.input.clone();
        input.intervals = Some(n);
        input.resolve()
    }

    /// The same problem on another variant: `"full"` (closed loops, actuator limits) or
    /// `"tree"` (the tree abstraction with the `"lower"`, `"middle"` or `"upper"` joint-space
    /// limit set; default the file's).
    #[pyo3(signature = (kind, tree_limits=None))]
    fn with_variant(&self, kind: &str, tree_limits: Option<&str>) -> PyResult<Self> {
        let mut input = self.input.clone();
        input.variant = Some(parse_enum("variant", kind)?);
        if let Some(t) = tree_limits {
            input.tree_limits = Some(parse_enum("tree_limits", t)?);
        }
        input.resolve()
    }

    /// The same problem starting from other independent-joint values (`{joint: value}`, rad or
    /// m; others 0), assembled as the file's `[start] independent`.
    fn with_start(&self, independent: BTreeMap<String, f64>) -> PyResult<Self> {
        let mut input = self.input.clone();
        input.file.start.independent = independent;
        input.resolve()
    }

    /// Problem name.
    #[getter]
    fn name(&self) -> String {
        self.problem.name().to_string()
    }

    /// `"full"` or `"tree"`.
    #[getter]
    fn variant(&self) -> &'static str {
        match self.problem.variant() {
            VariantKind::Full => "full",
            VariantKind::Tree => "tree",
        }
    }

    /// The tree variant's limit set (`"lower"`, `"middle"`, `"upper"`); None for `full`.
    #[getter]
    fn tree_limits(&self) -> Option<&'static str> {
        (self.problem.variant() == VariantKind::Tree).then_some(match self.problem.tree_limits() {
            TreeLimitSet::Lower => "lower",
            TreeLimitSet::Middle => "middle",
            TreeLimitSet::Upper => "upper",
        })
    }

    /// Number of intervals N.
    #[getter]
    fn intervals(&self) -> usize {
        self.problem.intervals()
    }

    /// Interval length (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.problem.dt()
    }

    /// Duration T = N dt (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.problem.dt() * self.problem.intervals() as f64
    }

    /// The model the problem is solved on (the tree abstraction for the tree variant), with the
    /// problem's locked joints and payloads.
    #[getter]
    fn model(&self) -> Model {
        Model::wrap(self.problem.model().clone())
    }

    /// The full closed-loop model (the same as `model` for the full variant).
    #[getter]
    fn full_model(&self) -> Model {
        Model::wrap(self.problem.full_model().clone())
    }

    /// Start configuration (nq), assembled.
    #[getter]
    fn q0<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array1(py, self.problem.q0().as_slice())
    }

    /// Start velocity (nv).
    #[getter]
    fn v0<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array1(py, self.problem.v0().as_slice())
    }

    /// `{frame: [x, y, z]}`: the targets of the frame tracking terms (m, base frame).
    #[getter]
    fn targets(&self) -> BTreeMap<String, [f64; 3]> {
        self.problem.frames().iter().map(|f| (f.name.clone(), f.target.into())).collect()
    }

    /// The payloads: `[{"frame", "mass", "offset", ("inertia")}]` (kg, m).
    #[getter]
    fn payloads<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.problem.source().payloads)
    }

    /// The problem file's path.
    #[getter]
    fn path(&self) -> PathBuf {
        self.input.path.clone()
    }

    fn __repr__(&self) -> String {
        let p = &self.problem;
        format!(
            "Problem({:?}, variant={:?}, intervals={}, duration={} s, {} joints)",
            p.name(),
            self.variant(),
            p.intervals(),
            self.duration(),
            p.model().nv()
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let state = serde_json::to_string(&self.input)
            .map_err(|e| value_error(format!("cannot pickle the problem: {e}")))?;
        let f = py.import("hybrid_trajopt._core")?.getattr("_problem_from_state")?;
        Ok((f, (state,)))
    }
}

/// Unpickles a [`Problem`]: resolves its input again.
#[pyfunction]
#[pyo3(name = "_problem_from_state")]
pub fn problem_from_state(state: &str) -> PyResult<Problem> {
    let input: ProblemInput = serde_json::from_str(state)
        .map_err(|e| value_error(format!("not a pickled Problem: {e}")))?;
    input.resolve()
}
