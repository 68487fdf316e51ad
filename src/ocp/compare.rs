//! Full closed-loop model against the tree abstraction, in actuator space.
//!
//! The entry point here is [`compare_variants`]: it solves the problem on the full model and on the
//! tree abstraction with the `lower`, `middle` and `upper` limit sets, maps each tree solution into
//! actuator space (loops assembled at every knot, speeds through `G_A`, efforts by inverse
//! statics) and reports, per variant, whether the plan reaches the target and whether the real
//! actuators could execute it.

use super::problem::LiftProblem;
use super::sections::VariantKind;
use super::solution::Trajectory;
use super::solve::{solve_problem, OcpResult, SolveOptions};
use super::status::SolveStatus;
use crate::algorithms::map_independent_trajectory;
use crate::model::TreeLimitSet;
use crate::Error;
use nalgebra::DVector;
use serde::Serialize;

/// One row of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComparisonRow {
    /// `full`, `tree-lower`, `tree-middle` or `tree-upper`.
    pub variant: String,
    /// How the solve ended.
    pub status: SolveStatus,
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
    /// True when every actuator stays within its force and speed limits (1e-6 relative) and its
    /// stroke ([`STROKE_TOLERANCE`]).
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

/// Solves the four variants of `problem` (the full model and the tree abstraction with each
/// limit set, whatever `problem`'s own variant) and compares them in actuator space;
/// `make_options` gives the solve options of each variant.
pub fn compare_variants(
    problem: &LiftProblem,
    make_options: &dyn Fn(&LiftProblem) -> Result<SolveOptions, Error>,
) -> Result<Comparison, Error> {
    Ok(compare_variants_with_plans(problem, make_options)?.comparison)
}

/// A comparison with every variant's plan in the full model's actuator space, for the figures and
/// the recording of `sqp-solve compare`.
#[derive(Clone, Debug)]
pub struct ComparisonPlans {
    /// The table.
    pub comparison: Comparison,
    /// One plan per row of the table, in the same order (full first).
    pub plans: Vec<ActuatorPlan>,
    /// The full variant's problem: its `full_model` draws every plan.
    pub full_problem: LiftProblem,
}

/// [`compare_variants`], keeping each variant's plan in actuator space.
pub fn compare_variants_with_plans(
    problem: &LiftProblem,
    make_options: &dyn Fn(&LiftProblem) -> Result<SolveOptions, Error>,
) -> Result<ComparisonPlans, Error> {
    let mut rows = Vec::new();
    let mut plans = Vec::new();
    let full_problem = problem.with_variant(VariantKind::Full, TreeLimitSet::Upper)?;
    let variants = [
        (VariantKind::Full, TreeLimitSet::Upper),
        (VariantKind::Tree, TreeLimitSet::Lower),
        (VariantKind::Tree, TreeLimitSet::Middle),
        (VariantKind::Tree, TreeLimitSet::Upper),
    ];
    for (kind, set) in variants {
        let problem = match kind {
            VariantKind::Full => full_problem.clone(),
            VariantKind::Tree => problem.with_variant(kind, set)?,
        };
        let solve_options = make_options(&problem)?;
        let result = solve_problem(problem.clone(), solve_options)?;
        let plan = actuator_plan(&problem, &result.trajectory)?;
        rows.push(row_of_plan(&problem, &result, &plan, kind, set)?);
        plans.push(plan);
    }
    let comparison = Comparison { problem: problem.name.clone(), rows };
    Ok(ComparisonPlans { comparison, plans, full_problem })
}

/// Stroke violation of a plan in actuator space still counted as within the stroke (m): ten
/// times what the solvers meet a stroke bound to. The interior-point solver relaxes every bound
/// by `bound_relax_factor` x max(1, |bound|) (1e-8 m on a stroke bound below 1 m) and accepts
/// a constraint violation of `constr_viol_tol` (1e-8); its full-model plans end on active
/// stroke bounds 7e-9 to 1e-8 m outside them (measured on RH5 from 25.93 kg per hand on).
pub const STROKE_TOLERANCE: f64 = 1e-7;

/// The comparison row of one solved variant (`problem.variant`, `problem.tree_limits`): a tree
/// plan is mapped into actuator space through the full model's loop kinematics.
pub fn evaluate(problem: &LiftProblem, result: &OcpResult) -> Result<ComparisonRow, Error> {
    row(problem, result, problem.variant, problem.tree_limits)
}

