"""Closed-form loop solutions of our models (mirror of tests/common/closed_form.rs).

The entry points here are `four_bar_rocker_angle`, `four_bar_coupler_angle`,
`rrpr_arm_*` and `hybrid_arm_elbow_*`. Every function returns a spanning-tree joint value exactly
as the URDF defines it (continuation from q = 0), see models/README.md for the derivations.

Four-bar (models/four_bar.urdf): plane y-z, every joint axis +x, angles counter-clockwise seen
from +x (phi = atan2(z, y)). Ground pivots O2 = (0, 0), O4 = (0.30, 0); at q = 0 the crank tip is
A0 = (0.06, 0.08) and the coupler-rocker pin B0 = (0.30, 0.26).

RRPR elbows: plane x-z of the upper arm, elbow axis +y, so a rotation by theta maps a forearm
vector (x, z) to (x cos t + z sin t, -x sin t + z cos t) (flexion is negative). C = actuator base
pivot relative to the elbow axis E (upper-arm frame), R0 = rod end relative to E (forearm
frame), L0 = URDF origin offset of the slide = actuator length at q = 0.
"""

import math

# ----- four-bar -------------------------------------------------------------------------------
FB_O4 = (0.30, 0.0)
FB_A0 = (0.06, 0.08)
FB_B0 = (0.30, 0.26)
FB_A = math.hypot(FB_A0[0], FB_A0[1])  # crank 0.10
FB_B = math.hypot(FB_B0[0] - FB_A0[0], FB_B0[1] - FB_A0[1])  # coupler 0.30
FB_C = math.hypot(FB_B0[0] - FB_O4[0], FB_B0[1] - FB_O4[1])  # rocker 0.26
FB_D = FB_O4[0]  # ground 0.30


def _cross(u, v):
    return u[0] * v[1] - u[1] * v[0]


def _signed_angle(u, v):
    """Angle that turns u onto v, in (-pi, pi]."""
    return math.atan2(_cross(u, v), u[0] * v[0] + u[1] * v[1])


def four_bar_pins(crank):
    """Crank tip A and coupler-rocker pin B (y, z) in ground coordinates, two-circle method.

    B is the intersection of the circle |B - A| = b with |B - O4| = c on the left of the
    directed diagonal A -> O4 (the side of B0 at q = 0: cross(O4 - A0, B0 - A0) = 0.0624 > 0).
    """
    cs, sn = math.cos(crank), math.sin(crank)
    a = (FB_A0[0] * cs - FB_A0[1] * sn, FB_A0[0] * sn + FB_A0[1] * cs)
    dy, dz = FB_O4[0] - a[0], FB_O4[1] - a[1]
    f2 = dy * dy + dz * dz
    f = math.sqrt(f2)
    ell = (FB_B * FB_B - FB_C * FB_C + f2) / (2.0 * f)
    h = math.sqrt(FB_B * FB_B - ell * ell)
    b = (a[0] + (ell * dy - h * dz) / f, a[1] + (ell * dz + h * dy) / f)
    return a, b


def four_bar_rocker_angle(crank):
    """Rocker joint value (rad) for the crank joint value `crank` (rad)."""
    _, b = four_bar_pins(crank)
    return _signed_angle((FB_B0[0] - FB_O4[0], FB_B0[1] - FB_O4[1]), (b[0] - FB_O4[0], b[1] - FB_O4[1]))


def four_bar_rocker_angle_freudenstein(crank):
    """Same as `four_bar_rocker_angle`, from Freudenstein's equation (independent derivation).

    With absolute angles phi2 (crank), phi4 (rocker) from the ground line O2 -> O4:
    K1 cos phi4 - K2 cos phi2 + K3 = cos(phi2 - phi4), K1 = d/a, K2 = d/c,
    K3 = (a^2 - b^2 + c^2 + d^2) / (2 a c). Written as P cos phi4 + Q sin phi4 = R with
    P = cos phi2 - K1 < 0, Q = sin phi2, R = K3 - K2 cos phi2:
    phi4 = pi + atan2(-Q, -P) - acos(R / sqrt(P^2 + Q^2)) (the minus branch holds q = 0).
    """
    a, b, c, d = FB_A, FB_B, FB_C, FB_D
    k1, k2, k3 = d / a, d / c, (a * a - b * b + c * c + d * d) / (2.0 * a * c)
    phi2 = math.atan2(FB_A0[1], FB_A0[0]) + crank
    p, q, r = math.cos(phi2) - k1, math.sin(phi2), k3 - k2 * math.cos(phi2)
    phi4 = math.pi + math.atan2(-q, -p) - math.acos(r / math.hypot(p, q))
    return phi4 - math.atan2(FB_B0[1] - FB_O4[1], FB_B0[0] - FB_O4[0])


def four_bar_coupler_angle(crank):
    """Coupler joint value (rad, relative to the crank, unwrapped) for the crank value (rad).

    = change of the coupler's absolute angle since q = 0 (always within (-pi, pi) for this
    crank-rocker) minus the crank value.
    """
    a, b = four_bar_pins(crank)
    u0 = (FB_B0[0] - FB_A0[0], FB_B0[1] - FB_A0[1])
    return _signed_angle(u0, (b[0] - a[0], b[1] - a[1])) - crank


# ----- RRPR elbows ------------------------------------------------------------------------------
class Rrpr:
    """RRPR elbow geometry; see the module doc for the conventions."""

    def __init__(self, c, r0, l0):
        self.c, self.r0, self.l0 = c, r0, l0
        self.e = math.hypot(*c)
        self.r = math.hypot(*r0)
        # gamma0 = angle from R0 - E to C - E (atan2(z, x) of C minus that of R0), in (0, pi)
        self.gamma0 = math.atan2(c[1], c[0]) - math.atan2(r0[1], r0[0])

    def rod_end(self, elbow):
        cs, sn = math.cos(elbow), math.sin(elbow)
        x, z = self.r0
        return (x * cs + z * sn, -x * sn + z * cs)

    def length(self, elbow):
        """Actuator length L (m): L^2 = r^2 + e^2 - 2 r e cos(gamma0 + elbow)."""
        g = self.gamma0 + elbow
        return math.sqrt(self.r**2 + self.e**2 - 2.0 * self.r * self.e * math.cos(g))

    def lever(self, elbow):
        """dL/d(elbow) (m/rad) = r e sin(gamma0 + elbow) / L."""
        return self.r * self.e * math.sin(self.gamma0 + elbow) / self.length(elbow)

    def slide(self, elbow):
        """Prismatic joint value (m) = L - L0."""
        return self.length(elbow) - self.l0

    def base_angle(self, elbow):
        """Actuator base pivot joint value (rad): u = (R - C) / L = (-sin b, -cos b)."""
        rx, rz = self.rod_end(elbow)
        ux, uz = rx - self.c[0], rz - self.c[1]
        return math.atan2(-ux, -uz)


RRPR_ARM = Rrpr(c=(0.025, 0.21), r0=(0.025, -0.085), l0=0.295)
HYBRID_ARM_ELBOW = Rrpr(c=(0.028, 0.22), r0=(0.028, -0.085), l0=0.305)
