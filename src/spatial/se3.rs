//! Rigid transforms.

use super::{axis_angle, Force, Motion};
use nalgebra::{Matrix3, Matrix6, Vector3};
use std::ops::Mul;

/// Placement `a_M_b` of frame `b` in frame `a`: rotation `R` (columns are `b`'s axes in `a`) and
/// translation `t` (origin of `b` in `a`, metres). Points map as `p_a = R p_b + t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    /// Rotation matrix (orthonormal, determinant 1).
    pub rotation: Matrix3<f64>,
    /// Translation in metres.
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity placement.
    #[inline]
    pub fn identity() -> Self {
        Self { rotation: Matrix3::identity(), translation: Vector3::zeros() }
    }

    /// From a rotation matrix and a translation.
    #[inline]
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self { rotation, translation }
    }

    /// A pure translation.
    #[inline]
    pub fn from_translation(translation: Vector3<f64>) -> Self {
        Self { rotation: Matrix3::identity(), translation }
    }

    /// A pure rotation of `angle` rad about the unit vector `axis`.
    #[inline]
    pub fn from_axis_angle(axis: &Vector3<f64>, angle: f64) -> Self {
        Self { rotation: axis_angle(axis, angle), translation: Vector3::zeros() }
    }

    /// URDF `<origin xyz rpy>`: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let rx = axis_angle(&Vector3::x(), rpy[0]);
        let ry = axis_angle(&Vector3::y(), rpy[1]);
        let rz = axis_angle(&Vector3::z(), rpy[2]);
        Self { rotation: rz * ry * rx, translation: Vector3::from(xyz) }
    }

    /// The inverse placement `b_M_a`.
    #[inline]
    #[must_use]
    pub fn inverse(&self) -> Self {
        let rt = self.rotation.transpose();
        Self { rotation: rt, translation: -(rt * self.translation) }
    }

    /// Maps a point given in `b` to `a`.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// Maps a point given in `a` to `b`.
    #[inline]
    pub fn act_inv_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.tr_mul(&(p - self.translation))
    }

    /// Expresses in `a` a motion given in `b`.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let angular = self.rotation * m.angular;
        let linear = self.rotation * m.linear + self.translation.cross(&angular);
        Motion { linear, angular }
    }

    /// Expresses in `b` a motion given in `a`.
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        let angular = self.rotation.tr_mul(&m.angular);
        let linear = self.rotation.tr_mul(&(m.linear - self.translation.cross(&m.angular)));
        Motion { linear, angular }
    }

    /// Expresses in `a` a force given in `b`.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let linear = self.rotation * f.linear;
        let angular = self.rotation * f.angular + self.translation.cross(&linear);
        Force { linear, angular }
    }

    /// Expresses in `b` a force given in `a`.
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        let linear = self.rotation.tr_mul(&f.linear);
        let angular = self.rotation.tr_mul(&(f.angular - self.translation.cross(&f.linear)));
        Force { linear, angular }
    }

    /// The 6×6 motion transform (`[linear; angular]` order): `act_motion(m) = X m`.
    pub fn action_matrix(&self) -> Matrix6<f64> {
        let r = &self.rotation;
        let tr = super::skew(&self.translation) * r;
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&tr);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(r);
        x
    }

    /// True when rotation and translation agree within `tol` (max-norm).
    pub fn is_approx(&self, other: &Self, tol: f64) -> bool {
        (self.rotation - other.rotation).amax() <= tol
            && (self.translation - other.translation).amax() <= tol
    }
}

impl Mul for Se3 {
    type Output = Se3;
    /// Composition `a_M_c = a_M_b * b_M_c`.
    #[inline]
    fn mul(self, rhs: Se3) -> Se3 {
        Se3 {
            rotation: self.rotation * rhs.rotation,
            translation: self.rotation * rhs.translation + self.translation,
        }
    }
}

impl Mul<&Se3> for &Se3 {
    type Output = Se3;
    #[inline]
    fn mul(self, rhs: &Se3) -> Se3 {
        Se3 {
            rotation: self.rotation * rhs.rotation,
            translation: self.rotation * rhs.translation + self.translation,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::{Force, Motion};

    fn sample() -> Se3 {
        Se3::from_xyz_rpy([0.1, -0.2, 0.3], [0.4, -0.5, 0.6])
    }

    #[test]
    fn inverse_composes_to_identity() {
        let m = sample();
        assert!((m * m.inverse()).is_approx(&Se3::identity(), 1e-15));
    }

    #[test]
    fn motion_action_matches_matrix_and_inverse() {
        let m = sample();
        let v = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.3, 0.2, 0.9));
        let w = m.act_motion(&v);
        let x = m.action_matrix() * v.to_vector();
        assert!((w.to_vector() - x).amax() < 1e-14);
        assert!((m.act_inv_motion(&w).to_vector() - v.to_vector()).amax() < 1e-14);
    }

    #[test]
    fn power_is_invariant_under_change_of_frame() {
        let m = sample();
        let v = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.3, 0.2, 0.9));
        let f = Force::new(Vector3::new(0.5, -1.0, 2.0), Vector3::new(0.1, 0.7, -0.4));
        let p = v.dot(&f);
        let p2 = m.act_motion(&v).dot(&m.act_force(&f));
        assert!((p - p2).abs() < 1e-13);
        assert!((m.act_inv_force(&m.act_force(&f)).to_vector() - f.to_vector()).amax() < 1e-14);
    }

    #[test]
    fn rpy_follows_urdf_convention() {
        // Yaw of 90 degrees maps x to y.
        let m = Se3::from_xyz_rpy([0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        assert!((m.rotation * Vector3::x() - Vector3::y()).norm() < 1e-15);
        // Roll then pitch then yaw (fixed axes).
        let m = Se3::from_xyz_rpy([0.0; 3], [0.3, 0.2, 0.1]);
        let r = crate::spatial::axis_angle(&Vector3::z(), 0.1)
            * crate::spatial::axis_angle(&Vector3::y(), 0.2)
            * crate::spatial::axis_angle(&Vector3::x(), 0.3);
        assert!((m.rotation - r).amax() < 1e-15);
    }
}
