"""Pinocchio helpers shared by the python_ref scripts.

The entry point here is `LoopModel`: a URDF spanning tree loaded with Pinocchio plus the loop
closures of a project loop file (models/*.loops.toml, format in README.md and tests/data/ref/*.json), with the loop
residual, its Jacobian and a Newton assembly that keeps chosen joints fixed.

Coordinates: a "coordinate vector" x has one entry per Pinocchio velocity index (angle in rad
for revolute and continuous joints, metres for prismatic joints). Pinocchio stores a continuous
joint as (cos, sin) (nq = 2); `LoopModel.q_pin` converts. Continuous angles are therefore not
wrapped: following a path by continuation gives the unwrapped joint value.

Loop residual (README.md and tests/data/ref/*.json): residual_i = axis_i . (R_ref^T (p_P - p_ref) - r0), metres,
with P = origin of `point_frame` + `point_offset` (in point_frame), ref = `reference_frame`, axes
in the reference frame, r0 the value at q = 0.
"""

import tomllib

import numpy as np
import pinocchio as pin

AXIS_NAMES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def skew(w):
    """Cross-product matrix [w]x, so that skew(w) @ u = w x u."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def body_frame_id(model, link):
    """Id of the Pinocchio BODY frame of URDF link `link` (raises KeyError if absent)."""
    if not model.existFrame(link, pin.BODY):
        raise KeyError(f"link frame '{link}' not found in model '{model.name}'")
    return model.getFrameId(link, pin.BODY)


def add_point_mass(model, frame, mass, offset):
    """Rigidly attach a point mass (kg) at `offset` (m, in the frame of link `frame`).

    The inertia is added to the frame's parent joint, placed through the frame placement.
    Returns the joint-frame position of the mass.
    """
    fr = model.frames[body_frame_id(model, frame)]
    c = fr.placement.act(np.asarray(offset, dtype=float))
    model.inertias[fr.parentJoint] += pin.Inertia(float(mass), c, np.zeros((3, 3)))
    return c


class LoopModel:
    """URDF spanning tree (Pinocchio) + loop closures from a project loops.toml file."""

    def __init__(self, urdf, loops_toml):
        self.model = pin.buildModelFromUrdf(str(urdf))
        self.data = self.model.createData()
        m = self.model
        self.joint_names = [m.names[j] for j in range(1, m.njoints)]
        self.jid = {n: m.getJointId(n) for n in self.joint_names}
        self.iv = {n: m.joints[self.jid[n]].idx_v for n in self.joint_names}
        self.continuous = {n for n in self.joint_names if m.joints[self.jid[n]].nq == 2}
        with open(loops_toml, "rb") as f:
            spec = tomllib.load(f)
        self.submechanisms = spec.get("submechanism", [])
        self.loops = []
        for sm in self.submechanisms:
            for lp in sm.get("loop", []):
                axes = []
                for a in lp["axes"]:
                    v = np.array(AXIS_NAMES[a] if isinstance(a, str) else a, dtype=float)
                    axes.append(v / np.linalg.norm(v))
                self.loops.append(
                    {
                        "name": lp["name"],
                        "point": body_frame_id(m, lp["point_frame"]),
                        "offset": np.array(lp.get("point_offset", [0.0, 0.0, 0.0]), dtype=float),
                        "ref": body_frame_id(m, lp["reference_frame"]),
                        "axes": np.array(axes),  # k x 3, rows are axes in the reference frame
                        "axis_names": [a if isinstance(a, str) else f"a{i}" for i, a in enumerate(lp["axes"])],
                    }
                )
        self.n = m.nv
        self.m = sum(len(lp["axes"]) for lp in self.loops)
        x0 = np.zeros(self.n)
        self._r0 = [self._local(lp, x0) for lp in self.loops]

    # ----- coordinates -------------------------------------------------------------------------
    def q_pin(self, x):
        """Pinocchio configuration of the coordinate vector x (angles / metres, nv entries)."""
        m = self.model
        q = np.zeros(m.nq)
        for n in self.joint_names:
            jm = m.joints[self.jid[n]]
            if jm.nq == 1:
                q[jm.idx_q] = x[jm.idx_v]
            else:
                q[jm.idx_q] = np.cos(x[jm.idx_v])
                q[jm.idx_q + 1] = np.sin(x[jm.idx_v])
        return q

    # ----- loop residual and Jacobian ----------------------------------------------------------
    def _kinematics(self, x, jacobians=False):
        q = self.q_pin(x)
        if jacobians:
            pin.computeJointJacobians(self.model, self.data, q)
        else:
            pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)

    def _point(self, lp):
        oMp = self.data.oMf[lp["point"]]
        return oMp.translation + oMp.rotation @ lp["offset"]

    def _local(self, lp, x=None):
        if x is not None:
            self._kinematics(x)
        oMr = self.data.oMf[lp["ref"]]
        return oMr.rotation.T @ (self._point(lp) - oMr.translation)

    def residual(self, x):
        """Stacked loop residuals (m entries, metres) at coordinates x."""
        self._kinematics(x)
        out = [lp["axes"] @ (self._local(lp) - r0) for lp, r0 in zip(self.loops, self._r0)]
        return np.concatenate(out) if out else np.zeros(0)

    def residual_names(self):
        return [f"{lp['name']}/{a}" for lp in self.loops for a in lp["axis_names"]]

    def jacobian(self, x):
        """d residual / d x (m x nv), analytic from Pinocchio frame Jacobians."""
        self._kinematics(x, jacobians=True)
        m, d = self.model, self.data
        rows = []
        for lp in self.loops:
            jp = pin.getFrameJacobian(m, d, lp["point"], pin.LOCAL_WORLD_ALIGNED)
            jr = pin.getFrameJacobian(m, d, lp["ref"], pin.LOCAL_WORLD_ALIGNED)
            oMp, oMr = d.oMf[lp["point"]], d.oMf[lp["ref"]]
            p = self._point(lp)
            jp_lin = jp[:3] - skew(oMp.rotation @ lp["offset"]) @ jp[3:]
            dr = oMr.rotation.T @ (jp_lin - jr[:3] + skew(p - oMr.translation) @ jr[3:])
            rows.append(lp["axes"] @ dr)
        return np.vstack(rows) if rows else np.zeros((0, self.n))

    # ----- assembly ----------------------------------------------------------------------------
    def assemble(self, x_guess, fixed, tol=1e-14, max_iter=60):
        """Newton on the loop residual over the coordinates not in `fixed` (joint names).

        Returns (x, |residual|_inf). Raises RuntimeError if it does not reach 1e-12.
        """
        x = np.array(x_guess, dtype=float)
        free = [i for i in range(self.n) if i not in {self.iv[n] for n in fixed}]
        best = np.inf
        for _ in range(max_iter):
            r = self.residual(x)
            nr = np.max(np.abs(r)) if r.size else 0.0
            if nr < tol:
                return x, nr
            if nr >= best and best < 1e-12:
                return x, best
            best = min(best, nr)
            jf = self.jacobian(x)[:, free]
            dx = np.linalg.lstsq(jf, -r, rcond=None)[0]
            x[free] += dx
        r = self.residual(x)
        nr = np.max(np.abs(r)) if r.size else 0.0
        if nr > 1e-12:
            raise RuntimeError(f"loop assembly did not converge: |residual| = {nr:.3e}")
        return x, nr

    def follow(self, fixed_names, targets, steps_per_rad=40):
        """Assemble along straight paths from q = 0 to each target (dict name -> value).

        Continuation in small steps keeps the assembly branch of q = 0. Returns a list of
        coordinate vectors, one per target.
        """
        out = []
        for tgt in targets:
            goal = np.array([tgt[n] for n in fixed_names])
            nsteps = max(1, int(np.ceil(np.max(np.abs(goal)) * steps_per_rad)))
            x = np.zeros(self.n)
            for s in range(1, nsteps + 1):
                for n, g in zip(fixed_names, goal):
                    x[self.iv[n]] = g * s / nsteps
                x, _ = self.assemble(x, fixed_names)
            out.append(x)
        return out

    # ----- statics ------------------------------------------------------------------------------
    def static_loads(self, x, active):
        """Actuator efforts holding the assembled pose x against gravity.

        Solves g(q) = S^T f + K^T lambda, S = selection of the `active` joints, K = loop Jacobian.
        Returns (f as dict name -> N or Nm, solve residual).
        """
        q = self.q_pin(x)
        g = pin.computeGeneralizedGravity(self.model, self.data, q)
        k = self.jacobian(x)
        s = np.zeros((len(active), self.n))
        for i, n in enumerate(active):
            s[i, self.iv[n]] = 1.0
        a = np.hstack([s.T, k.T])
        sol = np.linalg.lstsq(a, g, rcond=None)[0]
        res = np.max(np.abs(a @ sol - g))
        return {n: sol[i] for i, n in enumerate(active)}, res
