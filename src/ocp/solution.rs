//! A solved trajectory and its summary: what `sqp-solve solve --out DIR` writes.
//!
//! The entry point here is [`Trajectory::from_solution`]; [`Summary::new`] evaluates the checks
//! (constraint violation by kind, tracking errors, actuator usage against limits).

use super::layout::Layout;
use super::problem::{LiftProblem, ModelSource};
use super::sections::VariantKind;
use super::status::{SolveStatus, SolverStats};
use crate::algorithms::{forward_kinematics, frame_placement, loop_residual, rnea};
use crate::model::TreeLimitSet;
use crate::Error;
use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Bounds actually imposed, by name: `[lower, upper]` (an infinite side is written as `null`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct ImposedLimits {
    /// Joint position bounds (rad or m) of bounded joints.
    pub position: BTreeMap<String, [f64; 2]>,
    /// Joint velocity bounds of bounded joints.
    pub velocity: BTreeMap<String, [f64; 2]>,
    /// Effort bounds of bounded actuators (N or N m).
    pub effort: BTreeMap<String, [f64; 2]>,
}

/// The trajectory file (`trajectory.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Problem name.
    pub problem: String,
    /// How the solve that produced it ended (`solved`, `acceptable_solved`, `max_iterations`,
    /// ...); `None` (`null`) when not solved yet, or read from a file that does not say.
    #[serde(default)]
    pub status: Option<SolveStatus>,
    /// `full` or `tree`.
    pub variant: String,
    /// The joint-space limit set of the tree variant (absent for `full`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tree_limits: Option<TreeLimitSet>,
    /// Interval length (s).
    pub dt: f64,
    /// Knot times (s), N + 1.
    pub t: Vec<f64>,
    /// Joint order of `q`, `v`, `a`.
    pub joint_names: Vec<String>,
    /// Positions, one row per knot.
    pub q: Vec<Vec<f64>>,
    /// Velocities, one row per knot.
    pub v: Vec<Vec<f64>>,
    /// Accelerations, one row per interval.
    pub a: Vec<Vec<f64>>,
    /// Actuator efforts, one row per interval, in `actuator_names` order.
    pub u: Vec<Vec<f64>>,
    /// Loop-closure forces, one row per interval, in `constraint_names` order.
    pub lambda: Vec<Vec<f64>>,
    /// Actuated joints.
    pub actuator_names: Vec<String>,
    /// Loop-closure rows.
    pub constraint_names: Vec<String>,
    /// max |φ(q_k)| per knot (m).
    pub loop_residual: Vec<f64>,
    /// How the model was built.
    pub model: ModelSourceOut,
    /// Bounds imposed on this problem.
    pub limits: ImposedLimits,
    /// Objective value.
    pub objective: f64,
    /// The unit of every field ([`super::units::trajectory_units`]).
    #[serde(default)]
    pub units: BTreeMap<String, String>,
}

/// The `model` entry of a trajectory file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelSourceOut {
    /// Absolute URDF path.
    pub urdf: String,
    /// Absolute loop-file path, or null.
    pub loops: Option<String>,
    /// Locked joints and values.
    pub locked_joints: BTreeMap<String, f64>,
    /// Payloads.
    pub payloads: Vec<crate::model::Payload>,
    /// Gravity.
    pub gravity: [f64; 3],
    /// Absolute path of the problem file, if known (read by `sqp-solve view`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub problem_file: Option<String>,
    /// The model directory (`--model-dir`) the problem file was resolved with, if one was given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_dir: Option<String>,
}

impl From<&ModelSource> for ModelSourceOut {
    fn from(s: &ModelSource) -> Self {
        Self {
            urdf: s.urdf.clone(),
            loops: s.loops.clone(),
            locked_joints: s.locked_joints.clone(),
            payloads: s.payloads.clone(),
            gravity: s.gravity,
            problem_file: s.problem_file.clone(),
            model_dir: s.model_dir.clone(),
        }
    }
}

fn row(x: &[f64]) -> Vec<f64> {
    x.to_vec()
}

