//! `elbow_forces.svg` of `sqp-solve compare`: the left and right elbow actuator forces over time,
//! for the full plan and for each tree plan mapped into actuator space, against the force limit
//! (the paper's Fig. 9, both plans in one panel per elbow).
//!
//! The entry point here is [`elbow_forces_figure`]; [`elbow_actuators`] picks the actuators.

use super::chart::{Column, Figure, Panel, Role, Series, Style, LIMIT};
use crate::io::groups::actuator_groups;
use crate::model::{JointKind, Model};
use crate::ocp::{ActuatorPlan, LiftProblem};

/// The elbow actuators of `model` (indices into [`Model::active_joints`]): linear actuators whose
/// joint or submechanism name contains `elbow` (any case).
pub fn elbow_actuators(model: &Model) -> Vec<usize> {
    let active = model.active_joints();
    (0..active.len())
        .filter(|&a| {
            let j = active[a];
            let in_elbow = |name: &str| name.to_lowercase().contains("elbow");
            model.joints()[j].kind == JointKind::Prismatic
                && (in_elbow(&model.joints()[j].name)
                    || model
                        .submechanisms()
                        .iter()
                        .any(|s| s.active.contains(&j) && in_elbow(&s.name)))
        })
        .collect()
}

/// The style of a plan's curve: the full plan thick and blue, tree-upper (the over-estimate)
/// vermilion, the others green and purple.
fn plan_style(variant: &str) -> Style {
    let (color, width) = match variant {
        "full" => ("#0072B2", 2.4),
        "tree-upper" => ("#D55E00", 1.8),
        "tree-middle" => ("#CC79A7", 1.5),
        _ => ("#009E73", 1.5),
    };
    Style { color, dash: None, width }
}

/// One column per elbow actuator (named by the actuator's group: `left`, `right`): every plan's
/// force per interval (N) against the ± force limit, and below it |force| / limit zoomed on the
/// peak (where a 1.5 % violation is visible). `plans` are on `problem.full_model()`; the full plan
/// is drawn on top.
pub fn elbow_forces_figure(problem: &LiftProblem, plans: &[ActuatorPlan]) -> Figure {
    let model = problem.full_model();
    let groups = actuator_groups(model);
    let active = model.active_joints();
    let columns = elbow_actuators(model)
        .into_iter()
        .map(|a| {
            let j = active[a];
            let name = &model.joints()[j].name;
            let group = groups.iter().find(|g| g.actuators.contains(&a)).map(|g| g.name.as_str());
            let limit =
                problem.actuator_limits.as_ref().and_then(|l| l.actuator(j)).map(|l| l.effort);
            let mut panels = vec![force_panel(name, a, plans, limit)];
            panels.extend(limit.map(|l| ratio_zoom_panel(a, plans, l)));
            Column {
                title: match group {
                    Some(g) => format!("{g} elbow"),
                    None => name.clone(),
                },
                panels,
            }
        })
        .collect();
    let mut legend: Vec<(String, Style)> =
        plans.iter().map(|p| (plan_label(&p.variant), plan_style(&p.variant))).collect();
    legend.push(("force limit".into(), LIMIT));
    Figure {
        title: format!(
            "{}: elbow actuator force, full plan and tree plans mapped into actuator space",
            problem.name
        ),
        x_label: "t (s)".into(),
        legend,
        columns,
        panel_size: (470.0, 300.0),
    }
}

/// Interval start times of a plan (s).
fn interval_times(p: &ActuatorPlan) -> &[f64] {
    &p.t[..p.efforts.len().min(p.t.len())]
}

/// Each plan's curve of `value(u_a)` per interval, the full plan last (on top).
fn plan_series(a: usize, plans: &[ActuatorPlan], value: impl Fn(f64) -> f64) -> Vec<Series> {
    plans
        .iter()
        .rev()
        .map(|p| Series {
            label: p.variant.clone(),
            role: Role::Data,
            x: interval_times(p).to_vec(),
            y: p.efforts.iter().map(|u| value(u[a])).collect(),
            style: plan_style(&p.variant),
        })
        .collect()
}

/// Force (N) of actuator `a` in every plan, with the ± limit.
fn force_panel(name: &str, a: usize, plans: &[ActuatorPlan], limit: Option<f64>) -> Panel {
    let mut series = plan_series(a, plans, |u| u);
    let t = plans.first().map(interval_times).unwrap_or(&[]);
    if let Some(l) = limit {
        series.extend(Series::constant("force limit", Role::Limit, t, l, LIMIT));
        series.extend(Series::constant("force limit", Role::Limit, t, -l, LIMIT));
    }
    Panel {
        title: format!("{name} force"),
        y_label: "force (N)".into(),
        series,
        ..Panel::default()
    }
}

/// |force| / limit of actuator `a` around the largest ratio of any plan: 20 % of the horizon
/// around its time, from 0.8 to just above the peak (at least 1.05).
fn ratio_zoom_panel(a: usize, plans: &[ActuatorPlan], limit: f64) -> Panel {
    let series = plan_series(a, plans, |u| u.abs() / limit);
    let (mut peak, mut t_peak, mut who) = (0.0f64, 0.0, String::new());
    for c in &series {
        for (&t, &r) in c.x.iter().zip(&c.y) {
            if r > peak {
                (peak, t_peak, who) = (r, t, c.label.clone());
            }
        }
    }
    let horizon = plans.first().and_then(|p| p.t.last().copied()).unwrap_or(1.0);
    let half = 0.1 * horizon;
    let lo = (t_peak - half).clamp(0.0, (horizon - 2.0 * half).max(0.0));
    let t = plans.first().map(interval_times).unwrap_or(&[]);
    let mut all = series;
    all.extend(Series::constant("force limit", Role::Limit, t, 1.0, LIMIT));
    Panel {
        title: format!("|force| / limit around its peak ({peak:.3}, {who})"),
        y_label: "|force| / limit".into(),
        series: all,
        x_range: Some((lo, lo + 2.0 * half)),
        y_range: Some((0.8, (peak + 0.02).max(1.05))),
        ..Panel::default()
    }
}

/// Legend text of a plan.
fn plan_label(variant: &str) -> String {
    match variant {
        "full" => "full model (actuator limits)".into(),
        v => format!("{v} (joint boxes), mapped"),
    }
}
