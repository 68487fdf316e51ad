//! Closed-form loop solutions of our own models (test helper).
//!
//! The entry points here are [`four_bar_rocker_angle`], [`four_bar_coupler_angle`],
//! [`rrpr_arm_actuator_length`] and [`hybrid_arm_elbow_actuator_length`] (plus the slide,
//! base-pivot and lever-arm functions of both RRPR elbows). Every function returns a
//! spanning-tree joint value exactly as the URDF in `models/` defines it, on the assembly branch
//! reached by continuation from q = 0. Derivations: `models/README.md`; the same formulas in
//! Python (`python_ref/closed_forms.py`) are checked to 1e-10 against a Pinocchio closure by
//! `python_ref/check_closed_forms.py`.
//!
//! # Four-bar (`models/four_bar.urdf`)
//! The mechanism lies in the ground y-z plane; every joint axis is +x, so a positive joint angle
//! turns +y towards +z (counter-clockwise seen from +x) and planar angles are
//! `atan2(z, y)`. Ground pivots O2 = (0, 0) (joint `crank`) and O4 = (0.30, 0) (joint `rocker`);
//! at q = 0 the crank tip (joint `coupler`) is A0 = (0.06, 0.08) and the cut coupler-rocker pin
//! is B0 = (0.30, 0.26). Lengths: crank a = 0.10, coupler b = 0.30, rocker c = 0.26,
//! ground d = 0.30 (m). Grashof crank-rocker, so the closed forms hold for every crank angle.
//!
//! # RRPR elbows (`models/rrpr_arm.urdf`, `models/hybrid_arm.urdf`)
//! Plane: x-z plane of the upper arm; the elbow axis E is +y, so the elbow joint rotates a
//! forearm vector (x, z) to (x cos t + z sin t, -x sin t + z cos t); flexion is negative.
//! C = actuator base pivot relative to E (upper-arm axes), R0 = rod end relative to E in the
//! forearm frame, L0 = URDF origin offset of the slide `elbow_act` (actuator length at q = 0).
//! Actuator length L = `elbow_act` + L0. The base pivot `elbow_act_base` (axis +y, joint frame
//! turned by pi about y) points the actuator along u = (R - C) / L = (-sin b, -cos b).
#![allow(dead_code)]

/// Four-bar ground pivot of the rocker, O4 (y, z) in metres.
pub const FOUR_BAR_O4: [f64; 2] = [0.30, 0.0];
/// Four-bar crank tip at q = 0, A0 (y, z) in metres (ground pivot of the crank: origin).
pub const FOUR_BAR_A0: [f64; 2] = [0.06, 0.08];
/// Four-bar coupler-rocker pin at q = 0, B0 (y, z) in metres.
pub const FOUR_BAR_B0: [f64; 2] = [0.30, 0.26];

fn cross(u: [f64; 2], v: [f64; 2]) -> f64 {
    u[0] * v[1] - u[1] * v[0]
}

/// Angle (rad, in (-pi, pi]) that turns `u` onto `v`.
fn signed_angle(u: [f64; 2], v: [f64; 2]) -> f64 {
    cross(u, v).atan2(u[0] * v[0] + u[1] * v[1])
}

fn sub(u: [f64; 2], v: [f64; 2]) -> [f64; 2] {
    [u[0] - v[0], u[1] - v[1]]
}

fn norm(u: [f64; 2]) -> f64 {
    u[0].hypot(u[1])
}

/// Four-bar crank tip A and coupler-rocker pin B, (y, z) in ground coordinates (m), for the
/// crank joint value `crank` (rad).
///
/// Two-circle intersection: B lies on |B - A| = b and |B - O4| = c, on the left of the directed
/// diagonal A -> O4 (the side of B0 at q = 0, where cross(O4 - A0, B0 - A0) = 0.0624 > 0).
pub fn four_bar_pins(crank: f64) -> ([f64; 2], [f64; 2]) {
    let b_len = norm(sub(FOUR_BAR_B0, FOUR_BAR_A0));
    let c_len = norm(sub(FOUR_BAR_B0, FOUR_BAR_O4));
    let (sn, cs) = crank.sin_cos();
    let a = [FOUR_BAR_A0[0] * cs - FOUR_BAR_A0[1] * sn, FOUR_BAR_A0[0] * sn + FOUR_BAR_A0[1] * cs];
    let d = sub(FOUR_BAR_O4, a);
    let f2 = d[0] * d[0] + d[1] * d[1];
    let f = f2.sqrt();
    let ell = (b_len * b_len - c_len * c_len + f2) / (2.0 * f);
    let h = (b_len * b_len - ell * ell).sqrt();
    let b = [a[0] + (ell * d[0] - h * d[1]) / f, a[1] + (ell * d[1] + h * d[0]) / f];
    (a, b)
}

/// Rocker joint value (rad) of `models/four_bar.urdf` for the crank joint value `crank` (rad):
/// the signed angle from B0 - O4 to B - O4 (positive = counter-clockwise seen from +x).
/// Range over a full crank turn: [-0.0154, 0.8539] rad.
pub fn four_bar_rocker_angle(crank: f64) -> f64 {
    let (_, b) = four_bar_pins(crank);
    signed_angle(sub(FOUR_BAR_B0, FOUR_BAR_O4), sub(b, FOUR_BAR_O4))
}