/// A plan in the full model's actuator space: what the comparison, the figures and the recording
/// evaluate. For a tree plan, every knot is assembled on the full model (warm-started from the
/// previous knot), speeds are mapped through `G_A` and efforts by inverse statics.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorPlan {
    /// `full`, `tree-lower`, `tree-middle` or `tree-upper`.
    pub variant: String,
    /// Knot times (s), N + 1.
    pub t: Vec<f64>,
    /// Full-model configurations, one per knot (nq of the full model).
    pub q: Vec<DVector<f64>>,
    /// Actuator positions (joint values), one row per knot, columns the full model's
    /// [`crate::model::Model::active_joints`].
    pub positions: Vec<DVector<f64>>,
    /// Actuator speeds (m/s or rad/s), one row per knot.
    pub speeds: Vec<DVector<f64>>,
    /// Actuator efforts (N or N m), one row per interval.
    pub efforts: Vec<DVector<f64>>,
    /// max |φ(q_k)| of the full model per knot (m).
    pub loop_residual: Vec<f64>,
}

/// The label of a variant: `full` or `tree-<set>`.
pub fn variant_label(kind: VariantKind, set: TreeLimitSet) -> String {
    match kind {
        VariantKind::Full => "full".to_string(),
        VariantKind::Tree => format!("tree-{}", format!("{set:?}").to_lowercase()),
    }
}

/// The plan `traj` of `problem` in the full model's actuator space (see [`ActuatorPlan`]).
pub fn actuator_plan(problem: &LiftProblem, traj: &Trajectory) -> Result<ActuatorPlan, Error> {
    let full = problem.full_model();
    let variant = variant_label(problem.variant, problem.tree_limits);
    let rows = |x: &[Vec<f64>]| -> Vec<DVector<f64>> {
        x.iter().map(|r| DVector::from_column_slice(r)).collect()
    };
    match problem.variant {
        VariantKind::Full => {
            let act = full.active_joints();
            let pick = |x: &[Vec<f64>]| -> Vec<DVector<f64>> {
                x.iter()
                    .map(|r| DVector::from_iterator(act.len(), act.iter().map(|&j| r[j])))
                    .collect()
            };
            Ok(ActuatorPlan {
                variant,
                t: traj.t.clone(),
                q: rows(&traj.q),
                positions: pick(&traj.q),
                speeds: pick(&traj.v),
                efforts: rows(&traj.u),
                loop_residual: traj.loop_residual.clone(),
            })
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
            let mut loop_residual = Vec::with_capacity(m.q.len());
            for q in &m.q {
                loop_residual.push(if full.n_loop_rows() > 0 {
                    crate::algorithms::loop_residual(full, &mut data, q.as_slice())?.amax()
                } else {
                    0.0
                });
            }
            Ok(ActuatorPlan {
                variant,
                t: traj.t.clone(),
                q: m.q,
                positions: m.positions,
                speeds: m.speeds,
                efforts: m.efforts,
                loop_residual,
            })
        }
    }
}

fn row(
    problem: &LiftProblem,
    r: &OcpResult,
    kind: VariantKind,
    set: TreeLimitSet,
) -> Result<ComparisonRow, Error> {
    let plan = actuator_plan(problem, &r.trajectory)?;
    row_of_plan(problem, r, &plan, kind, set)
}

fn row_of_plan(
    problem: &LiftProblem,
    r: &OcpResult,
    plan: &ActuatorPlan,
    kind: VariantKind,
    set: TreeLimitSet,
) -> Result<ComparisonRow, Error> {
    let full = problem.full_model();
    let limits = problem.actuator_limits.as_ref();
    let (positions, speeds, efforts) = (&plan.positions, &plan.speeds, &plan.efforts);
    let loop_residual = match kind {
        VariantKind::Full => r.summary.loop_residual_max,
        VariantKind::Tree => plan.loop_residual.iter().copied().fold(0.0, f64::max),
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
        for v in speeds {
            let ratio = v[a].abs() / l.speed;
            if ratio > speed {
                speed = ratio;
                speed_act = name.clone();
            }
        }
        if l.linear {
            for p in positions {
                let len = p[a] + l.offset;
                stroke = stroke.max(l.position[0] - len).max(len - l.position[1]);
            }
        }
    }
    let target_error = r.summary.tracking_error.values().copied().fold(0.0, f64::max);
    let variant = variant_label(kind, set);
    Ok(ComparisonRow {
        variant,
        status: r.summary.status,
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
        executable: force <= 1.0 + 1e-6 && speed <= 1.0 + 1e-6 && stroke <= STROKE_TOLERANCE,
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
