//! Spatial motion vectors (twists, spatial accelerations, joint motion subspaces).

use super::Force;
use nalgebra::{Vector3, Vector6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A spatial motion (v, ω) expressed in some frame: `linear` is the velocity (m/s) of the point at
/// that frame's origin, `angular` the angular velocity (rad/s).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    /// Linear part v.
    pub linear: Vector3<f64>,
    /// Angular part ω.
    pub angular: Vector3<f64>,
}

impl Motion {
    /// From its linear and angular parts.
    #[inline]
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// The zero motion.
    #[inline]
    pub fn zero() -> Self {
        Self { linear: Vector3::zeros(), angular: Vector3::zeros() }
    }

    /// As a 6-vector `[linear; angular]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    /// From a 6-vector `[linear; angular]`.
    #[inline]
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self { linear: Vector3::new(x[0], x[1], x[2]), angular: Vector3::new(x[3], x[4], x[5]) }
    }

    /// Motion cross product `self × m` (the spatial "×" of Featherstone).
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
            angular: self.angular.cross(&m.angular),
        }
    }

    /// Dual cross product `self ×* f` acting on a force.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            linear: self.angular.cross(&f.linear),
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
        }
    }

    /// Power pairing `v · f + ω · n` (W).
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }
}

impl Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion { linear: self.linear + o.linear, angular: self.angular + o.angular }
    }
}

impl Sub for Motion {
    type Output = Motion;
    #[inline]
    fn sub(self, o: Motion) -> Motion {
        Motion { linear: self.linear - o.linear, angular: self.angular - o.angular }
    }
}

impl AddAssign for Motion {
    #[inline]
    fn add_assign(&mut self, o: Motion) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}

impl SubAssign for Motion {
    #[inline]
    fn sub_assign(&mut self, o: Motion) {
        self.linear -= o.linear;
        self.angular -= o.angular;
    }
}

impl Neg for Motion {
    type Output = Motion;
    #[inline]
    fn neg(self) -> Motion {
        Motion { linear: -self.linear, angular: -self.angular }
    }
}

impl Mul<f64> for Motion {
    type Output = Motion;
    #[inline]
    fn mul(self, s: f64) -> Motion {
        Motion { linear: self.linear * s, angular: self.angular * s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_products_are_dual() {
        // (m1 × m2) · f = -m2 · (m1 ×* f)
        let m1 = Motion::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(-0.7, 0.4, 0.5));
        let m2 = Motion::new(Vector3::new(1.1, -0.2, 0.6), Vector3::new(0.3, 0.8, -0.5));
        let f = Force::new(Vector3::new(2.0, 1.0, -1.0), Vector3::new(0.2, -0.1, 0.4));
        let lhs = m1.cross(&m2).dot(&f);
        let rhs = -m2.dot(&m1.cross_force(&f));
        assert!((lhs - rhs).abs() < 1e-14);
        assert!(m1.cross(&m1).to_vector().amax() < 1e-16);
    }
}
