//! The robot of a plan in the recording: link frames, capsules, actuators, loops, payloads,
//! targets (see the table in the parent module).

use super::PlanContext;
use crate::algorithms::{forward_kinematics, frame_placement};
use crate::io::scene::{force_ratio, loop_points, payload_points, point, ratio_rgb, segments};
use crate::model::JointKind;
use crate::spatial::Se3;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use rerun::{
    AnyValues, Arrows3D, AsComponents, Capsules3D, Color, Points3D, Quaternion, RecordingStream,
    SerializedComponentColumn, Transform3D, TransformAxes3D,
};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

pub(crate) fn f32x3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn quaternion(r: &Matrix3<f64>) -> Quaternion {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let c = q.coords; // [x, y, z, w]
    Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32])
}

/// The rotation taking +z to `dir` (identity for a zero vector).
fn z_to(dir: &Vector3<f64>) -> Quaternion {
    let Some(d) = dir.try_normalize(1e-12) else { return Quaternion::IDENTITY };
    let q = UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    let c = q.coords;
    Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32])
}

/// Columns of a capsule set that changes per knot: `ends[k]` are the (start, end) points.
fn capsule_columns(
    ends: &[Vec<(Vector3<f64>, Vector3<f64>)>],
) -> Result<Vec<SerializedComponentColumn>> {
    let per_row = ends.first().map_or(0, Vec::len);
    let all = ends.iter().flatten();
    let lengths: Vec<f32> = all.clone().map(|(a, b)| (b - a).norm() as f32).collect();
    let translations: Vec<[f32; 3]> = all.clone().map(|(a, _)| f32x3(a)).collect();
    let quaternions: Vec<Quaternion> = all.map(|(a, b)| z_to(&(b - a))).collect();
    Ok(Capsules3D::update_fields()
        .with_lengths(lengths)
        .with_translations(translations)
        .with_quaternions(quaternions)
        .columns(std::iter::repeat_n(per_row, ends.len()))?
        .collect())
}