/// Coupler joint value (rad) of `models/four_bar.urdf` (relative to the crank, not wrapped) for
/// the crank joint value `crank` (rad): the change of the coupler's absolute angle since q = 0
/// (the signed angle from B0 - A0 to B - A, which stays in [-0.104, 0.644] rad for this
/// crank-rocker) minus `crank`. So it decreases by 2 pi per crank turn.
pub fn four_bar_coupler_angle(crank: f64) -> f64 {
    let (a, b) = four_bar_pins(crank);
    signed_angle(sub(FOUR_BAR_B0, FOUR_BAR_A0), sub(b, a)) - crank
}

/// Geometry of an RRPR elbow (see the module doc for the conventions).
#[derive(Debug, Clone, Copy)]
pub struct Rrpr {
    /// Actuator base pivot C relative to the elbow axis E, (x, z) in upper-arm axes (m).
    pub c: [f64; 2],
    /// Rod end R relative to E at q = 0, (x, z) in the forearm frame (m).
    pub r0: [f64; 2],
    /// URDF origin offset of the slide `elbow_act` = actuator length at q = 0 (m).
    pub l0: f64,
}

/// Elbow of `models/rrpr_arm.urdf`.
pub const RRPR_ARM: Rrpr = Rrpr { c: [0.025, 0.21], r0: [0.025, -0.085], l0: 0.295 };

/// Elbow of `models/hybrid_arm.urdf`.
pub const HYBRID_ARM_ELBOW: Rrpr = Rrpr { c: [0.028, 0.22], r0: [0.028, -0.085], l0: 0.305 };

impl Rrpr {
    /// Angle from R0 - E to C - E, gamma0 = atan2(c_z, c_x) - atan2(r_z, r_x) (rad, in (0, pi)).
    /// At elbow angle t the angle C-E-R is gamma0 + t.
    pub fn gamma0(&self) -> f64 {
        self.c[1].atan2(self.c[0]) - self.r0[1].atan2(self.r0[0])
    }

    /// Rod end R - E in upper-arm axes at elbow angle `elbow` (rad).
    pub fn rod_end(&self, elbow: f64) -> [f64; 2] {
        let (sn, cs) = elbow.sin_cos();
        let [x, z] = self.r0;
        [x * cs + z * sn, -x * sn + z * cs]
    }

    /// Actuator length (m), law of cosines: L^2 = r^2 + e^2 - 2 r e cos(gamma0 + elbow), with
    /// r = |R0|, e = |C|.
    pub fn length(&self, elbow: f64) -> f64 {
        let (r, e) = (norm(self.r0), norm(self.c));
        (r * r + e * e - 2.0 * r * e * (self.gamma0() + elbow).cos()).sqrt()
    }

    /// Lever arm dL/d(elbow) (m/rad) = r e sin(gamma0 + elbow) / L: the distance from the elbow
    /// axis to the actuator line, positive (the actuator shortens as the elbow flexes).
    pub fn lever(&self, elbow: f64) -> f64 {
        let (r, e) = (norm(self.r0), norm(self.c));
        r * e * (self.gamma0() + elbow).sin() / self.length(elbow)
    }

    /// Slide joint value `elbow_act` (m) = L - L0.
    pub fn slide(&self, elbow: f64) -> f64 {
        self.length(elbow) - self.l0
    }

    /// Base pivot joint value `elbow_act_base` (rad): b = atan2(-u_x, -u_z), u = (R - C) / L.
    pub fn base_angle(&self, elbow: f64) -> f64 {
        let u = sub(self.rod_end(elbow), self.c);
        (-u[0]).atan2(-u[1])
    }
}

/// Actuator length (m) of `models/rrpr_arm.urdf` at elbow angle `elbow` (rad) = `elbow_act` +
/// 0.295. 0.295 m at 0, 0.17431 m at -1.8.
pub fn rrpr_arm_actuator_length(elbow: f64) -> f64 {
    RRPR_ARM.length(elbow)
}

/// Lever arm dL/d(elbow) (m/rad) of `models/rrpr_arm.urdf`: 25.0 mm at 0, max 88.6 mm.
pub fn rrpr_arm_actuator_lever(elbow: f64) -> f64 {
    RRPR_ARM.lever(elbow)
}

/// Spanning-tree value of the slide `elbow_act` (m) of `models/rrpr_arm.urdf`.
pub fn rrpr_arm_elbow_act(elbow: f64) -> f64 {
    RRPR_ARM.slide(elbow)
}

/// Spanning-tree value of the base pivot `elbow_act_base` (rad) of `models/rrpr_arm.urdf`.
pub fn rrpr_arm_elbow_act_base(elbow: f64) -> f64 {
    RRPR_ARM.base_angle(elbow)
}

/// Elbow actuator length (m) of `models/hybrid_arm.urdf` at elbow angle `elbow` (rad) =
/// `elbow_act` + 0.305. 0.305 m at 0, 0.18005 m at -1.8.
pub fn hybrid_arm_elbow_actuator_length(elbow: f64) -> f64 {
    HYBRID_ARM_ELBOW.length(elbow)
}

/// Lever arm dL/d(elbow) (m/rad) of `models/hybrid_arm.urdf`: 28.0 mm at 0, max 89.5 mm.
pub fn hybrid_arm_elbow_actuator_lever(elbow: f64) -> f64 {
    HYBRID_ARM_ELBOW.lever(elbow)
}

/// Spanning-tree value of the slide `elbow_act` (m) of `models/hybrid_arm.urdf`.
pub fn hybrid_arm_elbow_act(elbow: f64) -> f64 {
    HYBRID_ARM_ELBOW.slide(elbow)
}

/// Spanning-tree value of the base pivot `elbow_act_base` (rad) of `models/hybrid_arm.urdf`.
pub fn hybrid_arm_elbow_act_base(elbow: f64) -> f64 {
    HYBRID_ARM_ELBOW.base_angle(elbow)
}
