//! Forward kinematics: joint and frame placements.

use crate::model::{Data, Joint, JointKind, Model};
use crate::spatial::{Motion, Se3};
use crate::Error;
use nalgebra::{Vector3, Vector6};

/// The joint motion `X_J(q)` of a 1-dof joint: rotation about or translation along its axis.
#[inline]
pub fn joint_motion(joint: &Joint, q: f64) -> Se3 {
    match joint.kind {
        JointKind::Revolute => Se3::from_axis_angle(&joint.axis, q),
        JointKind::Prismatic => Se3::from_translation(joint.axis * q),
    }
}

/// The joint's motion subspace in its own frame, `S` with `v_joint = S q̇` (a unit twist).
#[inline]
pub fn motion_subspace(joint: &Joint) -> Motion {
    match joint.kind {
        JointKind::Revolute => Motion::new(Vector3::zeros(), joint.axis),
        JointKind::Prismatic => Motion::new(joint.axis, Vector3::zeros()),
    }
}

/// Joint placements relative to the parent, `li_M_i = placement · X_J(q_i)`, for joint `i`.
#[inline]
pub(crate) fn local_placement(joint: &Joint, q: f64) -> Se3 {
    match joint.kind {
        JointKind::Revolute => {
            let r = crate::spatial::axis_angle(&joint.axis, q);
            Se3::new(joint.placement.rotation * r, joint.placement.translation)
        }
        JointKind::Prismatic => Se3::new(
            joint.placement.rotation,
            joint.placement.translation + joint.placement.rotation * (joint.axis * q),
        ),
    }
}

/// Forward kinematics of the joints at configuration `q` (nq).
///
/// Writes `data.li_mi` and `data.o_mi` (placements of every joint frame in its parent and in the
/// base frame).
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), Error> {
    model.check_size("q", q.len())?;
    for (i, joint) in model.joints().iter().enumerate() {
        let li = local_placement(joint, q[i]);
        data.li_mi[i] = li;
        data.o_mi[i] = match joint.parent {
            Some(p) => data.o_mi[p] * li,
            None => li,
        };
    }
    Ok(())
}

/// Placements of every frame in the base frame from the joint placements of the last
/// [`forward_kinematics`]. Writes `data.o_mf`.
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (f, frame) in model.frames().iter().enumerate() {
        data.o_mf[f] = match frame.parent {
            Some(p) => data.o_mi[p] * frame.placement,
            None => frame.placement,
        };
    }
}

/// Placement of one frame in the base frame from the last [`forward_kinematics`].
#[inline]
pub fn frame_placement(model: &Model, data: &Data, frame: usize) -> Se3 {
    let f = &model.frames()[frame];
    match f.parent {
        Some(p) => data.o_mi[p] * f.placement,
        None => f.placement,
    }
}

/// Motion axes of every joint in the base frame (`[linear; angular]` at the base origin), from the
/// last [`forward_kinematics`]. Writes `data.o_s`: column `i` of the world Jacobian of any frame on
/// or below joint `i`, before shifting to the frame's origin.
pub fn compute_joint_axes(model: &Model, data: &mut Data) {
    for (i, joint) in model.joints().iter().enumerate() {
        data.o_s[i] = world_axis(joint, &data.o_mi[i]);
    }
}

/// The world motion axis of `joint` given its world placement.
#[inline]
pub(crate) fn world_axis(joint: &Joint, o_mi: &Se3) -> Vector6<f64> {
    let a = o_mi.rotation * joint.axis;
    match joint.kind {
        JointKind::Revolute => {
            let v = o_mi.translation.cross(&a);
            Vector6::new(v.x, v.y, v.z, a.x, a.y, a.z)
        }
        JointKind::Prismatic => Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0),
    }
}
