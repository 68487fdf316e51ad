//! `hybrid_trajopt.Model`: a robot model and the rigid-body and loop-closure algorithms on it.
//!
//! The entry point here is [`Model::from_urdf`]. Every method converts its arguments, calls the
//! core algorithm (`hybrid_trajopt::algorithms`) on a fresh workspace and returns numpy
//! arrays; vectors indexed by joint follow [`Model::joint_names`] (the Rust model's order).

use crate::convert::{array1, from_python, matrix, vector};
use crate::errors::{to_py, value_error};
use hybrid_trajopt::algorithms as alg;
use hybrid_trajopt::io::problem_file::glob_match;
use hybrid_trajopt::model::tree::TreeJointKind;
use hybrid_trajopt::model::{Data, LoopDescription, Model as CoreModel, ModelOptions, Payload};
use nalgebra::DVector;
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

/// A robot model (URDF spanning tree + loop closures, locked joints, payloads).
#[pyclass(frozen, module = "hybrid_trajopt")]
pub struct Model {
    pub(crate) model: Arc<CoreModel>,
}

impl Model {
    /// Wraps a core model.
    pub(crate) fn wrap(model: CoreModel) -> Self {
        Self { model: Arc::new(model) }
    }

    /// A fresh workspace. One per call (allocating it costs microseconds): no lock is held while
    /// arguments and results cross into Python, so threads sharing a model cannot deadlock.
    fn data(&self) -> Data {
        self.model.create_data()
    }

    fn frame(&self, name: &str) -> PyResult<usize> {
        self.model.frame_index(name).map_err(to_py)
    }
}

/// The vectors of a state `(q, v, a)`.
fn state(
    q: &Bound<'_, PyAny>,
    v: &Bound<'_, PyAny>,
    a: &Bound<'_, PyAny>,
) -> PyResult<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    Ok((vector(q, "q")?, vector(v, "v")?, vector(a, "a")?))
}

/// `lock` of `Model.from_urdf`: `{joint: value}` (exact names), or names / shell patterns
/// (`*`, `?`) of joints locked at 0, as a problem file's `[model] lock`.
fn locked_joints(
    lock: Option<&Bound<'_, PyAny>>,
    tree: &hybrid_trajopt::model::KinematicTree,
) -> PyResult<BTreeMap<String, f64>> {
    let Some(lock) = lock else { return Ok(BTreeMap::new()) };
    if let Ok(values) = lock.extract::<BTreeMap<String, f64>>() {
        return Ok(values);
    }
    let patterns: Vec<String> = lock.extract().map_err(|_| {
        value_error("lock: expected a dict {joint: value} or a list of joint names or patterns")
    })?;
    let mut locked = BTreeMap::new();
    for pattern in &patterns {
        let hits: Vec<&str> = tree
            .joints
            .iter()
            .filter(|j| j.kind != TreeJointKind::Fixed && glob_match(pattern, &j.name))
            .map(|j| j.name.as_str())
            .collect();
        if hits.is_empty() {
            return Err(value_error(format!("lock: `{pattern}` matches no movable joint")));
        }
        for h in hits {
            locked.insert(h.to_string(), 0.0);
        }
    }
    Ok(locked)
}

#[pymethods]
impl Model {
    /// Loads a model from a URDF spanning tree, an optional loop description
    /// (`submechanisms.yml` or our `.loops.toml`), locked joints and payloads.
    #[staticmethod]
    #[pyo3(signature = (urdf, loops=None, lock=None, payloads=None, gravity=None))]
    fn from_urdf(
        urdf: PathBuf,
        loops: Option<PathBuf>,
        lock: Option<&Bound<'_, PyAny>>,
        payloads: Option<&Bound<'_, PyAny>>,
        gravity: Option<[f64; 3]>,
    ) -> PyResult<Self> {
        let tree = hybrid_trajopt::model::urdf::load_tree(&urdf).map_err(to_py)?;
        let description = loops.map(LoopDescription::from_file).transpose().map_err(to_py)?;
        let locked = locked_joints(lock, &tree)?;
        let payloads: Vec<Payload> = match payloads {
            Some(p) => from_python(p, "payloads")?,
            None => Vec::new(),
        };
        let defaults = ModelOptions::default();
        let options = ModelOptions {
            locked,
            payloads,
            gravity: gravity.unwrap_or(defaults.gravity),
            ..defaults
        };
        CoreModel::build(tree, description, options).map(Self::wrap).map_err(to_py)
    }

