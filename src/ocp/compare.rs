//! Full closed-loop model against the tree abstraction, in actuator space.
//!
//! The entry point here is [`compare_variants`]: it solves the problem on the full model and on the
//! tree abstraction with the `lower`, `middle` and `upper` limit sets, maps each tree solution into
//! actuator space (loops assembled at every knot, speeds through `G_A`, efforts by inverse
//! statics) and reports, per variant, whether the plan reaches the target and whether the real
//! actuators could execute it.

use super::problem::LiftProblem;
use super::solve::{solve_problem, OcpResult, SolveOptions};
use crate::algorithms::map_independent_trajectory;
use crate::io::problem_file::{ProblemFile, VariantKind};
use crate::model::TreeLimitSet;
use crate::Error;
use nalgebra::DVector;
use serde::Serialize;

/// One row of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComparisonRow {
    /// `full`, `tree-lower`, `tree-middle` or `tree-upper`.
    pub variant: String,
    /// Solver status.
    pub status: String,
    /// Objective.
    pub objective: f64,
    /// Largest final tracking error over the tracked frames (m).
    pub target_error: f64,
    /// max over knots and actuators of |u| / force limit (mapped into actuator space for the tree).
    pub max_force_ratio: f64,
    /// The actuator where `max_force_ratio` occurs.
    pub max_force_actuator: String,
    /// The interval where it occurs.
    pub max_force_knot: usize,
    /// max over knots and actuators of |v| / speed limit (mapped for the tree).
    pub max_speed_ratio: f64,
    /// The actuator where `max_speed_ratio` occurs.
    pub max_speed_actuator: String,
    /// Largest stroke violation of a linear actuator (m; 0 when within the stroke).
    pub max_stroke_violation: f64,
    /// Largest loop residual over the knots (m): of the solution (full) or of the assembled map
    /// (tree).
    pub loop_residual: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// Wall time (s).
    pub time_s: f64,
    /// True when every actuator stays within its force, speed and stroke limits (1e-6 relative).
    pub executable: bool,
}

/// The whole comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// Problem name.
    pub problem: String,
    /// One row per variant.
    pub rows: Vec<ComparisonRow>,
}

/// Solves the four variants of `file` and compares them in actuator space. `base` gives the
/// model directory and interval overrides; `settings` the solve options for every variant.
pub fn compare_variants(
    file: &ProblemFile,
    base: &super::ProblemOptions,
    make_options: &dyn Fn(&LiftProblem) -> Result<SolveOptions, Error>,
) -> Result<Comparison, Error> {
    let mut rows = Vec::new();
    let variants = [
        (VariantKind::Full, TreeLimitSet::Upper),
        (VariantKind::Tree, TreeLimitSet::Lower),
        (VariantKind::Tree, TreeLimitSet::Middle),
        (VariantKind::Tree, TreeLimitSet::Upper),
    ];
    let mut name = String::new();
    for (kind, set) in variants {
        let options =
            super::ProblemOptions { variant: Some(kind), tree_limits: Some(set), ..base.clone() };
        let problem = LiftProblem::from_file(file, &options)?;
        name = problem.name.clone();
        let solve_options = make_options(&problem)?;
        let result = solve_problem(problem.clone(), solve_options)?;
        rows.push(row(&problem, &result, kind, set)?);
    }
    Ok(Comparison { problem: name, rows })
}

/// The comparison row of one solved variant (`problem.variant`, `problem.tree_limits`): a tree
/// plan is mapped into actuator space through the full model's loop kinematics.
pub fn evaluate(problem: &LiftProblem, result: &OcpResult) -> Result<ComparisonRow, Error> {
    row(problem, result, problem.variant, problem.tree_limits)
}

/// Actuator positions and speeds per knot, efforts per interval, and the largest loop residual.
type ActuatorSeries = (Vec<DVector<f64>>, Vec<DVector<f64>>, Vec<DVector<f64>>, f64);

