//! SVG figures of a closed-loop run against the plan played open loop: tracking errors, the
//! commands against the actuator limits, the controller's time per tick with its histogram, and
//! the plant's loop residual.
//!
//! The entry point here is [`write_mpc_plots`] (drawn as [`super::plots::chart::Figure`]s).

use super::plots::chart::{data_style, Column, Figure, Panel, Role, Series, LIMIT};
use super::plots::effort_unit;
use crate::mpc::Run;
use crate::ocp::LiftProblem;
use std::path::Path;

/// Smallest error drawn on the logarithmic axes (m): exact zeros (the start) would stretch them.
const ERROR_FLOOR: f64 = 1e-7;
/// Panel size (px).
const PANEL: (f64, f64) = (330.0, 175.0);

fn data(label: &str, i: usize, x: Vec<f64>, y: Vec<f64>) -> Series {
    Series { label: label.into(), role: Role::Data, x, y, style: data_style(i) }
}

fn times(run: &Run) -> Vec<f64> {
    run.ticks.iter().map(|t| t.t).collect()
}

fn figure(
    title: String,
    x_label: &str,
    legend: Vec<(String, usize)>,
    columns: Vec<Column>,
) -> Figure {
    Figure {
        title,
        x_label: x_label.into(),
        legend: legend.into_iter().map(|(l, i)| (l, data_style(i))).collect(),
        columns,
        panel_size: PANEL,
    }
}

/// Counts of `values` in `bins` equal bins over [min, max], as a step curve (x: bin edges).
fn histogram(values: &[f64], bins: usize) -> (Vec<f64>, Vec<f64>) {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return (Vec::new(), Vec::new());
    }
    let width = ((hi - lo) / bins as f64).max(1e-12);
    let mut counts = vec![0.0; bins];
    for &v in values {
        counts[(((v - lo) / width) as usize).min(bins - 1)] += 1.0;
    }
    let (mut x, mut y) = (vec![lo], vec![0.0]);
    for (b, &c) in counts.iter().enumerate() {
        x.extend([lo + b as f64 * width, lo + (b + 1) as f64 * width]);
        y.extend([c, c]);
    }
    x.push(lo + bins as f64 * width);
    y.push(0.0);
    (x, y)
}

fn tracking(problem: &LiftProblem, closed: &Run, open: &Run) -> Figure {
    let (tc, to) = (times(closed), times(open));
    let mut columns = Vec::new();
    for (f, frame) in problem.frames.iter().enumerate() {
        let err = |r: &Run, plan: bool| -> Vec<f64> {
            r.ticks
                .iter()
                .map(|t| if plan { t.reference_error[f] } else { t.target_error[f] })
                .map(|e| e.max(ERROR_FLOOR))
                .collect()
        };
        let panel = |title: &str, plan: bool| Panel {
            title: title.into(),
            y_label: "distance (m)".into(),
            series: vec![
                data("MPC", 0, tc.clone(), err(closed, plan)),
                data("open loop", 1, to.clone(), err(open, plan)),
            ],
            log_y: true,
            ..Panel::default()
        };
        columns.push(Column {
            title: frame.name.clone(),
            panels: vec![panel("to the plan", true), panel("to the target", false)],
        });
    }
    let legend = vec![("MPC".into(), 0), ("open loop (the plan's efforts)".into(), 1)];
    figure(format!("{}: closed loop vs open loop", problem.name), "t (s)", legend, columns)
}