impl Trajectory {
    /// The trajectory of NLP solution `x` with objective `objective`, from a solve that ended
    /// with `status`.
    pub fn from_solution(
        problem: &LiftProblem,
        x: &[f64],
        objective: f64,
        status: SolveStatus,
    ) -> Result<Self, Error> {
        let model = &problem.model;
        let l = Layout::new(model, problem.intervals);
        let n = l.n;
        let mut q = vec![row(problem.q0.as_slice())];
        let mut v = vec![row(problem.v0.as_slice())];
        let (mut a, mut u, mut lambda) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..n {
            a.push(row(&x[l.a(k)..l.a(k) + l.nv]));
            u.push(row(&x[l.u(k)..l.u(k) + l.na]));
            lambda.push(row(&x[l.lambda(k)..l.lambda(k) + l.nc]));
            q.push(row(&x[l.q(k + 1)..l.q(k + 1) + l.nv]));
            v.push(row(&x[l.v(k + 1)..l.v(k + 1) + l.nv]));
        }
        let mut data = model.create_data();
        let mut loop_res = Vec::with_capacity(n + 1);
        for qk in &q {
            let r = if l.nc > 0 { loop_residual(model, &mut data, qk)?.amax() } else { 0.0 };
            loop_res.push(r);
        }
        let names = |idx: &[usize]| -> Vec<String> {
            idx.iter().map(|&j| model.joints()[j].name.clone()).collect()
        };
        let b = &problem.bounds;
        let mut limits = ImposedLimits::default();
        for (j, joint) in model.joints().iter().enumerate() {
            if b.q_lower[j].is_finite() || b.q_upper[j].is_finite() {
                limits.position.insert(joint.name.clone(), [b.q_lower[j], b.q_upper[j]]);
            }
            if b.v_lower[j].is_finite() || b.v_upper[j].is_finite() {
                limits.velocity.insert(joint.name.clone(), [b.v_lower[j], b.v_upper[j]]);
            }
        }
        for (a_i, &j) in model.active_joints().iter().enumerate() {
            if b.u_lower[a_i].is_finite() || b.u_upper[a_i].is_finite() {
                limits
                    .effort
                    .insert(model.joints()[j].name.clone(), [b.u_lower[a_i], b.u_upper[a_i]]);
            }
        }
        Ok(Trajectory {
            problem: problem.name.clone(),
            status: Some(status),
            variant: match problem.variant {
                VariantKind::Full => "full".into(),
                VariantKind::Tree => "tree".into(),
            },
            tree_limits: (problem.variant == VariantKind::Tree).then_some(problem.tree_limits),
            dt: problem.dt,
            t: (0..=n).map(|k| k as f64 * problem.dt).collect(),
            joint_names: model.joint_names(),
            q,
            v,
            a,
            u,
            lambda,
            actuator_names: names(model.active_joints()),
            constraint_names: model.constraint_names().to_vec(),
            loop_residual: loop_res,
            model: (&problem.source).into(),
            limits,
            objective,
            units: super::units::trajectory_units(),
        })
    }
}

/// Usage of one actuator against its limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActuatorUsage {
    /// Actuator (joint) name.
    pub name: String,
    /// max |u| (N or N m).
    pub max_effort: f64,
    /// max |u| / limit (null if unlimited).
    pub effort_ratio: Option<f64>,
    /// Intervals where |u| is at its limit (within 1e-6 relative).
    pub effort_active_knots: Vec<usize>,
    /// max |v| (m/s or rad/s).
    pub max_speed: f64,
    /// max |v| / limit (null if unlimited).
    pub speed_ratio: Option<f64>,
    /// Knots where |v| is at its limit.
    pub speed_active_knots: Vec<usize>,
    /// `[min, max]` of the position over the trajectory (joint value; actuator length for
    /// linear actuators with a known offset).
    pub position_range: [f64; 2],
    /// Position limits `[lower, upper]` in the same convention, if bounded.
    pub position_limits: Option<[f64; 2]>,
}