    /// Robot name (from the URDF).
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// Number of configuration coordinates (one per movable joint).
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    /// Number of velocity coordinates (equal to `nq`).
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// Movable joints in model order: the order of every joint-indexed vector.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names()
    }

    /// Frame (URDF link) names.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.clone()).collect()
    }

    /// Actuated joints (rows of `u`), in model order.
    #[getter]
    fn actuator_names(&self) -> Vec<String> {
        self.names(self.model.active_joints())
    }

    /// Independent joints (the coordinates `assemble` takes), in model order.
    #[getter]
    fn independent_names(&self) -> Vec<String> {
        self.names(self.model.independent_joints())
    }

    /// Rows of the loop residual: `"<loop>/<axis>"`.
    #[getter]
    fn constraint_names(&self) -> Vec<String> {
        self.model.constraint_names().to_vec()
    }

    /// Locked joints and their values (rad or m).
    #[getter]
    fn locked_joints(&self) -> BTreeMap<String, f64> {
        self.model.options().locked.clone()
    }

    /// Gravity in the base frame (m/s²).
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array1(py, self.model.gravity.as_slice())
    }

    /// Inverse dynamics τ = RNEA(q, v, a) (N m or N, nv), payloads and gravity included.
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
        v: Bound<'py, PyAny>,
        a: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (q, v, a) = state(&q, &v, &a)?;
        let mut data = self.data();
        let tau = alg::rnea(&self.model, &mut data, &q, &v, &a).map_err(to_py)?;
        array1(py, tau.as_slice())
    }

    /// Joint-space mass matrix M(q) (nv × nv, symmetric).
    fn crba<'py>(&self, py: Python<'py>, q: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let mut data = self.data();
        let m = alg::crba(&self.model, &mut data, &vector(&q, "q")?).map_err(to_py)?;
        matrix(py, m)
    }

    /// Analytical derivatives of RNEA: `(dtau_dq, dtau_dv)`, each nv × nv (row i = τ_i).
    #[allow(clippy::type_complexity)]
    fn rnea_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
        v: Bound<'py, PyAny>,
        a: Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (q, v, a) = state(&q, &v, &a)?;
        let mut data = self.data();
        alg::compute_rnea_derivatives(&self.model, &mut data, &q, &v, &a).map_err(to_py)?;
        Ok((matrix(py, &data.dtau_dq)?, matrix(py, &data.dtau_dv)?))
    }

    /// Placement of frame `name` in the base frame at `q`: the 4 × 4 homogeneous matrix
    /// `[[R, p], [0, 1]]` (p in m).
    fn frame_placement<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
        name: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let frame = self.frame(name)?;
        let mut data = self.data();
        alg::forward_kinematics(&self.model, &mut data, &vector(&q, "q")?).map_err(to_py)?;
        let m = alg::frame_placement(&self.model, &data, frame);
        let mut h = nalgebra::DMatrix::identity(4, 4);
        h.view_mut((0, 0), (3, 3)).copy_from(&m.rotation);
        h.view_mut((0, 3), (3, 1)).copy_from(&m.translation);
        matrix(py, &h)
    }

    /// Loop residual φ(q) (m), one row per `constraint_names` entry.
    fn loop_residual<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut data = self.data();
        let r = alg::loop_residual(&self.model, &mut data, &vector(&q, "q")?).map_err(to_py)?;
        array1(py, r.as_slice())
    }

    /// Loop Jacobian J_c(q) = ∂φ/∂q (rows × nv).
    fn loop_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut data = self.data();
        alg::compute_loop_jacobian(&self.model, &mut data, &vector(&q, "q")?).map_err(to_py)?;
        matrix(py, &data.loop_jacobian)
    }

    /// The configuration q (nq) with every loop closed and the independent joints at the given
    /// values (`{joint: value}`, others 0), by continuation from q = 0 (or Newton from
    /// `warm_start`).
    #[pyo3(signature = (independent, warm_start=None))]
    fn assemble<'py>(
        &self,
        py: Python<'py>,
        independent: BTreeMap<String, f64>,
        warm_start: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let qi = self.model.independent_from_map(&independent).map_err(to_py)?;
        let warm = warm_start.as_ref().map(|w| vector(w, "warm_start")).transpose()?;
        let mut data = self.data();
        let a = alg::assemble(
            &self.model,
            &mut data,
            &qi,
            warm.as_deref(),
            &alg::AssemblySettings::default(),
        )
        .map_err(to_py)?;
        array1(py, a.q.as_slice())
    }

    /// The velocity maps between independent joints and actuators at an assembled `q`.
    fn actuator_map(&self, q: Bound<'_, PyAny>) -> PyResult<ActuationMap> {
        let mut data = self.data();
        let map =
            alg::compute_actuation_map(&self.model, &mut data, &vector(&q, "q")?).map_err(to_py)?;
        Ok(ActuationMap { map, model: self.model.clone() })
    }

    /// A joint-space vector (nv) from `{joint: value}`; joints left out take `default`.
    #[pyo3(signature = (values, default=0.0))]
    fn vector<'py>(
        &self,
        py: Python<'py>,
        values: BTreeMap<String, f64>,
        default: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let x = self.model.vector_from_map(&values, default).map_err(to_py)?;
        array1(py, x.as_slice())
    }

    /// `{joint: value}` from a joint-space vector (nv).
    fn as_dict(&self, x: Bound<'_, PyAny>) -> PyResult<BTreeMap<String, f64>> {
        let x = vector(&x, "x")?;
        self.model.check_size("x", x.len()).map_err(to_py)?;
        Ok(self.model.map_from_vector(&DVector::from_vec(x)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Model({:?}: {} joints, {} actuators, {} independent, {} loop rows)",
            self.model.name,
            self.model.nv(),
            self.model.active_joints().len(),
            self.model.independent_joints().len(),
            self.model.n_loop_rows()
        )
    }
}

