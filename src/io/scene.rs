//! The robot as drawn without meshes, shared by `poses.svg` and the Rerun recording.
//!
//! The entry point here is [`segments`]: capsules from joint to joint (every URDF joint joins its
//! parent link's origin to its child link's origin) plus, for each loop closure, the segment from
//! its reference link's origin to the closure point, so four-bars and parallel platforms appear
//! closed. [`Segment::actuator`] marks the linear actuators, which are coloured by |force| / limit
//! ([`force_ratio`], [`ratio_rgb`]).

use crate::algorithms::frame_placement;
use crate::model::{Data, JointKind, Model};
use crate::ocp::{ActuatorPlan, LiftProblem};
use nalgebra::Vector3;

/// A point rigidly attached to a frame: the frame index and the offset in that frame (m).
pub type FramePoint = (usize, Vector3<f64>);

/// A segment of the drawing: a link or actuator capsule between two frames' points.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// Name: the URDF joint, or the loop for a closure segment.
    pub name: String,
    /// Start point.
    pub from: FramePoint,
    /// End point.
    pub to: FramePoint,
    /// Index into [`Model::active_joints`] when this is a linear actuator.
    pub actuator: Option<usize>,
    /// Mass of the link it draws (kg): the child link of its joint, or a loop's reference link.
    /// The RH5v2 wrists have massless (1e-5 kg) kinematic links, drawn thinner.
    pub mass: f64,
}

impl Segment {
    /// Capsule radius (m): 13 mm for links of 50 g and more, 5 mm for lighter (kinematic) links,
    /// 9 mm for linear actuators.
    pub fn radius(&self) -> f64 {
        match (self.actuator, self.mass >= 0.05) {
            (Some(_), _) => 0.009,
            (None, true) => 0.013,
            (None, false) => 0.005,
        }
    }
}

/// The segments of `model`: one per URDF joint (fixed and locked ones included), plus one per
/// loop closure (reference link origin to the closure point). Segments of zero length at q = 0
/// are kept (a prismatic joint may lengthen them).
pub fn segments(model: &Model) -> Vec<Segment> {
    let tree = model.tree();
    let frame_of = |link: usize| model.frame_index(&tree.links[link].name).ok();
    let mut out = Vec::new();
    for j in &tree.joints {
        let (Some(a), Some(b)) = (frame_of(j.parent), frame_of(j.child)) else { continue };
        let actuator = model.joint_index(&j.name).ok().and_then(|mj| {
            let linear = model.joints()[mj].kind == JointKind::Prismatic;
            model.active_joints().iter().position(|&aj| aj == mj).filter(|_| linear)
        });
        out.push(Segment {
            name: j.name.clone(),
            from: (a, Vector3::zeros()),
            to: (b, Vector3::zeros()),
            actuator,
            mass: tree.links[j.child].inertia.mass,
        });
    }
    for l in model.loops() {
        let mass = tree
            .links
            .iter()
            .find(|link| link.name == model.frames()[l.reference_frame].name)
            .map_or(0.0, |link| link.inertia.mass);
        out.push(Segment {
            name: l.name.clone(),
            from: (l.reference_frame, Vector3::zeros()),
            to: (l.reference_frame, l.reference_position),
            actuator: None,
            mass,
        });
    }
    out
}

/// A heavy link with several joints on it (a chest, a pelvis, a shoulder bracket): drawn as the
/// convex hull of its origin and the points where its children and loops attach.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Link name.
    pub name: String,
    /// Its origin and attachment points.
    pub points: Vec<FramePoint>,
}

/// The bodies of `model`: links of at least 0.5 kg with at least three distinct attachment points
/// (origin included) at q = 0.
pub fn bodies(model: &Model) -> Vec<Body> {
    let tree = model.tree();
    let mut out = Vec::new();
    for (i, link) in tree.links.iter().enumerate() {
        let Ok(frame) = model.frame_index(&link.name) else { continue };
        if link.inertia.mass < 0.5 {
            continue;
        }
        let mut points: Vec<FramePoint> = vec![(frame, Vector3::zeros())];
        // Children attach at their joint origins, given in this link's frame.
        for j in tree.joints.iter().filter(|j| j.parent == i) {
            points.push((frame, j.origin.translation));
        }
        for l in model.loops().iter().filter(|l| l.reference_frame == frame) {
            points.push((frame, l.reference_position));
        }
        let mut distinct: Vec<FramePoint> = Vec::new();
        for p in points {
            if distinct.iter().all(|q| (q.1 - p.1).norm() > 1e-3) {
                distinct.push(p);
            }
        }
        if distinct.len() >= 3 {
            out.push(Body { name: link.name.clone(), points: distinct });
        }
    }
    out
}

/// World position of a frame point after [`crate::algorithms::forward_kinematics`] (m).
pub fn point(model: &Model, data: &Data, (frame, offset): &FramePoint) -> Vector3<f64> {
    let m = frame_placement(model, data, *frame);
    m.translation + m.rotation * offset
}

/// The closure point (constrained point) and the reference point of every loop, in the world
/// (m): equal when the loop is closed.
pub fn loop_points(model: &Model, data: &Data) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    model
        .loops()
        .iter()
        .map(|l| {
            (
                point(model, data, &(l.point_frame, l.point_offset)),
                point(model, data, &(l.reference_frame, l.reference_position)),
            )
        })
        .collect()
}

/// Payload centres (world, m) and masses (kg) of `problem`, on its full model.
pub fn payload_points(problem: &LiftProblem, data: &Data) -> Vec<(Vector3<f64>, f64)> {
    let model = problem.full_model();
    problem
        .source
        .payloads
        .iter()
        .filter_map(|p| {
            let f = model.frame_index(&p.frame).ok()?;
            Some((point(model, data, &(f, Vector3::from(p.offset))), p.mass))
        })
        .collect()
}

/// |effort| / limit of full-model actuator `a` over interval `k` (the last interval for k = N);
/// `None` when the actuator has no limit.
pub fn force_ratio(problem: &LiftProblem, plan: &ActuatorPlan, a: usize, k: usize) -> Option<f64> {
    let j = *problem.full_model().active_joints().get(a)?;
    let limit = problem.actuator_limits.as_ref()?.actuator(j)?.effort;
    let u = plan.efforts.get(k.min(plan.efforts.len().checked_sub(1)?))?;
    Some(u[a].abs() / limit)
}

/// Colour of an effort ratio `r`: green (0) through amber (0.7) to red (1 and above); grey when
/// there is no limit.
pub fn ratio_rgb(r: Option<f64>) -> [u8; 3] {
    let Some(r) = r else { return [127, 127, 127] };
    let stops =
        [(0.0, [26.0, 152.0, 80.0]), (0.7, [240.0, 170.0, 0.0]), (1.0, [215.0, 25.0, 28.0])];
    let r = r.clamp(0.0, 1.0);
    let (c0, c1) = if r > stops[1].0 { (stops[1], stops[2]) } else { (stops[0], stops[1]) };
    let f = (r - c0.0) / (c1.0 - c0.0);
    let mix = |i: usize| (c0.1[i] + f * (c1.1[i] - c0.1[i])).round() as u8;
    [mix(0), mix(1), mix(2)]
}