/// The summary file (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Problem name.
    pub problem: String,
    /// `full` or `tree`.
    pub variant: String,
    /// The joint-space limit set of the tree variant (absent for `full`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tree_limits: Option<TreeLimitSet>,
    /// How the solve ended (`solved`, `acceptable_solved`, `max_iterations`, ...).
    pub status: SolveStatus,
    /// Solver iterations.
    pub iterations: usize,
    /// Wall time of the solve (s).
    pub wall_time_s: f64,
    /// Objective.
    pub objective: f64,
    /// Max violation by constraint kind: `dynamics` (N or N m), `integration`, `loop` (m).
    pub constraint_violation: BTreeMap<String, f64>,
    /// Final position error per tracked frame (m).
    pub tracking_error: BTreeMap<String, f64>,
    /// Per actuator: usage against limits.
    pub actuators: Vec<ActuatorUsage>,
    /// max_k max |φ(q_k)| (m).
    pub loop_residual_max: f64,
    /// Solver statistics (timing split, QP iterations...).
    pub solver: SolverStats,
    /// Largest final distance of a tracked frame from its target that is not warned about (m).
    /// Default [`DEFAULT_TARGET_TOLERANCE`].
    #[serde(default = "default_target_tolerance")]
    pub target_tolerance: f64,
    /// What the user should know although the status may say `solved`: each tracked frame that
    /// ends farther than `target_tolerance` from its target ("target not reached").
    #[serde(default)]
    pub warnings: Vec<String>,
    /// The unit of every field ([`super::units::summary_units`]).
    #[serde(default)]
    pub units: BTreeMap<String, String>,
}

/// Default of [`Summary::target_tolerance`]: 5 mm.
pub const DEFAULT_TARGET_TOLERANCE: f64 = 0.005;

fn default_target_tolerance() -> f64 {
    DEFAULT_TARGET_TOLERANCE
}

/// The largest residual of each constraint family over the plan: `dynamics` (inverse dynamics
/// with the efforts and loop forces, N or N m), `integration` (the semi-implicit Euler steps, m,
/// rad, m/s or rad/s) and `loop` (the loop closures, m).
fn constraint_violation(
    problem: &LiftProblem,
    traj: &Trajectory,
    data: &mut crate::model::Data,
) -> Result<BTreeMap<String, f64>, Error> {
    let model = &problem.model;
    let dt = problem.dt;
    let (mut dyn_max, mut int_max) = (0.0f64, 0.0f64);
    for k in 0..problem.intervals {
        let tau = rnea(model, data, &traj.q[k], &traj.v[k], &traj.a[k])?.clone();
        let mut r = tau;
        for (a, &j) in model.active_joints().iter().enumerate() {
            r[j] -= traj.u[k][a];
        }
        if model.n_loop_rows() > 0 {
            crate::algorithms::compute_loop_jacobian(model, data, &traj.q[k])?;
            r -= data.loop_jacobian.tr_mul(&DVector::from_column_slice(&traj.lambda[k]));
        }
        dyn_max = dyn_max.max(r.amax());
        for i in 0..model.nv() {
            let rv = traj.v[k + 1][i] - traj.v[k][i] - dt * traj.a[k][i];
            let rq = traj.q[k + 1][i] - traj.q[k][i] - dt * traj.v[k + 1][i];
            int_max = int_max.max(rv.abs()).max(rq.abs());
        }
    }
    let loop_max = traj.loop_residual.iter().copied().fold(0.0, f64::max);
    let mut out = BTreeMap::new();
    out.insert("dynamics".to_string(), dyn_max);
    out.insert("integration".to_string(), int_max);
    out.insert("loop".to_string(), loop_max);
    Ok(out)
}

/// Each tracked frame's distance from its target at the last knot (m).
fn tracking_error(
    problem: &LiftProblem,
    traj: &Trajectory,
    data: &mut crate::model::Data,
) -> Result<BTreeMap<String, f64>, Error> {
    let model = &problem.model;
    forward_kinematics(model, data, &traj.q[problem.intervals])?;
    Ok(problem
        .frames
        .iter()
        .map(|f| {
            (f.name.clone(), (frame_placement(model, data, f.frame).translation - f.target).norm())
        })
        .collect())
}

