//! Plant simulator: the closed-loop robot as a controller meets it.
//!
//! The entry point here is [`Plant`]: [`Plant::new`] puts a model in a start state (projected
//! onto its loop manifold), [`Plant::advance`] applies one actuator command for one control tick
//! and integrates the constrained forward dynamics
//! ([`crate::algorithms::constrained_forward_dynamics`]) over it at [`PlantSettings::dt`]
//! (1 kHz by default), projecting the state onto the loop manifold after every integration step
//! ([`crate::algorithms::project_onto_loops`]), so the plant's loops stay closed to round-off.
//! The plant shares nothing with an optimizer's transcription: it integrates the
//! acceleration-level loop dynamics with its own integrator (RK4 by default) and step.
//!
//! Mismatch and disturbances, all deterministic for a given seed:
//! - a different model: build the plant from other payloads ([`payload_scaled_model`]);
//! - an actuator delay of whole ticks ([`PlantSettings::actuator_delay`]);
//! - Gaussian effort noise per actuator and integration step ([`Plant::set_effort_noise`]);
//! - external force pulses on frames ([`Push`], [`Plant::add_push`]).

mod disturbance;
mod plant;

pub use disturbance::{add_frame_force, payload_scaled_model, GaussianNoise, Push};
pub use plant::{Integrator, Plant, PlantSettings, TickRecord, MAX_HALVINGS};
