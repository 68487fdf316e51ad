//! Spatial inertia of a rigid body.

use super::{skew, Force, Motion, Se3};
use nalgebra::{Matrix3, Matrix6, Vector3};
use std::ops::{Add, AddAssign, Mul};

/// Spatial inertia of a rigid body expressed in some frame: mass (kg), centre of mass `lever` (m,
/// in that frame) and the rotational inertia about the centre of mass (kg m², axes of that frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the frame of expression (m).
    pub lever: Vector3<f64>,
    /// Rotational inertia about the centre of mass (kg m²), symmetric.
    pub inertia: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// From mass, centre of mass and the rotational inertia about the centre of mass.
    #[inline]
    pub fn new(mass: f64, lever: Vector3<f64>, inertia: Matrix3<f64>) -> Self {
        Self { mass, lever, inertia }
    }

    /// The inertia of nothing.
    #[inline]
    pub fn zero() -> Self {
        Self { mass: 0.0, lever: Vector3::zeros(), inertia: Matrix3::zeros() }
    }

    /// A point mass `mass` located at `position`.
    #[inline]
    pub fn point_mass(mass: f64, position: Vector3<f64>) -> Self {
        Self { mass, lever: position, inertia: Matrix3::zeros() }
    }

    /// Expresses in frame `a` an inertia given in frame `b`, with `m = a_M_b`.
    #[inline]
    pub fn transformed(&self, m: &Se3) -> Inertia {
        Inertia {
            mass: self.mass,
            lever: m.act_point(&self.lever),
            inertia: m.rotation * self.inertia * m.rotation.transpose(),
        }
    }

    /// Rotational inertia about the frame origin (kg m²).
    pub fn inertia_about_origin(&self) -> Matrix3<f64> {
        let c = skew(&self.lever);
        self.inertia - c * c * self.mass
    }

    /// The 6×6 matrix in `[linear; angular]` order: `(self * m).to_vector() = matrix() * m.to_vector()`.
    pub fn matrix(&self) -> Matrix6<f64> {
        let c = skew(&self.lever);
        let mc = c * self.mass;
        let mut y = Matrix6::zeros();
        y.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * self.mass));
        y.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-mc));
        y.fixed_view_mut::<3, 3>(3, 0).copy_from(&mc);
        y.fixed_view_mut::<3, 3>(3, 3).copy_from(&(self.inertia - mc * c));
        y
    }
}

impl Mul<&Motion> for &Inertia {
    type Output = Force;
    /// Momentum `Y m` of the body moving with `m`.
    #[inline]
    fn mul(self, m: &Motion) -> Force {
        let linear = (m.linear - self.lever.cross(&m.angular)) * self.mass;
        let angular = self.inertia * m.angular + self.lever.cross(&linear);
        Force { linear, angular }
    }
}

impl Add for Inertia {
    type Output = Inertia;
    /// Inertia of the rigid union of two bodies (both expressed in the same frame).
    fn add(self, o: Inertia) -> Inertia {
        let mass = self.mass + o.mass;
        if mass <= 0.0 {
            return Inertia { mass, lever: Vector3::zeros(), inertia: self.inertia + o.inertia };
        }
        let lever = (self.lever * self.mass + o.lever * o.mass) / mass;
        let d1 = skew(&(self.lever - lever));
        let d2 = skew(&(o.lever - lever));
        let inertia = self.inertia + o.inertia - d1 * d1 * self.mass - d2 * d2 * o.mass;
        Inertia { mass, lever, inertia }
    }
}

impl AddAssign for Inertia {
    fn add_assign(&mut self, o: Inertia) {
        *self = *self + o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body() -> Inertia {
        let i = Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25);
        Inertia::new(2.5, Vector3::new(0.1, -0.2, 0.05), i)
    }

    #[test]
    fn matrix_matches_momentum() {
        let y = body();
        let v = Motion::new(Vector3::new(0.3, -1.0, 0.2), Vector3::new(0.5, 0.1, -0.7));
        let h = &y * &v;
        assert!((y.matrix() * v.to_vector() - h.to_vector()).amax() < 1e-14);
    }

    #[test]
    fn transform_is_congruence_of_matrix() {
        let y = body();
        let m = Se3::from_xyz_rpy([0.2, 0.1, -0.3], [0.3, -0.2, 1.1]);
        // Y_a = X^-T Y_b X^-1 with X the motion transform a_X_b.
        let xinv = m.inverse().action_matrix();
        let expected = xinv.transpose() * y.matrix() * xinv;
        assert!((y.transformed(&m).matrix() - expected).amax() < 1e-13);
    }

    #[test]
    fn sum_of_inertias_is_sum_of_matrices() {
        let a = body();
        let b = Inertia::new(
            0.7,
            Vector3::new(-0.3, 0.4, 0.1),
            Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.03)),
        );
        assert!(((a + b).matrix() - a.matrix() - b.matrix()).amax() < 1e-14);
    }
}