fn rgb(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

/// World placements of every frame at every knot.
fn placements(ctx: &PlanContext) -> Result<Vec<Vec<Se3>>> {
    let model = ctx.problem.full_model();
    let mut data = model.create_data();
    let mut out = Vec::with_capacity(ctx.plan.q.len());
    for q in &ctx.plan.q {
        forward_kinematics(model, &mut data, q.as_slice())?;
        out.push((0..model.frames().len()).map(|f| frame_placement(model, &data, f)).collect());
    }
    Ok(out)
}

/// Writes the robot entities of one plan.
pub(crate) fn write_robot(rec: &RecordingStream, ctx: &PlanContext) -> Result<()> {
    rec.log_static(ctx.path(&["robot"]), &Transform3D::from_translation(f32x3(&ctx.offset)))?;
    rec.log_static(
        ctx.path(&["robot", "name"]),
        &Points3D::new([[0.0f32, 0.0, 0.95]]).with_labels([ctx.prefix]).with_radii([0.01f32]),
    )?;
    let frames = placements(ctx)?;
    write_links(rec, ctx, &frames)?;
    write_capsules(rec, ctx)?;
    write_loops_payloads_targets(rec, ctx)?;
    Ok(())
}

/// `robot/links/LINK`: placement per knot (f32 for the viewer, origin also as f64) and axes.
fn write_links(rec: &RecordingStream, ctx: &PlanContext, frames: &[Vec<Se3>]) -> Result<()> {
    let model = ctx.problem.full_model();
    for (f, frame) in model.frames().iter().enumerate() {
        let path = ctx.path(&["robot", "links", &frame.name]);
        rec.log_static(path.clone(), &TransformAxes3D::new(0.03))?;
        let translations: Vec<[f32; 3]> = frames.iter().map(|k| f32x3(&k[f].translation)).collect();
        let rotations: Vec<Quaternion> =
            frames.iter().map(|k| quaternion(&k[f].rotation)).collect();
        let position: Vec<f64> =
            frames.iter().flat_map(|k| k[f].translation.iter().copied()).collect();
        let mut columns: Vec<SerializedComponentColumn> = Transform3D::update_fields()
            .with_many_translation(translations)
            .with_many_quaternion(rotations)
            .columns_of_unit_batches()?
            .collect();
        for batch in AnyValues::default()
            .with_component::<rerun::components::Scalar>("position_m", position)
            .as_serialized_batches()
        {
            columns.push(batch.partitioned(std::iter::repeat_n(3, frames.len()))?);
        }
        rec.send_columns(path, [ctx.knots()], columns)?;
    }
    Ok(())
}

/// `robot/skeleton` and `robot/actuators/{linear,motors}`.
fn write_capsules(rec: &RecordingStream, ctx: &PlanContext) -> Result<()> {
    let (problem, plan) = (ctx.problem, ctx.plan);
    let model = problem.full_model();
    let segs = segments(model);
    let (links, linear): (Vec<_>, Vec<_>) = segs.iter().partition(|s| s.actuator.is_none());
    let motors: Vec<usize> = (0..model.active_joints().len())
        .filter(|&a| model.joints()[model.active_joints()[a]].kind == JointKind::Revolute)
        .collect();
    let mut data = model.create_data();
    let (mut link_ends, mut act_ends, mut act_colors, mut motor_pos, mut motor_colors) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (k, q) in plan.q.iter().enumerate() {
        forward_kinematics(model, &mut data, q.as_slice())?;
        let ends = |s: &&crate::io::scene::Segment| {
            (point(model, &data, &s.from), point(model, &data, &s.to))
        };
        link_ends.push(links.iter().map(ends).collect::<Vec<_>>());
        act_ends.push(linear.iter().map(ends).collect::<Vec<_>>());
        act_colors.extend(
            linear
                .iter()
                .map(|s| rgb(ratio_rgb(s.actuator.and_then(|a| force_ratio(problem, plan, a, k))))),
        );
        for &a in &motors {
            let j = &model.joints()[model.active_joints()[a]];
            motor_pos.push(f32x3(&frame_placement(model, &data, j.frame).translation));
            motor_colors.push(rgb(ratio_rgb(force_ratio(problem, plan, a, k))));
        }
    }
    let skeleton = ctx.path(&["robot", "skeleton"]);
    rec.log_static(
        skeleton.clone(),
        &Capsules3D::update_fields()
            .with_radii(links.iter().map(|s| s.radius() as f32))
            .with_colors(vec![Color::from_rgb(160, 176, 192); links.len()]),
    )?;
    rec.send_columns(skeleton, [ctx.knots()], capsule_columns(&link_ends)?)?;
    let actuators = ctx.path(&["robot", "actuators", "linear"]);
    rec.log_static(
        actuators.clone(),
        &Capsules3D::update_fields()
            .with_radii(linear.iter().map(|s| s.radius() as f32))
            .with_labels(linear.iter().map(|s| s.name.clone())),
    )?;
    let mut columns = capsule_columns(&act_ends)?;
    columns.extend(
        Capsules3D::update_fields()
            .with_colors(act_colors)
            .columns(std::iter::repeat_n(linear.len(), plan.q.len()))?,
    );
    rec.send_columns(actuators, [ctx.knots()], columns)?;
    if !motors.is_empty() {
        let path = ctx.path(&["robot", "actuators", "motors"]);
        rec.log_static(
            path.clone(),
            &Points3D::update_fields().with_radii(vec![0.022f32; motors.len()]).with_labels(
                motors.iter().map(|&a| model.joints()[model.active_joints()[a]].name.clone()),
            ),
        )?;
        let columns = Points3D::update_fields()
            .with_positions(motor_pos)
            .with_colors(motor_colors)
            .columns(std::iter::repeat_n(motors.len(), plan.q.len()))?;
        rec.send_columns(path, [ctx.knots()], columns)?;
    }
    Ok(())
}

/// `robot/loops/LOOP`, `robot/payloads/I`, `robot/targets/FRAME`, `robot/tracking/FRAME`.
fn write_loops_payloads_targets(rec: &RecordingStream, ctx: &PlanContext) -> Result<()> {
    let (problem, plan) = (ctx.problem, ctx.plan);
    let model = problem.full_model();
    let mut data = model.create_data();
    let n_loops = model.loops().len();
    let frames: Vec<Option<usize>> =
        problem.frames().iter().map(|f| model.frame_index(&f.name).ok()).collect();
    let mut loops = vec![Vec::new(); n_loops];
    let mut payloads = vec![Vec::new(); problem.source().payloads.len()];
    let mut tracked = vec![Vec::new(); frames.len()];
    for q in &plan.q {
        forward_kinematics(model, &mut data, q.as_slice())?;
        for (l, (p, r)) in loop_points(model, &data).into_iter().enumerate() {
            loops[l].extend([f32x3(&p), f32x3(&r)]);
        }
        for (i, (p, _)) in
            payload_points(problem, &data).into_iter().enumerate().take(payloads.len())
        {
            payloads[i].push(f32x3(&p));
        }
        for (i, f) in frames.iter().enumerate() {
            if let Some(f) = f {
                tracked[i].push(frame_placement(model, &data, *f).translation);
            }
        }
    }
    let n = plan.q.len();
    for (l, points) in model.loops().iter().zip(loops) {
        let path = ctx.path(&["robot", "loops", &l.name]);
        rec.log_static(
            path.clone(),
            &Points3D::update_fields()
                .with_radii([0.008f32, 0.005])
                .with_colors([Color::from_rgb(0, 128, 128), Color::from_rgb(200, 0, 200)])
                .with_labels(["constrained point", "reference point"]),
        )?;
        let columns =
            Points3D::update_fields().with_positions(points).columns(std::iter::repeat_n(2, n))?;
        rec.send_columns(path, [ctx.knots()], columns)?;
    }
    for (i, (p, points)) in problem.source().payloads.iter().zip(payloads).enumerate() {
        if points.len() != n {
            continue;
        }
        let path = ctx.path(&["robot", "payloads", &i.to_string()]);
        let radius = 0.035 * (p.mass / 7.5).cbrt() as f32;
        rec.log_static(
            path.clone(),
            &Points3D::update_fields()
                .with_radii([radius])
                .with_colors([Color::from_rgb(20, 20, 20)])
                .with_labels([format!("{} kg on {}", p.mass, p.frame)]),
        )?;
        rec.send_columns(
            path,
            [ctx.knots()],
            Points3D::update_fields().with_positions(points).columns_of_unit_batches()?,
        )?;
    }
    for (f, path_points) in problem.frames().iter().zip(tracked) {
        rec.log_static(
            ctx.path(&["robot", "targets", &f.name]),
            &Points3D::new([f32x3(&f.target)])
                .with_radii([0.03f32])
                .with_colors([Color::from_unmultiplied_rgba(215, 25, 28, 110)])
                .with_labels([format!("target of {}", f.name)]),
        )?;
        if path_points.len() != n {
            continue;
        }
        let path = ctx.path(&["robot", "tracking", &f.name]);
        rec.log_static(
            path.clone(),
            &Arrows3D::update_fields().with_colors([Color::from_rgb(215, 25, 28)]),
        )?;
        let origins: Vec<[f32; 3]> = path_points.iter().map(f32x3).collect();
        let vectors: Vec<[f32; 3]> = path_points.iter().map(|p| f32x3(&(f.target - p))).collect();
        let columns = Arrows3D::update_fields()
            .with_origins(origins)
            .with_vectors(vectors)
            .columns_of_unit_batches()?;
        rec.send_columns(path, [ctx.knots()], columns)?;
    }
    Ok(())
}
