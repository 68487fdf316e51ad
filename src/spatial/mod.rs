//! Spatial algebra: rigid transforms, spatial motions, forces and inertias.
//!
//! The entry point here is [`Se3`], the placement of one frame in another, and the three spatial
//! vector types it acts on: [`Motion`] (twists), [`Force`] (wrenches) and [`Inertia`].
//!
//! Conventions (the same as Pinocchio's):
//! - `a_M_b: Se3` maps coordinates in frame `b` to frame `a`: `p_a = R p_b + t`.
//! - A [`Motion`] is the pair (linear, angular) = (v, ω) where `v` is the velocity of the point that
//!   coincides with the origin of the frame it is expressed in; a [`Force`] is (linear, angular) =
//!   (f, n) with `n` the moment about that origin.
//! - When a spatial vector is stored as a 6-vector or a 6-row matrix (Jacobians), the order is
//!   `[linear; angular]`.
//! - Units: metres, radians, seconds, kilograms, newtons.

mod force;
mod inertia;
mod motion;
mod se3;

pub use force::Force;
pub use inertia::Inertia;
pub use motion::Motion;
pub use se3::Se3;

use nalgebra::{Matrix3, Vector3};

/// The skew-symmetric matrix `[w]x` with `[w]x y = w × y`.
#[inline]
pub fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Rotation matrix of angle `angle` (rad) about the unit axis `axis` (Rodrigues' formula).
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let k = skew(axis);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_angle_is_a_rotation_about_its_axis() {
        let axis = Vector3::new(1.0, 2.0, -0.5).normalize();
        let r = axis_angle(&axis, 0.7);
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
        assert!((r * axis - axis).norm() < 1e-14);
        let z = axis_angle(&Vector3::z(), std::f64::consts::FRAC_PI_2);
        assert!((z * Vector3::x() - Vector3::y()).norm() < 1e-15);
    }
}
