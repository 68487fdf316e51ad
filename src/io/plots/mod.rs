//! SVG figures of a plan: actuator efforts and speeds against their limits (one column per
//! actuator group: torso, left arm, right arm), tracked frames against their targets, the loop
//! residual, the robot's poses (the paper's Figs. 6/8) and, for a comparison, the elbow forces of
//! every plan against the force limit (the paper's Fig. 9).
//!
//! The entry point here is [`write_plots`] (every solve) and [`write_compare_plots`] (`compare`).
//! Figures are built as [`chart::Figure`]s (round 1-2-5 ticks from [`axis`], units on the axes,
//! one legend above the panels) or drawn directly ([`poses`]); every curve carries its data in
//! `data-` attributes.

pub mod axis;
pub mod chart;
pub mod elbow;
pub mod poses;
mod svg;

use crate::io::groups::actuator_groups;
use crate::model::{JointKind, Model};
use crate::ocp::{ActuatorPlan, LiftProblem, Trajectory};
use chart::{data_style, Column, Figure, Panel, Role, Series, LIMIT, TARGET};
use std::path::Path;

/// Panel size of the time-series figures (px).
const PANEL: (f64, f64) = (330.0, 175.0);

/// Effort unit of a joint: N (prismatic) or N m (revolute).
pub fn effort_unit(model: &Model, joint: usize) -> &'static str {
    match model.joints()[joint].kind {
        JointKind::Prismatic => "N",
        JointKind::Revolute => "N m",
    }
}

/// Speed unit of a joint: m/s or rad/s.
pub fn speed_unit(model: &Model, joint: usize) -> &'static str {
    match model.joints()[joint].kind {
        JointKind::Prismatic => "m/s",
        JointKind::Revolute => "rad/s",
    }
}

/// A label of the plan for titles: `rh5_lift_15kg (full)`.
fn plan_title(traj: &Trajectory) -> String {
    match traj.tree_limits {
        Some(set) => {
            format!("{} (tree, {} limits)", traj.problem, format!("{set:?}").to_lowercase())
        }
        None => format!("{} ({})", traj.problem, traj.variant),
    }
}

/// What one actuator panel shows: the quantity per actuator and its bounds.
struct ActuatorQuantity<'a> {
    /// Legend label of the data curve.
    label: &'a str,
    /// Symbol on the ordinate (`u`, `v`).
    symbol: &'a str,
    /// Abscissae (s).
    t: &'a [f64],
    /// Value of actuator `a` (index into `active_joints`) at sample `k`.
    value: &'a dyn Fn(usize, usize) -> f64,
    /// `[lower, upper]` bounds of actuator `a`.
    bounds: &'a dyn Fn(usize) -> (f64, f64),
    /// Unit of actuator `a`'s joint.
    unit: &'a dyn Fn(usize) -> &'static str,
}

/// One column per actuator group, one panel per actuator.
fn actuator_figure(title: String, model: &Model, q: &ActuatorQuantity) -> Figure {
    let active = model.active_joints();
    let columns = actuator_groups(model)
        .into_iter()
        .map(|g| Column {
            title: g.name,
            panels: g
                .actuators
                .iter()
                .map(|&a| {
                    let mut series = vec![Series {
                        label: q.label.into(),
                        role: Role::Data,
                        x: q.t.to_vec(),
                        y: (0..q.t.len()).map(|k| (q.value)(a, k)).collect(),
                        style: data_style(0),
                    }];
                    let (lo, hi) = (q.bounds)(a);
                    series.extend(Series::constant("limit", Role::Limit, q.t, hi, LIMIT));
                    series.extend(Series::constant("limit", Role::Limit, q.t, lo, LIMIT));
                    Panel {
                        title: model.joints()[active[a]].name.clone(),
                        y_label: format!("{} ({})", q.symbol, (q.unit)(a)),
                        series,
                        ..Panel::default()
                    }
                })
                .collect(),
        })
        .collect();
    Figure {
        title,
        x_label: "t (s)".into(),
        legend: vec![(q.label.into(), data_style(0)), ("limit".into(), LIMIT)],
        columns,
        panel_size: PANEL,
    }
}

/// `actuator_efforts.svg`: every actuator's effort per interval against its bounds.
pub fn efforts_figure(problem: &LiftProblem, traj: &Trajectory) -> Figure {
    let model = &problem.model;
    let b = &problem.bounds;
    let active = model.active_joints();
    let t = &traj.t[..traj.u.len()];
    actuator_figure(
        format!("{}: actuator efforts", plan_title(traj)),
        model,
        &ActuatorQuantity {
            label: "effort u",
            symbol: "u",
            t,
            value: &|a, k| traj.u[k][a],
            bounds: &|a| (b.u_lower[a], b.u_upper[a]),
            unit: &|a| effort_unit(model, active[a]),
        },
    )
}

