//! Rerun recording of plans (`plan.rrd`, cargo feature `rerun`): the robot on a timeline in
//! seconds, with the time series of its actuators beside it.
//!
//! The entry point here is [`write_recording`]. One recording holds one or more plans (a solve's
//! plan, or the full and tree plans of `compare`, side by side: plan `i` is offset by
//! `-1.2 i` m along y). Entity paths, for plan `P` (`full`, `tree-upper`, ...):
//!
//! | path | what | when |
//! |---|---|---|
//! | `P/robot` | the plan's offset (Transform3D) and its name | static |
//! | `P/robot/links/LINK` | every URDF link's placement (Transform3D, f32) and axes, and `position_m` (its origin, f64, m, in the robot frame) | per knot |
//! | `P/robot/links/LINK/visual/I` | the URDF's visual geometry: primitives, and meshes whose files exist | static |
//! | `P/robot/skeleton` | links as capsules from joint to joint (the RH5v2 meshes are not available) | per knot |
//! | `P/robot/actuators/linear`, `P/robot/actuators/motors` | actuators coloured by \|effort\| / limit (green, amber, red at 1) | per interval |
//! | `P/robot/loops/LOOP` | each loop closure's constrained point and reference point | per knot |
//! | `P/robot/payloads/I` | payload masses (radius grows with the mass) | per knot |
//! | `P/robot/targets/FRAME`, `P/robot/tracking/FRAME` | targets, and the tracking error (arrow from the frame to its target) | static, per knot |
//! | `P/series/GROUP/ACTUATOR/{effort,speed,stroke}` and `..._limits` | every actuator's effort (N, N m), speed (m/s, rad/s) and stroke (actuator length, m, or joint angle, rad) against its limits, grouped as torso, left, right | per interval or knot |
//! | `P/series/loop_residual` | max \|φ(q_k)\| (m) | per knot |
//! | `P/series/tracking_error/FRAME` | distance of the frame to its target (m) | per knot |
//!
//! The timeline is `time` (a duration): knot `k` at `t_k = k dt`. Rerun stores positions as f32,
//! so each link also carries its origin as f64 (`position_m`), which is what the CI check compares
//! with Pinocchio's forward kinematics to 1e-9 m.

mod robot;
mod series;
mod visuals;

use crate::io::IoError;
use crate::ocp::{ActuatorPlan, LiftProblem};
use nalgebra::Vector3;
use rerun::{EntityPath, EntityPathPart, RecordingStream, TimeColumn};
use std::path::Path;

/// Name of the timeline.
pub const TIMELINE: &str = "time";

/// Spacing of side-by-side plans along -y (m).
pub const PLAN_SPACING: f64 = 1.2;

/// An entity path from unescaped parts (names may contain any character).
pub(crate) fn entity(parts: &[&str]) -> EntityPath {
    EntityPath::new(parts.iter().map(|p| EntityPathPart::new(*p)).collect())
}

/// Converts a Rerun error into an [`IoError`] naming the recording file.
pub(crate) fn rerun_error(path: &Path) -> impl Fn(String) -> IoError + '_ {
    move |reason| IoError::File {
        path: path.display().to_string(),
        reason: format!("Rerun: {reason}"),
    }
}

/// Where a plan is written: its entity prefix, its time columns and its offset.
pub(crate) struct PlanContext<'a> {
    /// The full problem: model, limits, targets, payloads.
    pub problem: &'a LiftProblem,
    /// The plan.
    pub plan: &'a ActuatorPlan,
    /// Entity prefix (the variant label).
    pub prefix: &'a str,
    /// Offset of this plan in the scene (m).
    pub offset: Vector3<f64>,
}

impl PlanContext<'_> {
    /// The knot times as a time column (N + 1 rows).
    pub fn knots(&self) -> TimeColumn {
        TimeColumn::new_duration_secs(TIMELINE, self.plan.t.iter().copied())
    }

    /// The interval start times as a time column (N rows).
    pub fn intervals(&self) -> TimeColumn {
        let n = self.plan.efforts.len().min(self.plan.t.len());
        TimeColumn::new_duration_secs(TIMELINE, self.plan.t[..n].iter().copied())
    }

    /// `prefix/parts...`.
    pub fn path(&self, parts: &[&str]) -> EntityPath {
        let mut all = vec![self.prefix];
        all.extend_from_slice(parts);
        entity(&all)
    }
}

/// Writes `plans` (all on `problem.full_model`, the first usually the full plan) to the Rerun
/// recording `path`, replacing it. See the module doc for what is recorded.
pub fn write_recording(
    path: &Path,
    problem: &LiftProblem,
    plans: &[ActuatorPlan],
) -> Result<(), IoError> {
    let err = rerun_error(path);
    let rec = rerun::RecordingStreamBuilder::new("sqp-solve")
        .recording_name(problem.name())
        .save(path)
        .map_err(|e| err(e.to_string()))?;
    let geometry = visuals::Visuals::from_problem(problem);
    for (i, plan) in plans.iter().enumerate() {
        let ctx = PlanContext {
            problem,
            plan,
            prefix: &plan.variant,
            offset: Vector3::new(0.0, -PLAN_SPACING * i as f64, 0.0),
        };
        write_plan(&rec, &ctx, &geometry).map_err(|e| err(e.to_string()))?;
    }
    rec.flush_blocking().map_err(|e| err(e.to_string()))?;
    Ok(())
}

fn write_plan(
    rec: &RecordingStream,
    ctx: &PlanContext,
    geometry: &visuals::Visuals,
) -> Result<(), Box<dyn std::error::Error>> {
    robot::write_robot(rec, ctx)?;
    geometry.write(rec, ctx)?;
    series::write_series(rec, ctx)?;
    Ok(())
}
