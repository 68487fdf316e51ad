//! # hybrid-trajopt
//!
//! Trajectory optimization for series-parallel hybrid robots: robots whose joints are driven
//! through closed kinematic loops (linear actuators moving knees, elbows, wrists and torsos through
//! four-bars and parallel platforms).
//!
//! A lift problem is the optimal control problem, over N intervals of length dt,
//!
//! ```text
//!   min  Σ_k dt ℓ(q_k, v_k, u_k) + ℓ_N(q_N, v_N)         (tracking, effort, posture, speed)
//!   s.t. RNEA(q_k, v_k, a_k) = Sᵀ u_k + J_c(q_k)ᵀ λ_k     (inverse dynamics, payloads included)
//!        v_{k+1} = v_k + dt a_k,  q_{k+1} = q_k + dt v_{k+1}
//!        φ(q_k) = 0                                        (every loop closed at position level)
//!        actuator strokes, speeds and forces within their limits
//! ```
//!
//! solved by SQP: each iteration solves the QP of the Gauss-Newton model of the cost and the
//! linearized constraints, reduced to stage coordinates and solved by a Riccati interior point.
//!
//! Build a problem in code with [`LiftProblem::builder`] (or read a TOML file with
//! [`ProblemFile`] and [`LiftProblem::from_file`]), then [`solve_problem`]:
//!
//! ```
//! use hybrid_trajopt::{
//!     solve_problem, ControlCost, FrameCost, HorizonSection, LiftProblem, Model, ModelOptions,
//!     PostureCost, SolveOptions, SolveStatus,
//! };
//! # fn main() -> Result<(), hybrid_trajopt::Error> {
//! let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/models");
//! let loops = format!("{dir}/hybrid_arm.loops.toml");
//! let urdf = format!("{dir}/hybrid_arm.urdf");
//! let arm = Model::from_files(urdf, Some(loops.as_ref()), ModelOptions::default())?;
//! let mut builder = LiftProblem::builder(arm)
//!     .payload_mass("hand", 1.0) // kg, at the hand frame's origin
//!     .horizon(HorizonSection::new(1.0, 20)) // 1 s in 20 intervals
//!     .start_position("shoulder_pitch", -0.4) // rad; the loops are assembled around it
//!     .start_position("elbow", -0.5)
//!     .frame_cost(FrameCost::new("hand", [0.45, 0.23, 0.30], 10.0, 1e5)); // m, running, terminal
//! builder.cost.control = ControlCost { weight: 1e-4, linear_scale: 0.05, ..Default::default() };
//! builder.cost.posture = PostureCost { running: 1.0, terminal: 1.0, ..PostureCost::default() };
//! let problem = builder.build()?;
//!
//! let result = solve_problem(problem, SolveOptions::default())?;
//! assert_eq!(result.summary.status, SolveStatus::Solved);
//! assert!(result.summary.tracking_error["hand"] < 1e-3); // m from the target at the end
//! assert!(result.summary.loop_residual_max < 1e-9); // m: every loop closed at every knot
//! # Ok(()) }
//! ```
//!
//! The main types are re-exported here; the modules, from the bottom up:
//! - [`spatial`]: the spatial algebra (`Se3`, `Motion`, `Force`, `Inertia`).
//! - [`model`]: load a robot ([`Model`]) from a URDF spanning tree plus a loop-closure
//!   description, and create its workspace ([`model::Data`]).
//! - [`algorithms`]: free functions on `(&Model, &mut Data, ...)`: forward kinematics, frame
//!   Jacobians, RNEA and its analytical derivatives, CRBA, loop assembly, actuation maps.
//! - [`sim`]: the plant simulator (constrained forward dynamics of the closed-loop model,
//!   projected onto its loop manifold, with model mismatch and disturbances).
//! - [`nlp`], [`qp`], [`sqp`], [`ipm`]: the sparse NLP interface, the QP backends, the SQP solver
//!   and the interior-point NLP solver.
//! - [`ocp`]: the lift optimal control problem ([`LiftProblem`], its builder and sections, the
//!   transcription, [`solve_problem`], [`compare_variants`]).
//! - [`mpc`]: model-predictive control of the full closed-loop model, tracking an offline plan,
//!   in closed loop against [`sim`]'s plant.
//! - [`study`]: studies over many solves (payload capacity).
//! - [`io`]: problem files and outputs. The `sqp-solve` binary (`src/main.rs`, `src/cli/`) is a
//!   thin CLI over these.
//!
//! Units are SI throughout (m, rad, s, kg, N, N m).

#![warn(missing_docs)]

pub mod algorithms;
pub mod error;
pub mod io;
pub mod ipm;
pub mod model;
pub mod mpc;
pub mod nlp;
pub mod numdiff;
pub mod ocp;
pub mod qp;
pub mod sim;
pub mod spatial;
pub mod sqp;
pub mod study;

pub use error::Error;
pub use io::problem_file::{ProblemFile, ProblemOptions};
pub use model::{ActuatorLimits, LimitsFile, Model, ModelOptions, Payload, TreeLimitSet};
pub use ocp::{
    compare_variants, solve_problem, Comparison, ControlCost, CostSection, FrameCost,
    HorizonSection, LiftProblem, LiftProblemBuilder, LimitsSection, OcpHessian, OcpResult,
    PostureCost, ProblemError, SolveOptions, SolveStatus, SolverStats, StartSection, Summary,
    Trajectory, VariantKind, VariantSection, VelocityCost,
};
pub use qp::QpBackend;
pub use sqp::{SqpSettings, SqpStatus};
