"""CasADi (SX) kinematics, inverse dynamics and loop residuals: the entry point here is `Dynamics`.

`Dynamics(model, loops)` builds, once and on demand, `casadi.Function`s over SX that can be called
numerically (DM / numpy), symbolically (SX or MX), or mapped (`f.map(N)`):

- `rnea`            (q, v, a) -> tau               inverse dynamics with gravity, N m or N
- `rnea_fext(fr)`   (q, v, a, fext) -> tau          fext (6 x K): wrench [force; torque] on frame
                                                    fr[k] at its origin, in fr[k]'s axes
- `mass_matrix`     (q) -> M                        joint-space inertia, tau = M a + b(q, v)
- `fk(frames)`      (q) -> p (3 x K), R (3 x 3K)    world placement of frames: p[:, k], R[:, 3k:3k+3]
- `phi`             (q) -> phi (n_rows)             loop residuals (m), rows named `row_names`
- `phi_jac`         (q) -> phi, J (n_rows x nq)     residuals and their Jacobian (casadi.jacobian)
- `id_residual(act)` (q, v, a, u, lam) -> r         RNEA(q, v, a) - S^T u - J^T lam, u on joints `act`

Everything is in the world frame of the URDF root (fixed base) with gravity `gravity` (m/s^2,
default [0, 0, -9.81]). The recursion works in body frames with 3x3 rotations and 3-vectors (no 4x4
products); sin and cos of each joint angle are formed once, and joint axes that are +-x, +-y, +-z
give sparse rotations, so the RH5v2 graphs stay small.

Loop residual (formats.md): phi_i = axis_i . (R_ref^T (p_P - p_ref) - r0), with
r0 = R_ref(0)^T (p_P(0) - p_ref(0)) from the ORIGINAL URDF at q = 0 (locked joints at 0 too), see
model.py.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from .loops import LoopSet
from .model import Model


def _dm(m: np.ndarray) -> ca.DM:
    """Constant matrix with exact zeros dropped from the sparsity, so they cost no operations."""
    return ca.sparsify(ca.DM(np.asarray(m, dtype=float)))


def _unit_axis(axis: np.ndarray) -> tuple[int, float] | None:
    """(k, sign) if axis is exactly sign * e_k, else None."""
    for k in range(3):
        if abs(axis[k]) == 1.0 and np.count_nonzero(axis) == 1:
            return k, float(np.sign(axis[k]))
    return None


def _joint_rotation(axis: np.ndarray, c, s) -> ca.SX:
    """Rotation about unit `axis` with cos = c, sin = s (sparse for coordinate axes)."""
    ua = _unit_axis(axis)
    r = ca.SX(3, 3)
    if ua is not None:
        k, sign = ua
        i, j = (k + 1) % 3, (k + 2) % 3
        r[k, k] = 1.0
        r[i, i] = c
        r[j, j] = c
        r[i, j] = -sign * s
        r[j, i] = sign * s
        return r
    a = np.asarray(axis, dtype=float)
    ax = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return c * _dm(np.eye(3)) + s * _dm(ax) + (1.0 - c) * _dm(np.outer(a, a))


def _cross(a, b):
    return ca.cross(a, b)


class _Kinematics:
    """Per-joint relative placements for one q expression, with memoised world placements."""

    def __init__(self, model: Model, q):
        self.model = model
        self.E: list = []  # rotation of body i in its parent body frame (3x3)
        self.r: list = []  # origin of body i in its parent body frame (3)
        for i, j in enumerate(model.joints):
            rp, pp = _dm(j.rotation), _dm(j.translation)
            if j.kind == "R":
                c, s = ca.cos(q[i]), ca.sin(q[i])
                self.E.append(ca.mtimes(rp, _joint_rotation(j.axis, c, s)))
                self.r.append(pp)
            else:
                self.E.append(rp)
                self.r.append(pp + ca.mtimes(rp, _dm(j.axis)) * q[i])
        self._world: dict[int, tuple] = {}

    def world(self, body: int):
        """(R, p) of body `body` in the world (-1: universe)."""
        if body < 0:
            return None, None
        if body not in self._world:
            parent = self.model.joints[body].parent
            rpar, ppar = self.world(parent)
            if rpar is None:
                self._world[body] = (self.E[body], self.r[body])
            else:
                self._world[body] = (ca.mtimes(rpar, self.E[body]), ppar + ca.mtimes(rpar, self.r[body]))
        return self._world[body]

    def frame(self, name: str):
        """(R, p) of frame `name` in the world."""
        fr = self.model.frame(name)
        rb, pb = self.world(fr.body)
        if rb is None:
            return _dm(fr.rotation), _dm(fr.translation)
        return ca.mtimes(rb, _dm(fr.rotation)), pb + ca.mtimes(rb, _dm(fr.translation))


class Dynamics:
    """SX functions of `model` (and of `loops`, if given). Build cost is paid on first access of each
    function; `build_times` records the seconds each took."""

    def __init__(self, model: Model, loops: LoopSet | None = None, gravity=(0.0, 0.0, -9.81)):
        self.model = model
        self.loops = loops
        if loops is not None:
            loops.check(model)
        self.gravity = np.asarray(gravity, dtype=float).reshape(3)
        n = model.nq
        self.q = ca.SX.sym("q", n)
        self.v = ca.SX.sym("v", n)
        self.a = ca.SX.sym("a", n)
        self._kin = _Kinematics(model, self.q)
        self._cache: dict = {}
        self.build_times: dict[str, float] = {}

    # ---------------------------------------------------------------- expression builders (SX in)
    def placement_expr(self, q, frame: str):
        """(R 3x3, p 3) of `frame` in the world as SX expressions of the SX vector q."""
        kin = self._kin if q is self.q else _Kinematics(self.model, q)
        return kin.frame(frame)

    def rnea_expr(self, q, v, a, fext: dict | None = None, gravity=None):
        """Inverse dynamics tau (SX, nq) at SX vectors q, v, a.

        `fext`: frame name -> 6-vector wrench [force; torque] (SX or numbers) acting on that frame's
        body at the frame origin, in the frame's axes. Newton-Euler in body frames: spatial velocity
        (w, v) and acceleration of each body origin, momentum h = I v, f = I a + v x* h - f_ext,
        tau_i = S_i^T f_i, forces passed to the parent by the transposed motion transform.
        """
        m = self.model
        kin = self._kin if q is self.q else _Kinematics(m, q)
        g = self.gravity if gravity is None else np.asarray(gravity, dtype=float)
        nb = m.nq
        w, vl, al, aa = [None] * nb, [None] * nb, [None] * nb, [None] * nb
        fl, fa = [None] * nb, [None] * nb
        ext: dict[int, tuple] = {}
        for name, wrench in (fext or {}).items():
            fr = m.frame(name)
            if fr.body < 0:
                continue  # a wrench on the fixed base does not enter tau
            f6 = ca.vertcat(*[wrench[k] for k in range(6)]) if not isinstance(wrench, (ca.SX, ca.MX)) else wrench
            force = ca.mtimes(_dm(fr.rotation), f6[0:3])
            torque = ca.mtimes(_dm(fr.rotation), f6[3:6]) + _cross(_dm(fr.translation), force)
            if fr.body in ext:
                force, torque = force + ext[fr.body][0], torque + ext[fr.body][1]
            ext[fr.body] = (force, torque)
        for i, j in enumerate(m.joints):
            Et, r = kin.E[i].T, kin.r[i]
            sw = _dm(j.axis) if j.kind == "R" else ca.DM.zeros(3, 1)
            sv = _dm(j.axis) if j.kind == "P" else ca.DM.zeros(3, 1)
            p = j.parent
            if p < 0:
                w_i = sw * v[i]
                v_i = sv * v[i]
                aa_i = sw * a[i]
                al_i = ca.mtimes(Et, _dm(-g)) + sv * a[i]
            else:
                w_i = ca.mtimes(Et, w[p]) + sw * v[i]
                v_i = ca.mtimes(Et, vl[p] + _cross(w[p], r)) + sv * v[i]
                aa_i = ca.mtimes(Et, aa[p]) + sw * a[i]
                al_i = ca.mtimes(Et, al[p] + _cross(aa[p], r)) + sv * a[i]
            # velocity-product terms v_i x (S qd)
            if j.kind == "R":
                aa_i = aa_i + _cross(w_i, sw * v[i])
                al_i = al_i + _cross(v_i, sw * v[i])
            else:
                al_i = al_i + _cross(w_i, sv * v[i])
            w[i], vl[i], aa[i], al[i] = w_i, v_i, aa_i, al_i
            ine = m.inertias[i]
            mass, h, io = ine.mass, _dm(ine.first_moment), _dm(ine.rot_origin)
            # momentum about the body origin: linear m v - h x w, angular Io w + h x v
            p_lin = mass * v_i - _cross(h, w_i)
            p_ang = ca.mtimes(io, w_i) + _cross(h, v_i)
            f_lin = mass * al_i - _cross(h, aa_i) + _cross(w_i, p_lin)
            f_ang = ca.mtimes(io, aa_i) + _cross(h, al_i) + _cross(w_i, p_ang) + _cross(v_i, p_lin)
            if i in ext:
                f_lin, f_ang = f_lin - ext[i][0], f_ang - ext[i][1]
            fl[i], fa[i] = f_lin, f_ang
        tau = [None] * nb
        for i in range(nb - 1, -1, -1):
            j = m.joints[i]
            tau[i] = ca.dot(_dm(j.axis), fa[i] if j.kind == "R" else fl[i])
            p = j.parent
            if p >= 0:
                E, r = kin.E[i], kin.r[i]
                f_par = ca.mtimes(E, fl[i])
                fl[p] = fl[p] + f_par
                fa[p] = fa[p] + ca.mtimes(E, fa[i]) + _cross(r, f_par)
        return ca.vertcat(*tau) if nb else ca.SX(0, 1)

    def phi_expr(self, q):
        """Loop residuals (SX, n_rows) at SX vector q; empty without loops."""
        if self.loops is None or not self.loops.loops:
            return ca.SX(0, 1)
        kin = self._kin if q is self.q else _Kinematics(self.model, q)
        rows = []
        for lp in self.loops.loops:
            fp, fr = self.model.frame(lp.point_frame), self.model.frame(lp.reference_frame)
            p0 = fp.zero_translation + fp.zero_rotation @ lp.point_offset
            r0 = fr.zero_rotation.T @ (p0 - fr.zero_translation)
            rp, pp = kin.frame(lp.point_frame)
            rr, pr = kin.frame(lp.reference_frame)
            point = pp + ca.mtimes(rp, _dm(lp.point_offset))
            rel = ca.mtimes(rr.T, point - pr) - _dm(r0)
            rows.append(ca.mtimes(_dm(lp.axes), rel))
        return ca.vertcat(*rows)

    # ---------------------------------------------------------------- functions (built once)
    def _fn(self, key, build):
        if key not in self._cache:
            t0 = time.perf_counter()
            self._cache[key] = build()
            label = key if isinstance(key, str) else f"{key[0]}[{len(key[1])}]"
            self.build_times[label] = time.perf_counter() - t0
        return self._cache[key]

    @property
    def rnea(self) -> ca.Function:
        """Function rnea(q, v, a) -> tau."""
        return self._fn(
            "rnea",
            lambda: ca.Function("rnea", [self.q, self.v, self.a], [self.rnea_expr(self.q, self.v, self.a)],
                                ["q", "v", "a"], ["tau"]),
        )

    def rnea_fext(self, frames: list[str]) -> ca.Function:
        """Function rnea_fext(q, v, a, fext 6xK) -> tau; fext[:, k] = [force; torque] on frames[k]."""
        frames = list(frames)

        def build():
            f = ca.SX.sym("fext", 6, len(frames))
            tau = self.rnea_expr(self.q, self.v, self.a, {fr: f[:, k] for k, fr in enumerate(frames)})
            return ca.Function("rnea_fext", [self.q, self.v, self.a, f], [tau], ["q", "v", "a", "fext"], ["tau"])

        return self._fn(("rnea_fext", tuple(frames)), build)

    @property
    def rnea_derivatives(self) -> ca.Function:
        """Function (q, v, a) -> tau, dtau_dq, dtau_dv (casadi.jacobian of the RNEA graph)."""

        def build():
            tau = self.rnea_expr(self.q, self.v, self.a)
            return ca.Function("rnea_derivatives", [self.q, self.v, self.a],
                               [tau, ca.jacobian(tau, self.q), ca.jacobian(tau, self.v)],
                               ["q", "v", "a"], ["tau", "dtau_dq", "dtau_dv"])

        return self._fn("rnea_derivatives", build)

    @property
    def mass_matrix(self) -> ca.Function:
        """Function mass_matrix(q) -> M (nq x nq), the Jacobian of RNEA(q, 0, a) without gravity in a."""

        def build():
            tau0 = self.rnea_expr(self.q, ca.DM.zeros(self.model.nq), self.a, gravity=np.zeros(3))
            return ca.Function("mass_matrix", [self.q], [ca.densify(ca.jacobian(tau0, self.a))], ["q"], ["M"])

        return self._fn("mass_matrix", build)

    def fk(self, frames: list[str]) -> ca.Function:
        """Function fk(q) -> p (3 x K), R (3 x 3K): world placement of each frame in `frames`."""
        frames = list(frames)

        def build():
            ps, rs = [], []
            for fr in frames:
                r, p = self._kin.frame(fr)
                ps.append(p)
                rs.append(r)
            return ca.Function("fk", [self.q], [ca.densify(ca.horzcat(*ps)), ca.densify(ca.horzcat(*rs))],
                               ["q"], ["p", "R"])

        return self._fn(("fk", tuple(frames)), build)

    @property
    def row_names(self) -> list[str]:
        """Names of the loop-residual rows (`<loop>/<axis>`)."""
        return [] if self.loops is None else self.loops.row_names

    @property
    def phi(self) -> ca.Function:
        """Function phi(q) -> loop residuals (m)."""
        return self._fn("phi", lambda: ca.Function("phi", [self.q], [ca.densify(self.phi_expr(self.q))],
                                                   ["q"], ["phi"]))

    @property
    def phi_jac(self) -> ca.Function:
        """Function phi_jac(q) -> phi, J = d phi / d q."""

        def build():
            phi = self.phi_expr(self.q)
            return ca.Function("phi_jac", [self.q], [ca.densify(phi), ca.densify(ca.jacobian(phi, self.q))],
                               ["q"], ["phi", "J"])

        return self._fn("phi_jac", build)

    def id_residual(self, active: list[str]) -> ca.Function:
        """Function id_residual(q, v, a, u, lam) -> r = RNEA(q, v, a) - S^T u - J(q)^T lam.

        The inverse-dynamics form of the constrained dynamics used by the OCP transcription: u
        (len(active)) are the efforts of the `active` joints (N m or N), lam (n_rows) the loop
        multipliers (N, along the rows of phi), J = d phi / d q. J^T lam is formed by reverse mode.
        """
        active = list(active)

        def build():
            u = ca.SX.sym("u", len(active))
            lam = ca.SX.sym("lam", self.loops.n_rows if self.loops else 0)
            tau = self.rnea_expr(self.q, self.v, self.a)
            r = tau - ca.mtimes(_dm(self.selection(active).T), u)
            if lam.numel():
                r = r - ca.jtimes(self.phi_expr(self.q), self.q, lam, True)
            return ca.Function("id_residual", [self.q, self.v, self.a, u, lam], [r],
                               ["q", "v", "a", "u", "lam"], ["r"])

        return self._fn(("id_residual", tuple(active)), build)

    def selection(self, joints: list[str]) -> np.ndarray:
        """Matrix S (len(joints) x nq) with S[k, index(joints[k])] = 1, so tau = S^T u for inputs u."""
        s = np.zeros((len(joints), self.model.nq))
        for k, name in enumerate(joints):
            s[k, self.model.index(name)] = 1.0
        return s
