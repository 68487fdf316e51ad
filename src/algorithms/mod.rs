//! Rigid-body algorithms: free functions on `(&Model, &mut Data, ...)`.
//!
//! The entry point here is [`rnea`] (inverse dynamics); see also [`forward_kinematics`] and
//! [`update_frame_placements`] for placements, [`compute_joint_jacobians`] + [`frame_jacobian`]
//! for Jacobians, [`crba`] for the mass matrix and [`compute_rnea_derivatives`] for ∂τ/∂q and
//! ∂τ/∂v, [`constrained_forward_dynamics`] for the accelerations of a closed-loop model and
//! [`project_onto_loops`] to put a state back on its loop manifold. Every algorithm writes its
//! results into [`crate::model::Data`] and allocates nothing. Above them, [`assemble`] closes the
//! loops, [`compute_actuation_map`] maps independent joints to actuators, and [`sweep_report`] /
//! [`limits_table`] give the joint capacities the actuators imply over a range of motion.

mod actuation;
mod actuation_sweep;
mod assembly;
mod closure;
mod closure_derivatives;
mod constrained_dynamics;
mod crba;
#[cfg(test)]
pub(crate) mod fixtures;
mod jacobian;
mod kinematics;
mod loop_projection;
mod rnea;
mod rnea_derivatives;
mod rnea_second_derivatives;

pub use actuation::{
    compute_actuation_map, implied_joint_limits, map_independent_trajectory, ActuationBlock,
    ActuationError, ActuationMap, ActuatorTrajectory, ImpliedJointLimit,
};
pub use actuation_sweep::{
    limits_table, sweep_report, LimitsTableRow, SweepPoint, SweepReport, MAX_SWEEP_STEPS,
};
pub use assembly::{assemble, check_within_limits, Assembly, AssemblyError, AssemblySettings};
pub use closure::{compute_loop_jacobian, loop_residual, loop_velocity_and_drift};
pub use closure_derivatives::compute_loop_jacobian_transpose_derivative;
pub use constrained_dynamics::{constrained_forward_dynamics, ConstrainedDynamicsError};
pub use crba::crba;
pub use jacobian::{compute_joint_jacobians, frame_jacobian, ReferenceFrame};
pub use kinematics::{
    compute_joint_axes, forward_kinematics, frame_placement, joint_motion, motion_subspace,
    update_frame_placements,
};
pub use loop_projection::{project_onto_loops, Projection, ProjectionSettings};
pub use rnea::{rnea, rnea_with_external_forces};
pub use rnea_derivatives::{
    compute_rnea_derivatives, compute_rnea_derivatives_with_external_forces,
};
pub use rnea_second_derivatives::compute_rnea_velocity_hessian;
