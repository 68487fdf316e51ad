//! Model-predictive control of the full closed-loop robot: a receding-horizon controller that
//! tracks an offline plan, run in closed loop against the plant simulator ([`crate::sim`]).
//!
//! The entry point here is [`Mpc`]: [`Mpc::new`] takes the lift problem (the controller's model,
//! its actuator limits and cost structure), the offline plan (a solution of that problem) and the
//! [`MpcSettings`] of the problem file's `[mpc]` table; [`Mpc::tick`] turns a measured state into
//! actuator commands. [`run_closed_loop`] and [`run_open_loop`] run a controller, or the plan's
//! efforts alone, against a [`crate::sim::Plant`].
//!
//! # The receding-horizon problem (our choice)
//! A lift has a terminal target and a nominal duration T. We keep the horizon **fixed** (N
//! intervals of one tick each) and make the controller **track the offline plan**: every knot k
//! of the horizon starting at time t carries the plan's references at time t + k h (tracked frame
//! positions, independent joint positions and velocities, actuator efforts: [`Reference`]), and
//! past T the reference **holds** the plan's final configuration at rest with its static holding
//! efforts (a hold phase of [`MpcSettings::hold`]). The last knot of every horizon is weighted as
//! a terminal cost toward the plan's state there. The dynamics, position-level loop closures and
//! actuator-space limits are those of the offline problem, on the full model.
//!
//! Why not the offline cost with a shrinking horizon: the first horizons would be as long as the
//! whole lift (N = 120 for RH5), far beyond a 10 ms budget, and the last ones degenerate to a few
//! knots; the hold after T needs a fixed horizon anyway. Why not the offline cost on a fixed short
//! horizon: its running terms pull toward the final target with a weight meant for a whole
//! lift, so a 0.2 s horizon sees no reason to follow the plan's timing. The plan already is the
//! optimal use of the actuators over the whole lift (computed in about 1.5 s); the controller's
//! job is to keep the robot on it despite model mismatch and pushes.
//!
//! **Offset-free tracking.** A payload heavier than modelled is a constant extra load; a
//! tracking controller without integral action settles with an offset proportional to it. A
//! disturbance observer ([`DisturbanceObserver`]) estimates the generalized effort the model
//! lacks from the measured motion, and the controller's model includes it as a constant effort
//! over the horizon.
//!
//! # The real-time iteration
//! Each tick: project the measured `(q, v)` onto the loop manifold
//! ([`crate::algorithms::project_onto_loops`]); update the disturbance estimate; shift the
//! previous solution one tick earlier (the last interval repeated); linearize the horizon's
//! transcription ([`crate::ocp::EulerTranscription`], Gauss-Newton Hessian) at that point and
//! solve the QP with the structured Riccati interior point ([`crate::ocp::OcpQpSolver`]) within
//! [`MpcSettings::qp_iterations`] iterations; take the full step. The command is the first
//! interval's efforts (within the actuator limits by construction, clamped against round-off).
//! The first tick runs [`MpcSettings::initial_iterations`] iterations from the plan (the robot
//! waits at rest). A step that is not finite, comes from a failed QP or puts the first efforts
//! outside the limits is rejected (the shifted previous solution is kept, and the tick says so).
//!
//! **A known actuator delay** of d ticks ([`MpcSettings::delay`]): the command sent now acts d
//! ticks later, so each tick first predicts the measured state d ticks ahead through the
//! commands still in flight (the controller's model as a [`crate::sim::Plant`]) and plans from
//! that state and time.

mod closed_loop;
mod controller;
mod observer;
mod reference;
mod rti;
mod settings;

pub use closed_loop::{run_closed_loop, run_open_loop, Percentiles, Run, RunSummary, TickLog};
pub use controller::{Mpc, MpcStep, Prediction, TickStats};
pub use observer::DisturbanceObserver;
pub use reference::Reference;
pub use rti::{RtiQp, RtiStats, RtiTiming};
pub use settings::MpcSettings;
