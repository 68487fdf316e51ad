//! Time series of a plan in the recording: actuator effort, speed and stroke against their limits
//! (grouped as in the figures), the loop residual and the tracking errors.

use super::PlanContext;
use crate::algorithms::{forward_kinematics, frame_placement};
use crate::io::groups::actuator_groups;
use crate::model::JointKind;
use rerun::{Color, RecordingStream, Scalars, SeriesLines, TimeColumn};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// One scalar series and its limits.
struct Quantity<'a> {
    /// Entity name (`effort`, `speed`, `stroke`, `angle`).
    name: &'a str,
    /// Legend name with unit.
    label: String,
    /// Time column of the values.
    times: TimeColumn,
    values: Vec<f64>,
    /// Finite limits (lower, upper) in the same unit.
    limits: Vec<f64>,
}

fn write_quantity(
    rec: &RecordingStream,
    ctx: &PlanContext,
    base: &[&str],
    q: Quantity,
) -> Result<()> {
    let mut parts = base.to_vec();
    parts.push(q.name);
    let path = ctx.path(&parts);
    rec.log_static(
        path.clone(),
        &SeriesLines::new().with_names([q.label.as_str()]).with_widths([2.0f32]),
    )?;
    let n = q.values.len();
    rec.send_columns(path, [q.times.clone()], Scalars::new(q.values).columns_of_unit_batches()?)?;
    if q.limits.is_empty() {
        return Ok(());
    }
    let limits_name = format!("{}_limits", q.name);
    let mut parts = base.to_vec();
    parts.push(&limits_name);
    let path = ctx.path(&parts);
    let names: Vec<String> = q.limits.iter().map(|v| format!("limit {v}")).collect();
    rec.log_static(
        path.clone(),
        &SeriesLines::new()
            .with_names(names)
            .with_colors(vec![Color::from_rgb(178, 24, 43); q.limits.len()])
            .with_widths(vec![1.0f32; q.limits.len()]),
    )?;
    let per_row = q.limits.len();
    let values: Vec<f64> = (0..n).flat_map(|_| q.limits.iter().copied()).collect();
    rec.send_columns(
        path,
        [q.times],
        Scalars::new(values).columns(std::iter::repeat_n(per_row, n))?,
    )?;
    Ok(())
}

fn finite(v: &[f64]) -> Vec<f64> {
    v.iter().copied().filter(|x| x.is_finite()).collect()
}

/// Writes `series/...` of one plan.
pub(crate) fn write_series(rec: &RecordingStream, ctx: &PlanContext) -> Result<()> {
    let (problem, plan) = (ctx.problem, ctx.plan);
    let model = problem.full_model();
    let active = model.active_joints();
    for g in actuator_groups(model) {
        for &a in &g.actuators {
            let j = active[a];
            let joint = &model.joints()[j];
            let limit = problem.actuator_limits().and_then(|l| l.actuator(j));
            let linear = joint.kind == JointKind::Prismatic;
            let (eu, su, pu) = if linear { ("N", "m/s", "m") } else { ("N m", "rad/s", "rad") };
            let base = ["series", g.name.as_str(), joint.name.as_str()];
            write_quantity(
                rec,
                ctx,
                &base,
                Quantity {
                    name: "effort",
                    label: format!("effort ({eu})"),
                    times: ctx.intervals(),
                    values: plan.efforts.iter().map(|u| u[a]).collect(),
                    limits: limit.map_or(vec![], |l| finite(&[-l.effort, l.effort])),
                },
            )?;
            write_quantity(
                rec,
                ctx,
                &base,
                Quantity {
                    name: "speed",
                    label: format!("speed ({su})"),
                    times: ctx.knots(),
                    values: plan.speeds.iter().map(|v| v[a]).collect(),
                    limits: limit.map_or(vec![], |l| finite(&[-l.speed, l.speed])),
                },
            )?;
            let offset = limit.map_or(0.0, |l| l.offset);
            write_quantity(
                rec,
                ctx,
                &base,
                Quantity {
                    name: if linear { "stroke" } else { "angle" },
                    label: if linear {
                        "actuator length (m)".into()
                    } else {
                        format!("angle ({pu})")
                    },
                    times: ctx.knots(),
                    values: plan.positions.iter().map(|p| p[a] + offset).collect(),
                    limits: limit.map_or(vec![], |l| finite(&l.position)),
                },
            )?;
        }
    }
    write_quantity(
        rec,
        ctx,
        &["series"],
        Quantity {
            name: "loop_residual",
            label: "max |φ(q)| (m)".into(),
            times: ctx.knots(),
            values: plan.loop_residual.clone(),
            limits: vec![],
        },
    )?;
    let mut data = model.create_data();
    for f in problem.frames() {
        let Ok(frame) = model.frame_index(&f.name) else { continue };
        let mut error = Vec::with_capacity(plan.q.len());
        for q in &plan.q {
            forward_kinematics(model, &mut data, q.as_slice())?;
            error.push((frame_placement(model, &data, frame).translation - f.target).norm());
        }
        write_quantity(
            rec,
            ctx,
            &["series", "tracking_error"],
            Quantity {
                name: &f.name,
                label: format!("{}: distance to target (m)", f.name),
                times: ctx.knots(),
                values: error,
                limits: vec![],
            },
        )?;
    }
    Ok(())
}