/// The usage of actuator `a` (active joint `j`) over the plan against the problem's bounds.
fn actuator_usage(problem: &LiftProblem, traj: &Trajectory, a: usize, j: usize) -> ActuatorUsage {
    let model = &problem.model;
    let b = &problem.bounds;
    let active_at = |vals: &[f64], lim: f64| -> Vec<usize> {
        vals.iter()
            .enumerate()
            .filter(|(_, x)| x.abs() >= lim * (1.0 - 1e-6))
            .map(|(k, _)| k)
            .collect()
    };
    let us: Vec<f64> = traj.u.iter().map(|r| r[a]).collect();
    let vs: Vec<f64> = traj.v.iter().map(|r| r[j]).collect();
    let ulim = b.u_upper[a].min(-b.u_lower[a]);
    let vlim = b.v_upper[j].min(-b.v_lower[j]);
    let max_effort = us.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let max_speed = vs.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let offset = problem
        .actuator_limits
        .as_ref()
        .and_then(|l| l.actuator(problem.full_model().joint_index(&model.joints()[j].name).ok()?))
        .filter(|l| l.linear && problem.variant == VariantKind::Full)
        .map_or(0.0, |l| l.offset);
    let qs: Vec<f64> = traj.q.iter().map(|r| r[j] + offset).collect();
    let position_range = [
        qs.iter().copied().fold(f64::INFINITY, f64::min),
        qs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    ];
    let position_limits = (b.q_lower[j].is_finite() || b.q_upper[j].is_finite())
        .then(|| [b.q_lower[j] + offset, b.q_upper[j] + offset]);
    ActuatorUsage {
        name: model.joints()[j].name.clone(),
        max_effort,
        effort_ratio: ulim.is_finite().then(|| max_effort / ulim),
        effort_active_knots: if ulim.is_finite() { active_at(&us, ulim) } else { vec![] },
        max_speed,
        speed_ratio: vlim.is_finite().then(|| max_speed / vlim),
        speed_active_knots: if vlim.is_finite() { active_at(&vs, vlim) } else { vec![] },
        position_range,
        position_limits,
    }
}

impl Summary {
    /// Evaluates a trajectory's checks. `status`, `iterations`, `wall_time_s` and `solver` come
    /// from the solver.
    pub fn new(
        problem: &LiftProblem,
        traj: &Trajectory,
        status: SolveStatus,
        iterations: usize,
        wall_time_s: f64,
        solver: SolverStats,
    ) -> Result<Self, Error> {
        let mut data = problem.model.create_data();
        let constraint_violation = constraint_violation(problem, traj, &mut data)?;
        let loop_max = constraint_violation["loop"];
        let tracking_error = tracking_error(problem, traj, &mut data)?;
        let actuators = problem
            .model
            .active_joints()
            .iter()
            .enumerate()
            .map(|(a, &j)| actuator_usage(problem, traj, a, j))
            .collect();
        Ok(Summary {
            problem: problem.name.clone(),
            variant: traj.variant.clone(),
            tree_limits: traj.tree_limits,
            status,
            iterations,
            wall_time_s,
            objective: traj.objective,
            constraint_violation,
            tracking_error,
            actuators,
            loop_residual_max: loop_max,
            solver,
            target_tolerance: DEFAULT_TARGET_TOLERANCE,
            warnings: Vec::new(),
            units: super::units::summary_units(),
        }
        .with_target_tolerance(DEFAULT_TARGET_TOLERANCE))
    }

    /// Sets [`Summary::target_tolerance`] (m) and the "target not reached" warnings with it: one
    /// per tracked frame whose final distance from its target exceeds the tolerance.
    pub fn with_target_tolerance(mut self, tolerance: f64) -> Self {
        self.target_tolerance = tolerance;
        self.warnings.retain(|w| !w.starts_with(TARGET_NOT_REACHED));
        for (frame, &e) in &self.tracking_error {
            if e > tolerance || e.is_nan() {
                self.warnings.push(format!(
                    "{TARGET_NOT_REACHED}: `{frame}` ends {:.1} mm from its target (tolerance \
                     {:.1} mm)",
                    e * 1000.0,
                    tolerance * 1000.0
                ));
            }
        }
        self
    }
}

/// How the warnings of [`Summary::with_target_tolerance`] begin.
pub const TARGET_NOT_REACHED: &str = "target not reached";
