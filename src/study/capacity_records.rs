//! What a capacity study records: the verdict on every solve, each variant's bracket, the report.
//!
//! The entry point here is [`CapacityReport`]; [`SolveRecord`] is one solve.

use super::capacity_options::{CapacityJudge, CapacitySolver, CapacityVariant, MassRange};
use super::capacity_search::{Class, Phase, Resolution};
use crate::ocp::{LiftProblem, SolveStatus, Summary, Trajectory};
use serde::Serialize;
use std::collections::BTreeMap;

/// Why a mass is not liftable.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Reason {
    /// A tracked frame ends too far from its target.
    TargetMissed {
        /// The frame.
        frame: String,
        /// Its final distance from the target (m).
        error_m: f64,
    },
    /// Mapped into actuator space, an actuator needs more than its force limit.
    ForceLimit {
        /// The actuator needing the most.
        actuator: String,
        /// max |u| / limit.
        ratio: f64,
    },
    /// Mapped into actuator space, an actuator needs more than its speed limit.
    SpeedLimit {
        /// The actuator needing the most.
        actuator: String,
        /// max |v| / limit.
        ratio: f64,
    },
    /// Mapped into actuator space, a linear actuator leaves its stroke.
    Stroke {
        /// Largest violation (m).
        violation_m: f64,
    },
    /// The solver converged to a point of local infeasibility: no plan satisfying the dynamics
    /// and limits near its iterates (a local statement, not a proof).
    LocallyInfeasible,
}

impl std::fmt::Display for Reason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TargetMissed { frame, error_m } => {
                write!(f, "{frame} ends {:.1} mm from its target", error_m * 1e3)
            }
            Self::ForceLimit { actuator, ratio } => {
                write!(f, "{actuator} needs {ratio:.4} x its force limit")
            }
            Self::SpeedLimit { actuator, ratio } => {
                write!(f, "{actuator} needs {ratio:.4} x its speed limit")
            }
            Self::Stroke { violation_m } => {
                write!(f, "a linear actuator leaves its stroke by {:.2} mm", violation_m * 1e3)
            }
            Self::LocallyInfeasible => write!(f, "locally infeasible"),
        }
    }
}

/// What a solve says about its mass.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
pub enum Verdict {
    /// Solved, every target reached, executable.
    Liftable,
    /// Not liftable, for these reasons.
    NotLiftable {
        /// Every reason found.
        reasons: Vec<Reason>,
    },
    /// The solve did not converge: nothing is known.
    Unknown {
        /// The solver status.
        cause: String,
    },
}

impl Verdict {
    /// The search's view of it.
    pub fn class(&self) -> Class {
        match self {
            Self::Liftable => Class::Liftable,
            Self::NotLiftable { .. } => Class::NotLiftable,
            Self::Unknown { .. } => Class::Unknown,
        }
    }
}

/// An effort bound active in a plan.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Saturation {
    /// Actuator (full model) or joint (tree abstraction).
    pub name: String,
    /// Intervals where its effort is at the bound.
    pub intervals: usize,
}

/// One solve of the search.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolveRecord {
    /// Variant.
    pub variant: CapacityVariant,
    /// Number of the solve within the variant's search (1, 2, ...).
    pub solve: usize,
    /// Why this mass was tried.
    pub phase: Phase,
    /// Mass of every payload (kg).
    pub mass_kg: f64,
    /// The mass whose plan was the initial guess (`None`: the default guess).
    pub warm_start_from_kg: Option<f64>,
    /// The solver whose result this is: `sqp` or `ipm`.
    pub solver: String,
    /// The solve started from the warm start's interior-point multipliers as well as its plan
    /// ([`super::WarmIpm`]).
    pub warm_multipliers: bool,
    /// With [`super::CapacitySolver::Auto`]: the SQP solve that did not converge at this mass
    /// before the interior-point solve of this record.
    pub first_attempt: Option<FirstAttempt>,
    /// Solver status.
    pub status: SolveStatus,
    /// Iterations of the solve (`solver`'s; the first attempt's are in `first_attempt`).
    pub iterations: usize,
    /// Wall time of the solve, with the first attempt's (s).
    pub time_s: f64,
    /// Objective.
    pub objective: f64,
    /// Final distance of each tracked frame from its target (m).
    pub tracking_error_m: BTreeMap<String, f64>,
    /// Largest of them (m).
    pub max_tracking_error_m: f64,
    /// Largest constraint violation of the plan, over every kind (`summary.json`'s
    /// `constraint_violation`; units of each constraint: m, rad, N, ...).
    pub max_violation: f64,
    /// Peak actuator usage in actuator space (for the tree: mapped through the loop kinematics):
    /// max |u| / force limit, where, and speed and stroke.
    pub peak_force_ratio: f64,
    /// The actuator of `peak_force_ratio`.
    pub peak_force_actuator: String,
    /// The interval of `peak_force_ratio`.
    pub peak_force_interval: usize,
    /// max |v| / speed limit.
    pub peak_speed_ratio: f64,
    /// The actuator of `peak_speed_ratio`.
    pub peak_speed_actuator: String,
    /// Largest stroke violation (m; 0 within the stroke).
    pub stroke_violation_m: f64,
    /// Full model: the peak usage of the actuator force and speed limits its problem leaves
    /// free ([`super::capacity::free_limit_usage`]; e.g. the serial motors' speeds with
    /// `motor_speed = false`); `None` for tree plans and when every limit is imposed.
    pub free_limit_ratio: Option<f64>,
    /// Every actuator within its force, speed and stroke limits in actuator space, imposed by
    /// the problem or not (counts for every variant with [`CapacityJudge::Executable`], for tree
    /// plans only with [`CapacityJudge::Imposed`]).
    pub executable: bool,
    /// Effort bounds active in the plan (the tree's are joint-space torque boxes).
    pub saturated: Vec<Saturation>,
    /// The verdict.
    pub verdict: Verdict,
    /// The bracket after this solve: largest liftable mass (kg).
    pub bracket_liftable_kg: Option<f64>,
    /// The bracket after this solve: smallest mass above it not liftable or unknown (kg).
    pub bracket_upper_kg: Option<f64>,
}

