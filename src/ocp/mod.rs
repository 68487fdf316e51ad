//! The lift optimal control problem with explicit loop closures, and its transcription.
//!
//! The entry point here is [`LiftProblem::builder`]: a model plus typed sections ([`sections`]:
//! horizon, start, frame targets, costs, limits, variant; payloads on the builder), checked and
//! resolved by [`LiftProblemBuilder::build`]. [`solve_problem`] then transcribes it
//! ([`EulerTranscription`], the sparse NLP) and solves it with [`crate::sqp`]. A TOML problem file
//! is read into the same sections by the file layer above (`io::problem_file`,
//! `LiftProblem::from_file`).
//! Study variants of a built problem: [`LiftProblem::with_payload`],
//! [`LiftProblem::with_target`], [`LiftProblem::with_intervals`], [`LiftProblem::with_variant`];
//! [`compare_variants`] solves the full model against the tree abstraction.
//!
//! # Transcription (semi-implicit Euler multiple shooting)
//! With N intervals of length dt and knots k = 0..N, the variables are `q_k, v_k` (k = 1..N;
//! `q_0, v_0` are the assembled start), and `a_k, u_k, λ_k` (k = 0..N−1): accelerations,
//! actuator efforts and loop-closure forces. The constraints are, for k = 0..N−1:
//!
//! ```text
//!   RNEA(q_k, v_k, a_k) − Sᵀ u_k − J_c(q_k)ᵀ λ_k = 0       (inverse dynamics, payloads included)
//!   v_{k+1} − v_k − dt a_k = 0,   q_{k+1} − q_k − dt v_{k+1} = 0
//!   φ(q_{k+1}) = 0                                           (position-level loop closure)
//! ```
//!
//! plus simple bounds on the actuated joints' positions and velocities and on `u` (actuator
//! space: stroke, speed, force). The tree abstraction has no loops and `u = τ` on its joints, with
//! joint-space limits. The objective is `Σ_k dt ℓ(x_k, u_k) + ℓ_N(x_N)`, every term
//! `weight · ½ ‖r‖²` (frame tracking, control, posture, velocity regularization).

pub mod auto;
mod bounds;
pub mod builder;
pub mod checks;
pub mod compare;
pub mod continuation;
pub(crate) mod elimination;
pub(crate) mod exact_hessian;
pub(crate) mod guess;
pub mod hessian;
pub mod infeasibility;
pub mod kkt;
mod lagrangian;
pub mod layout;
pub mod problem;
pub(crate) mod reduction;
pub mod relinearization;
pub mod sections;
pub mod size;
pub mod solution;
pub mod solve;
pub mod status;
pub mod tracking;
pub mod transcription;
pub mod units;
pub mod validate;

pub use auto::{HandoverStart, LinearRate, SolverRun, StallSettings};
pub use builder::{LiftProblemBuilder, Origin};
pub use compare::{
    actuator_plan, compare_variants, compare_variants_with_plans, variant_label, ActuatorPlan,
    Comparison, ComparisonPlans, ComparisonRow,
};
pub use guess::{check_warm_start, default_guess, static_efforts, WarmStartError};
pub use infeasibility::{InfeasibilityVerdict, LimitKind, SaturatedLimit, UnmetConstraint};
pub use kkt::{KktTiming, StructuredKkt};
pub use layout::Layout;
pub use problem::{Bounds, FrameTarget, LiftProblem, ModelSource, ProblemError};
pub use reduction::OcpQpSolver;
pub use relinearization::Relinearization;
pub use sections::{
    ControlCost, CostSection, FrameCost, HorizonSection, LimitsSection, PostureCost, StartSection,
    TranscriptionKind, VariantKind, VariantSection, VelocityCost,
};
pub use size::{SizeEstimate, TooLarge};
pub use solution::{ActuatorUsage, ImposedLimits, Summary, Trajectory, DEFAULT_TARGET_TOLERANCE};
pub use solve::{problem_settings, solve_problem, NlpSolver, OcpHessian, OcpResult, SolveOptions};
pub use status::{IpmTimingSplit, SolveStatus, SolverDetail, SolverStats};
pub use tracking::{KnotReference, TrackingReference};
pub use transcription::EulerTranscription;