/// `actuator_speeds.svg`: every actuator's speed per knot against its bounds.
pub fn speeds_figure(problem: &LiftProblem, traj: &Trajectory) -> Figure {
    let model = &problem.model;
    let b = &problem.bounds;
    let active = model.active_joints();
    actuator_figure(
        format!("{}: actuator speeds", plan_title(traj)),
        model,
        &ActuatorQuantity {
            label: "speed v",
            symbol: "v",
            t: &traj.t,
            value: &|a, k| traj.v[k][active[a]],
            bounds: &|a| (b.v_lower[active[a]], b.v_upper[active[a]]),
            unit: &|a| speed_unit(model, active[a]),
        },
    )
}

/// `tracking.svg`: one column per tracked frame, its x, y, z (m) against the target.
pub fn tracking_figure(problem: &LiftProblem, traj: &Trajectory) -> Figure {
    let model = &problem.model;
    let mut data = model.create_data();
    let columns = problem
        .frames
        .iter()
        .map(|f| {
            let mut p: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(traj.q.len())).collect();
            for q in &traj.q {
                let x = match crate::algorithms::forward_kinematics(model, &mut data, q) {
                    Ok(()) => crate::algorithms::frame_placement(model, &data, f.frame).translation,
                    Err(_) => nalgebra::Vector3::repeat(f64::NAN),
                };
                for (c, pc) in p.iter_mut().enumerate() {
                    pc.push(x[c]);
                }
            }
            let panels = ["x", "y", "z"]
                .iter()
                .zip(p)
                .enumerate()
                .map(|(c, (axis, y))| {
                    let mut series = vec![Series {
                        label: "position".into(),
                        role: Role::Data,
                        x: traj.t.clone(),
                        y,
                        style: data_style(0),
                    }];
                    series.extend(Series::constant(
                        "target",
                        Role::Target,
                        &traj.t,
                        f.target[c],
                        TARGET,
                    ));
                    Panel {
                        title: format!("{} {axis}", f.name),
                        y_label: format!("{axis} (m)"),
                        series,
                        ..Panel::default()
                    }
                })
                .collect();
            Column { title: f.name.clone(), panels }
        })
        .collect();
    Figure {
        title: format!("{}: tracked frames (base frame)", plan_title(traj)),
        x_label: "t (s)".into(),
        legend: vec![("position".into(), data_style(0)), ("target".into(), TARGET)],
        columns,
        panel_size: PANEL,
    }
}

/// `loop_residual.svg`: max |φ(q_k)| per knot (m), log scale.
pub fn loop_residual_figure(traj: &Trajectory) -> Figure {
    let residual = Series {
        label: "loop residual".into(),
        role: Role::Data,
        x: traj.t.clone(),
        y: traj.loop_residual.clone(),
        style: data_style(0),
    };
    Figure {
        title: format!("{}: loop-closure residual", plan_title(traj)),
        x_label: "t (s)".into(),
        legend: vec![("max |φ(q_k)| over the loop rows".into(), data_style(0))],
        columns: vec![Column {
            title: String::new(),
            panels: vec![Panel {
                title: "loop residual".into(),
                y_label: "|φ| (m)".into(),
                series: vec![residual],
                log_y: true,
                ..Panel::default()
            }],
        }],
        panel_size: (520.0, 260.0),
    }
}

fn write(dir: &Path, name: &str, svg: &str) -> std::io::Result<()> {
    std::fs::write(dir.join(name), svg)
}

/// Writes `actuator_efforts.svg`, `actuator_speeds.svg`, `tracking.svg` and `loop_residual.svg`
/// into `dir`.
pub fn write_plots(dir: &Path, problem: &LiftProblem, traj: &Trajectory) -> std::io::Result<()> {
    write(dir, "actuator_efforts.svg", &efforts_figure(problem, traj).to_svg())?;
    write(dir, "actuator_speeds.svg", &speeds_figure(problem, traj).to_svg())?;
    write(dir, "tracking.svg", &tracking_figure(problem, traj).to_svg())?;
    write(dir, "loop_residual.svg", &loop_residual_figure(traj).to_svg())?;
    Ok(())
}

/// Writes `poses.svg` into `dir`: `plan` is `traj` in the full model's actuator space (see
/// [`crate::ocp::actuator_plan`]), so the poses are drawn on the full model, with its loops.
pub fn write_poses(
    dir: &Path,
    problem: &LiftProblem,
    traj: &Trajectory,
    plan: &ActuatorPlan,
) -> std::io::Result<()> {
    let title = format!("{}: poses", plan_title(traj));
    write(dir, "poses.svg", &poses::poses_svg(&title, problem, plan))
}

/// Writes `elbow_forces.svg` for a comparison: `plans[0]` the full plan, the others tree plans
/// mapped into actuator space, all on `problem.full_model()`.
pub fn write_compare_plots(
    dir: &Path,
    problem: &LiftProblem,
    plans: &[ActuatorPlan],
) -> std::io::Result<()> {
    let figure = elbow::elbow_forces_figure(problem, plans);
    write(dir, "elbow_forces.svg", &figure.to_svg())
}