/// A solve that did not converge and was handed to another solver ([`crate::ocp::auto`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FirstAttempt {
    /// Its solver (`sqp`).
    pub solver: String,
    /// How it ended.
    pub status: String,
    /// Its iterations.
    pub iterations: usize,
    /// Its wall time (s).
    pub time_s: f64,
}

/// A plan written with the report: the problem it solves and its solution.
#[derive(Clone, Debug)]
pub struct CapacityPlan {
    /// The problem at this mass.
    pub problem: LiftProblem,
    /// The plan.
    pub trajectory: Trajectory,
    /// Its summary.
    pub summary: Summary,
    /// Its record.
    pub record: SolveRecord,
    /// Its multipliers (the interior point's, or the SQP's), which start a neighbouring
    /// interior-point solve ([`super::WarmIpm`]).
    pub duals: Option<crate::ipm::WarmDuals>,
}

/// The capacity of one variant.
#[derive(Clone, Debug, Serialize)]
pub struct VariantCapacity {
    /// Variant.
    pub variant: CapacityVariant,
    /// How the search ended.
    pub resolution: Resolution,
    /// Largest liftable mass found (kg per payload); `None` when none in the range.
    pub capacity_kg: Option<f64>,
    /// Smallest mass above it that is not liftable or unknown (kg per payload).
    pub upper_kg: Option<f64>,
    /// Whether `upper_kg` is not liftable or unknown.
    pub upper_class: Option<Class>,
    /// Why `upper_kg` is not liftable (empty when unknown or absent).
    pub limited_by: Vec<Reason>,
    /// Masses between the two where the solver did not converge.
    pub unknown_inside_kg: Vec<f64>,
    /// The largest mass whose start the model holds still within
    /// [`crate::ocp::checks::MAX_STATIC_RATIO`] times its effort limits, when it is below the
    /// top of the mass range: the start guard refuses every solve above it, so it is the top
    /// of the masses searched (a [`super::Resolution::RangeTop`] there is the guard's limit,
    /// not the robot's).
    pub start_guard_kg: Option<f64>,
    /// Every solve, in order.
    pub solves: Vec<SolveRecord>,
    /// Wall time of the variant's search (s).
    pub wall_time_s: f64,
    /// The plan at `capacity_kg`.
    #[serde(skip)]
    pub plan: Option<CapacityPlan>,
    /// The plan at `upper_kg`.
    #[serde(skip)]
    pub plan_above: Option<CapacityPlan>,
}

/// The result of [`super::capacity()`].
#[derive(Clone, Debug, Serialize)]
pub struct CapacityReport {
    /// Problem name.
    pub problem: String,
    /// Frames carrying the payloads (each gets the mass searched).
    pub payload_frames: Vec<String>,
    /// The problem file's (largest) payload mass, where every search starts (kg).
    pub file_mass_kg: f64,
    /// The mass range searched (kg).
    pub mass_range: MassRange,
    /// Bracket tolerance (kg).
    pub tolerance_kg: f64,
    /// Target tolerance (m).
    pub target_tolerance_m: f64,
    /// Which limits decided liftability (`executable`: every variant's plan executable in
    /// actuator space; `imposed`: the full model's on its problem's limits only).
    pub judge: CapacityJudge,
    /// Iteration limit per solve.
    pub max_iter: usize,
    /// Solver choice (`sqp`, `ipm` or `auto`).
    pub solver: CapacitySolver,
    /// Time limit per solve (s).
    pub max_time_s: f64,
    /// Variants solved at the same time.
    pub jobs: usize,
    /// Threads of the pool shared by the solves.
    pub threads: usize,
    /// One entry per variant, in the order asked.
    pub variants: Vec<VariantCapacity>,
    /// Solves over all variants.
    pub total_solves: usize,
    /// Wall time of the whole study (s).
    pub wall_time_s: f64,
}
