"""Pinocchio side of the cross-checks: the entry point here is `PinReference`.

Builds the Pinocchio (pin 4.1.0) model of a URDF the Pinocchio way, independently of our `hybrid`
package: `buildModelFromUrdf`, locked joints through `buildReducedModel`, payloads added to the
inertia of the frame's parent joint through the frame placement. Every quantity is returned in the
joint order / frame names the caller asks for, so it can be compared with our functions.
Continuous joints (nq = 2 in Pinocchio: cos, sin) are handled.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


class PinReference:
    """Pinocchio model of `urdf` with `locked` joints (name -> value) and `payloads`
    (list of (frame, mass, offset 3, inertia-about-com 3x3 or None))."""

    def __init__(self, urdf: str, locked: dict[str, float] | None = None, payloads=None):
        self.full = pin.buildModelFromUrdf(urdf)
        self.full_data = self.full.createData()
        model = self.full
        if locked:
            qref = pin.neutral(self.full)
            ids = []
            for name, val in locked.items():
                jid = self.full.getJointId(name)
                if jid >= self.full.njoints:
                    raise KeyError(f"pinocchio: no joint '{name}' in {urdf}")
                ids.append(jid)
                self._set_q(self.full, qref, jid, val)
            model = pin.buildReducedModel(self.full, ids, qref)
        for frame, mass, offset, inertia in payloads or []:
            fr = model.frames[model.getFrameId(frame, pin.BODY)]
            ic = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
            local = pin.Inertia(float(mass), np.asarray(offset, dtype=float), ic)
            model.inertias[fr.parentJoint] = model.inertias[fr.parentJoint] + fr.placement.act(local)
        self.model = model
        self.data = model.createData()
        # zero configuration of the original URDF, for the loop reference values r0
        pin.framesForwardKinematics(self.full, self.full_data, pin.neutral(self.full))

    @staticmethod
    def _set_q(model, qp: np.ndarray, jid: int, val: float) -> None:
        iq, nq = model.idx_qs[jid], model.nqs[jid]
        if nq == 2:  # revolute unbounded: (cos, sin)
            qp[iq], qp[iq + 1] = np.cos(val), np.sin(val)
        else:
            qp[iq] = val

    def bind(self, joint_names: list[str]) -> None:
        """Fix the joint order used by the vector arguments and results below."""
        self.names = list(joint_names)
        if len(self.names) != self.model.nv:
            raise ValueError(f"pinocchio model has nv = {self.model.nv}, caller gives {len(self.names)} joints")
        self.jids = [self.model.getJointId(n) for n in self.names]
        self.iv = np.array([self.model.idx_vs[j] for j in self.jids])

    def q(self, q: np.ndarray) -> np.ndarray:
        qp = pin.neutral(self.model)
        for k, jid in enumerate(self.jids):
            self._set_q(self.model, qp, jid, float(q[k]))
        return qp

    def tangent(self, x: np.ndarray) -> np.ndarray:
        out = np.zeros(self.model.nv)
        out[self.iv] = x
        return out

    def rnea(self, q, v, a, fext: dict | None = None) -> np.ndarray:
        """tau; `fext`: frame -> 6-vector [force; torque] at the frame origin in the frame's axes."""
        args = [self.model, self.data, self.q(q), self.tangent(v), self.tangent(a)]
        if fext:
            forces = [pin.Force.Zero() for _ in range(self.model.njoints)]
            for frame, w in fext.items():
                fr = self.model.frames[self.model.getFrameId(frame, pin.BODY)]
                w = np.asarray(w, dtype=float)
                forces[fr.parentJoint] = forces[fr.parentJoint] + fr.placement.act(pin.Force(w[:3], w[3:]))
            args.append(forces)
        return pin.rnea(*args)[self.iv]

    def mass_matrix(self, q) -> np.ndarray:
        m = pin.crba(self.model, self.data, self.q(q))
        m = np.triu(m) + np.triu(m, 1).T
        return m[np.ix_(self.iv, self.iv)]

    def rnea_derivatives(self, q, v, a) -> tuple[np.ndarray, np.ndarray]:
        dq, dv, _ = pin.computeRNEADerivatives(self.model, self.data, self.q(q), self.tangent(v), self.tangent(a))
        return dq[np.ix_(self.iv, self.iv)], dv[np.ix_(self.iv, self.iv)]

    def frames(self, q, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """World placements: p (3 x K), R (3 x 3K), like our fk function."""
        pin.framesForwardKinematics(self.model, self.data, self.q(q))
        ps, rs = [], []
        for n in names:
            m = self.data.oMf[self.model.getFrameId(n, pin.BODY)]
            ps.append(m.translation)
            rs.append(m.rotation)
        return np.stack(ps, axis=1), np.hstack(rs)

    def loop_residual(self, q, loops) -> tuple[np.ndarray, np.ndarray]:
        """phi and d phi/dq of `loops` (hybrid LoopSet, used for the loop *description* only) from
        Pinocchio frame placements and LOCAL_WORLD_ALIGNED frame Jacobians."""
        qp = self.q(q)
        pin.framesForwardKinematics(self.model, self.data, qp)
        pin.computeJointJacobians(self.model, self.data, qp)
        rows, jrows = [], []
        for lp in loops.loops:
            fz = self.full_data.oMf
            pz = fz[self.full.getFrameId(lp.point_frame, pin.BODY)]
            rz = fz[self.full.getFrameId(lp.reference_frame, pin.BODY)]
            r0 = rz.actInv(pz.act(lp.point_offset))
            fp = self.model.getFrameId(lp.point_frame, pin.BODY)
            fr = self.model.getFrameId(lp.reference_frame, pin.BODY)
            mp, mr = self.data.oMf[fp], self.data.oMf[fr]
            point = mp.act(lp.point_offset)
            rows.append(lp.axes @ (mr.actInv(point) - r0))
            jp = pin.getFrameJacobian(self.model, self.data, fp, pin.LOCAL_WORLD_ALIGNED)
            jr = pin.getFrameJacobian(self.model, self.data, fr, pin.LOCAL_WORLD_ALIGNED)
            arm = mp.rotation @ lp.point_offset
            d = point - mr.translation
            # d/dt [R_r^T (p - p_r)] = R_r^T (pdot - pdot_r + d x w_r), pdot = v_P + w_P x arm
            jpoint = jp[:3] - _skew(arm) @ jp[3:]
            jrows.append(lp.axes @ mr.rotation.T @ (jpoint - jr[:3] + _skew(d) @ jr[3:]))
        return np.concatenate(rows), np.vstack(jrows)[:, self.iv]


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])