impl Model {
    fn names(&self, joints: &[usize]) -> Vec<String> {
        joints.iter().map(|&j| self.model.joints()[j].name.clone()).collect()
    }
}

/// The velocity maps at one configuration: `q̇ = G q̇_I` and `q̇_A = G_A q̇_I`.
#[pyclass(frozen, module = "hybrid_trajopt")]
pub struct ActuationMap {
    map: alg::ActuationMap,
    model: Arc<CoreModel>,
}

#[pymethods]
impl ActuationMap {
    /// `G` (nv × n_independent): joint velocities from independent-joint velocities.
    #[getter]
    fn g<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix(py, &self.map.g)
    }

    /// `G_A` (n_actuators × n_independent): actuator velocities from independent-joint
    /// velocities (the actuator Jacobian), rows in `Model.actuator_names` order.
    #[getter]
    fn g_act<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix(py, &self.map.g_act)
    }

    /// Independent-joint efforts produced by actuator efforts `u`: `G_Aᵀ u`.
    fn independent_efforts<'py>(
        &self,
        py: Python<'py>,
        u: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let u = vector(&u, "u")?;
        let na = self.map.g_act.nrows();
        if u.len() != na {
            return Err(to_py(hybrid_trajopt::Error::Dimension {
                what: "actuator efforts",
                expected: na,
                got: u.len(),
            }));
        }
        array1(py, self.map.independent_efforts(&DVector::from_vec(u)).as_slice())
    }

    /// Actuator efforts that produce independent-joint efforts `tau_i` (inverse statics).
    fn actuator_efforts<'py>(
        &self,
        py: Python<'py>,
        tau_i: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let tau = DVector::from_vec(vector(&tau_i, "tau_i")?);
        let u = self.map.actuator_efforts(&self.model, &tau).map_err(to_py)?;
        array1(py, u.as_slice())
    }
}
