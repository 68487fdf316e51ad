"""The "euler" transcription of ocp_spec.md section 3 in CasADi: the entry point here is `Transcription`.

Stage k = 0..N-1 owns the decision variables w_k = [a_k, u_k, lambda_k, q_{k+1}, v_{k+1}]
(lambda only in the full variant); the NLP vector is w_0, ..., w_{N-1} (stage-wise, as the spec
says). Constraints of stage k, in this order:
  dynamics   RNEA(q_k, v_k, a_k) - S^T u_k - J(q_k)^T lambda_k        (nv rows, N m or N)
  velocity   v_{k+1} - v_k - dt a_k                                    (nv, m/s or rad/s)
  position   q_{k+1} - q_k - dt v_{k+1}                                (nv, m or rad)
  loop       phi(q_{k+1})                                             (n_c, m; full only)
Costs (every term weight * 1/2 * ||r||^2, running terms times dt at k = 0..N-1, terminal at N):
frame tracking, control W u, posture sqrt(c_j) (q_j - q_j,ref), independent-joint velocity.

The per-stage SX functions are built once (`stage`, `terminal`, `terms`) and mapped over the N
stages (`Function.map`) in an MX NLP, so building is fast also for RH5v2; `nlp(expand=True)`
makes IPOPT work on the SX-expanded graph.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .setup import Ocp

TERM_NAMES = ["tracking_running", "tracking_terminal", "control", "posture_running", "posture_terminal",
              "velocity_running", "velocity_terminal"]


class Transcription:
    """Functions, layout, bounds and packing of the NLP of `ocp`."""

    def __init__(self, ocp: Ocp):
        self.ocp = ocp
        dyn, p = ocp.dyn, ocp.problem
        nv, na, nc = ocp.nv, ocp.na, ocp.nc
        self.nv, self.na, self.nc, self.N, self.dt = nv, na, nc, ocp.N, ocp.dt
        # stage layout
        self.off = {}
        o = 0
        for key, n in (("a", nv), ("u", na), ("lam", nc), ("q", nv), ("v", nv)):
            self.off[key] = (o, o + n)
            o += n
        self.nw = o
        self.ng = 3 * nv + nc
        ii = ocp.index(ocp.independent)
        frames = [f.frame for f in p.frames]
        fk = dyn.fk(frames) if frames else None
        idr = dyn.id_residual(ocp.active)
        phi = dyn.phi if nc else None

        q, v, a = ca.SX.sym("q", nv), ca.SX.sym("v", nv), ca.SX.sym("a", nv)
        u, lam = ca.SX.sym("u", na), ca.SX.sym("lam", nc)
        qn, vn = ca.SX.sym("qn", nv), ca.SX.sym("vn", nv)
        dt = self.dt

        def tracking(qq, which):
            if fk is None:
                return ca.SX(0)
            pos = fk(qq)[0]
            total = ca.SX(0)
            for k, f in enumerate(p.frames):
                w = f.running if which == "running" else f.terminal
                r = pos[:, k] - ca.DM(f.target)
                total += 0.5 * w * ca.sumsqr(r)
            return total

        c = ca.DM(ocp.posture_factor)
        qref = ca.DM(ocp.q_ref)
        posture = lambda qq: 0.5 * ca.sum1(c * (qq[ii] - qref) ** 2)  # noqa: E731
        velocity = lambda vv: 0.5 * ca.sumsqr(vv[ii])  # noqa: E731
        W = ca.DM(ocp.control_scale)
        control = 0.5 * ca.sumsqr(W * u)

        terms_run = [tracking(q, "running"), p.control_weight * control, p.posture_running * posture(q),
                     p.velocity_running * velocity(v)]
        run = dt * (terms_run[0] + terms_run[1] + terms_run[2] + terms_run[3])
        g = [idr(q, v, a, u, lam), vn - v - dt * a, qn - q - dt * vn]
        if nc:
            g.append(phi(qn))
        self.stage = ca.Function("stage", [q, v, a, u, lam, qn, vn], [ca.vertcat(*g), run],
                                 ["q", "v", "a", "u", "lam", "qn", "vn"], ["g", "l"])
        term = [tracking(q, "terminal"), p.posture_terminal * posture(q), p.velocity_terminal * velocity(v)]
        self.terminal = ca.Function("terminal", [q, v], [term[0] + term[1] + term[2]], ["q", "v"], ["l"])
        # cost terms (unscaled by dt) for reports: running ones at (q, v, u), terminal ones at (q, v)
        self.running_terms = ca.Function("running_terms", [q, v, u], [ca.vertcat(*terms_run)])
        self.terminal_terms = ca.Function("terminal_terms", [q, v], [ca.vertcat(*term)])
        # the same costs as 1/2 ||r||^2 (every term is least squares), for Gauss-Newton Hessians
        def residuals(qq, vv, uu, which):
            out = []
            if fk is not None:
                pos = fk(qq)[0]
                for k, f in enumerate(p.frames):
                    w = f.running * dt if which == "running" else f.terminal
                    out.append(np.sqrt(w) * (pos[:, k] - ca.DM(f.target)))
            wp = p.posture_running * dt if which == "running" else p.posture_terminal
            wv = p.velocity_running * dt if which == "running" else p.velocity_terminal
            out.append(ca.sqrt(wp * c) * (qq[ii] - qref))
            out.append(np.sqrt(wv) * vv[ii])
            if which == "running":
                out.append(np.sqrt(p.control_weight * dt) * W * uu)
            return ca.vertcat(*out)

        self.stage_residual = ca.Function("stage_residual", [q, v, u], [residuals(q, v, u, "running")])
        self.terminal_residual = ca.Function("terminal_residual", [q, v], [residuals(q, v, u, "terminal")])
        self.phi = phi
        self.fk = fk
        self.id_residual = idr

    # ------------------------------------------------------------------ NLP
    def split(self, w):
        """Stage matrices (rows x N) of the NLP vector w (MX or numpy): dict a, u, lam, q, v."""
        wm = ca.reshape(w, self.nw, self.N) if isinstance(w, (ca.MX, ca.SX)) else \
            np.asarray(w, dtype=float).reshape(self.N, self.nw).T
        return {k: wm[o0:o1, :] for k, (o0, o1) in self.off.items()}

    def nlp(self, parallel: str = "serial"):
        """(nlp dict x, f, g) as MX with the stage function mapped over the N stages."""
        w = ca.MX.sym("w", self.nw * self.N)
        s = self.split(w)
        q0, v0 = ca.DM(self.ocp.q0), ca.DM(self.ocp.v0)
        qk = ca.horzcat(q0, s["q"][:, : self.N - 1])
        vk = ca.horzcat(v0, s["v"][:, : self.N - 1])
        g, l = self.stage.map(self.N, parallel)(qk, vk, s["a"], s["u"], s["lam"], s["q"], s["v"])
        f = ca.sum2(l) + self.terminal(s["q"][:, self.N - 1], s["v"][:, self.N - 1])
        return {"x": w, "f": f, "g": ca.vec(g)}

    def bounds(self):
        """(lbx, ubx, lbg, ubg) numpy vectors: the simple bounds of ocp.limits at every knot."""
        ocp = self.ocp
        lo, hi = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)
        for kind, key, names in (("position", "q", ocp.joint_names), ("velocity", "v", ocp.joint_names),
                                 ("effort", "u", ocp.active)):
            o0 = self.off[key][0]
            for i, n in enumerate(names):
                if n in ocp.limits[kind]:
                    lo[o0 + i], hi[o0 + i] = ocp.limits[kind][n]
        return np.tile(lo, self.N), np.tile(hi, self.N), np.zeros(self.ng * self.N), np.zeros(self.ng * self.N)

    def pack(self, traj: dict) -> np.ndarray:
        """NLP vector from arrays q, v (N+1 x nv), a (N x nv), u (N x na), lam (N x nc)."""
        wm = np.zeros((self.nw, self.N))
        for key in ("a", "u", "lam"):
            o0, o1 = self.off[key]
            if o1 > o0:
                wm[o0:o1, :] = np.asarray(traj[key], dtype=float).reshape(self.N, o1 - o0).T
        for key in ("q", "v"):
            o0, o1 = self.off[key]
            wm[o0:o1, :] = np.asarray(traj[key], dtype=float)[1:].T
        return wm.T.ravel()

    def unpack(self, w) -> dict:
        """Arrays q, v (N+1 x nv; knot 0 = start), a (N x nv), u (N x na), lam (N x nc)."""
        s = self.split(np.asarray(w, dtype=float).ravel())
        return {"q": np.vstack([self.ocp.q0, s["q"].T]), "v": np.vstack([self.ocp.v0, s["v"].T]),
                "a": s["a"].T.copy(), "u": s["u"].T.copy(), "lam": s["lam"].T.copy()}

    def initial_guess(self) -> dict:
        """The default initial guess of ocp_spec.md section 3."""
        ocp, N = self.ocp, self.N
        return {"q": np.tile(ocp.q0, (N + 1, 1)), "v": np.vstack([ocp.v0, np.zeros((N, self.nv))]),
                "a": np.zeros((N, self.nv)), "u": np.tile(ocp.u_guess, (N, 1)),
                "lam": np.tile(ocp.lam_guess, (N, 1))}
