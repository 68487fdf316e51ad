//! # hybrid-trajopt
//!
//! Trajectory optimization for series-parallel hybrid robots: robots whose joints are driven
//! through closed kinematic loops (linear actuators moving knees, elbows, wrists and torsos through
//! four-bars and parallel platforms).
//!
//! Where to start:
//! - [`model`]: load a robot ([`model::Model`]) from a URDF spanning tree plus a loop-closure
//!   description, and create its workspace ([`model::Data`]).
//! - [`algorithms`]: free functions on `(&Model, &mut Data, ...)`: forward kinematics, frame
//!   Jacobians, RNEA and its analytical derivatives, CRBA.
//! - [`spatial`]: the spatial algebra underneath (`Se3`, `Motion`, `Force`, `Inertia`).
//! - [`sim`]: the plant simulator (constrained forward dynamics of the closed-loop model,
//!   projected onto its loop manifold, with model mismatch and disturbances).
//! - [`nlp`], [`qp`], [`sqp`]: the sparse NLP interface, the QP backends and the SQP solver.
//! - [`mpc`]: model-predictive control of the full closed-loop model, tracking an offline plan,
//!   in closed loop against [`sim`]'s plant.
//! - [`ocp`]: the lift optimal control problem (explicit position-level loop closures,
//!   actuator-space limits), its transcription and [`ocp::solve_problem`]; [`io`]: problem files
//!   and outputs; [`study`]: studies over many solves (payload capacity). The `sqp-solve` binary (`src/main.rs`) is a thin CLI over these.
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