fn commands(problem: &LiftProblem, closed: &Run) -> Figure {
    let tc = times(closed);
    let model = &problem.model;
    let b = &problem.bounds;
    let panels = model
        .active_joints()
        .iter()
        .enumerate()
        .map(|(a, &j)| {
            let mut series = vec![data(
                "command",
                0,
                tc.clone(),
                closed.ticks.iter().map(|t| t.command[a]).collect(),
            )];
            series.extend(Series::constant("limit", Role::Limit, &tc, b.u_upper[a], LIMIT));
            series.extend(Series::constant("limit", Role::Limit, &tc, b.u_lower[a], LIMIT));
            Panel {
                title: model.joints()[j].name.clone(),
                y_label: format!("u ({})", effort_unit(model, j)),
                series,
                ..Panel::default()
            }
        })
        .collect::<Vec<_>>();
    let columns = panels
        .chunks(panels.len().div_ceil(3).max(1))
        .enumerate()
        .map(|(i, c)| Column { title: format!("actuators {}", i + 1), panels: c.to_vec() })
        .collect();
    let mut fig = figure(
        format!("{}: MPC commands and actuator limits", problem.name),
        "t (s)",
        vec![("command".into(), 0)],
        columns,
    );
    fig.legend.push(("limit".into(), LIMIT));
    fig
}

fn timing(problem: &LiftProblem, closed: &Run) -> Figure {
    let later: Vec<_> = closed.ticks.iter().skip(1).collect();
    let t: Vec<f64> = later.iter().map(|k| k.t).collect();
    let ms: Vec<f64> = later.iter().map(|k| k.solve_time * 1e3).collect();
    let (hx, hy) = histogram(&ms, 30);
    let iters: Vec<f64> = later.iter().map(|k| f64::from(k.qp_iterations)).collect();
    let column = |title: &str, panel: Panel| Column { title: title.into(), panels: vec![panel] };
    let columns = vec![
        column(
            "per tick",
            Panel {
                title: "controller time".into(),
                y_label: "time (ms)".into(),
                series: vec![data("time per tick", 0, t.clone(), ms)],
                ..Panel::default()
            },
        ),
        column(
            "histogram",
            Panel {
                title: "ticks per time bin (x: ms)".into(),
                y_label: "ticks".into(),
                series: vec![data("ticks", 1, hx, hy)],
                ..Panel::default()
            },
        ),
        column(
            "iterations",
            Panel {
                title: "interior-point iterations".into(),
                y_label: "iterations".into(),
                series: vec![data("iterations", 2, t, iters)],
                ..Panel::default()
            },
        ),
    ];
    figure(
        format!("{}: real-time iteration (first tick excluded)", problem.name),
        "t (s); histogram: time (ms)",
        vec![("time per tick".into(), 0), ("histogram".into(), 1), ("iterations".into(), 2)],
        columns,
    )
}

fn loop_residual(problem: &LiftProblem, closed: &Run) -> Figure {
    let tc = times(closed);
    let floor = |v: f64| v.max(1e-18);
    let panel = Panel {
        title: "plant loop residual".into(),
        y_label: "max |φ| (m)".into(),
        series: vec![
            data(
                "after projection",
                0,
                tc.clone(),
                closed.ticks.iter().map(|t| floor(t.loop_residual)).collect(),
            ),
            data(
                "drift before projection",
                1,
                tc,
                closed.ticks.iter().map(|t| floor(t.loop_drift)).collect(),
            ),
        ],
        log_y: true,
        ..Panel::default()
    };
    figure(
        format!("{}: plant loop residual (closed loop)", problem.name),
        "t (s)",
        vec![("after projection".into(), 0), ("drift before projection".into(), 1)],
        vec![Column { title: String::new(), panels: vec![panel] }],
    )
}

/// Writes `tracking.svg`, `commands.svg`, `timing.svg` and `loop_residual.svg` into `dir`.
pub fn write_mpc_plots(
    dir: &Path,
    problem: &LiftProblem,
    closed: &Run,
    open: &Run,
) -> std::io::Result<()> {
    std::fs::write(dir.join("tracking.svg"), tracking(problem, closed, open).to_svg())?;
    std::fs::write(dir.join("commands.svg"), commands(problem, closed).to_svg())?;
    std::fs::write(dir.join("timing.svg"), timing(problem, closed).to_svg())?;
    std::fs::write(dir.join("loop_residual.svg"), loop_residual(problem, closed).to_svg())?;
    Ok(())
}