fn row(
    problem: &LiftProblem,
    r: &OcpResult,
    kind: VariantKind,
    set: TreeLimitSet,
) -> Result<ComparisonRow, Error> {
    let full = &problem.full_model;
    let limits = problem.actuator_limits.as_ref();
    let traj = &r.trajectory;
    // Actuator positions, speeds (per knot) and efforts (per interval) of the full model.
    let (positions, speeds, efforts, loop_residual): ActuatorSeries = match kind {
        VariantKind::Full => {
            let act = full.active_joints();
            let pos = traj
                .q
                .iter()
                .map(|q| DVector::from_iterator(act.len(), act.iter().map(|&j| q[j])))
                .collect();
            let spd = traj
                .v
                .iter()
                .map(|v| DVector::from_iterator(act.len(), act.iter().map(|&j| v[j])))
                .collect();
            let eff = traj.u.iter().map(|u| DVector::from_column_slice(u)).collect();
            (pos, spd, eff, r.summary.loop_residual_max)
        }
        VariantKind::Tree => {
            // Tree joints are the full model's independent joints, by name.
            let idx: Vec<usize> = full
                .independent_joints()
                .iter()
                .map(|&j| problem.model.joint_index(&full.joints()[j].name))
                .collect::<Result<_, _>>()?;
            let pick = |rows: &[Vec<f64>]| -> Vec<DVector<f64>> {
                rows.iter()
                    .map(|x| DVector::from_iterator(idx.len(), idx.iter().map(|&i| x[i])))
                    .collect()
            };
            let m =
                map_independent_trajectory(full, &pick(&traj.q), &pick(&traj.v), &pick(&traj.u))?;
            let mut data = full.create_data();
            let mut res = 0.0f64;
            for q in &m.q {
                if full.n_loop_rows() > 0 {
                    res = res.max(
                        crate::algorithms::loop_residual(full, &mut data, q.as_slice())?.amax(),
                    );
                }
            }
            (m.positions, m.speeds, m.efforts, res)
        }
    };
    let (mut force, mut force_act, mut force_knot) = (0.0f64, String::new(), 0usize);
    let (mut speed, mut speed_act) = (0.0f64, String::new());
    let mut stroke = 0.0f64;
    for (a, &j) in full.active_joints().iter().enumerate() {
        let Some(l) = limits.and_then(|l| l.actuator(j)) else { continue };
        let name = &full.joints()[j].name;
        for (k, u) in efforts.iter().enumerate() {
            let ratio = u[a].abs() / l.effort;
            if ratio > force {
                force = ratio;
                force_act = name.clone();
                force_knot = k;
            }
        }
        for v in &speeds {
            let ratio = v[a].abs() / l.speed;
            if ratio > speed {
                speed = ratio;
                speed_act = name.clone();
            }
        }
        if l.linear {
            for p in &positions {
                let len = p[a] + l.offset;
                stroke = stroke.max(l.position[0] - len).max(len - l.position[1]);
            }
        }
    }
    let target_error = r.summary.tracking_error.values().copied().fold(0.0, f64::max);
    let variant = match kind {
        VariantKind::Full => "full".to_string(),
        VariantKind::Tree => format!("tree-{}", format!("{set:?}").to_lowercase()),
    };
    Ok(ComparisonRow {
        variant,
        status: r.summary.status.clone(),
        objective: r.summary.objective,
        target_error,
        max_force_ratio: force,
        max_force_actuator: force_act,
        max_force_knot: force_knot,
        max_speed_ratio: speed,
        max_speed_actuator: speed_act,
        max_stroke_violation: stroke.max(0.0),
        loop_residual,
        iterations: r.summary.iterations,
        time_s: r.summary.wall_time_s,
        executable: force <= 1.0 + 1e-6 && speed <= 1.0 + 1e-6 && stroke <= 1e-9,
    })
}

impl Comparison {
    /// The table as Markdown.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Comparison for `{}` (tree plans mapped into actuator space through the loop kinematics)\n\n\
             | variant | status | objective | target error (mm) | max force / limit | max speed / limit | stroke violation (mm) | loop residual (m) | executable | iterations | time (s) |\n\
             |---|---|---|---|---|---|---|---|---|---|---|\n",
            self.problem
        );
        for r in &self.rows {
            s += &format!(
                "| {} | {} | {:.6} | {:.3} | {:.3} ({} @ {}) | {:.3} ({}) | {:.2} | {:.1e} | {} | {} | {:.2} |\n",
                r.variant,
                r.status,
                r.objective,
                r.target_error * 1000.0,
                r.max_force_ratio,
                r.max_force_actuator,
                r.max_force_knot,
                r.max_speed_ratio,
                r.max_speed_actuator,
                r.max_stroke_violation * 1000.0,
                r.loop_residual,
                if r.executable { "yes" } else { "no" },
                r.iterations,
                r.time_s
            );
        }
        s
    }
}
