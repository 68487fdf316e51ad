"""Objective, constraint violations and limit usage of a trajectory under a problem: the entry point
here is `evaluate`.

Works on ANY trajectory.json of ocp_spec.md section 4 (ours or sqp-solve's): vectors are matched by
joint / actuator / constraint-row name (`align`), so the joint order of the file does not matter.
The trajectory's own knot 0 is used (q_0, v_0 are not replaced by our assembly); `start_error`
reports how far it is from our assembled start.

Figures (all max |.| over the knots/intervals where the quantity exists):
- objective and its terms (running terms include dt);
- constraint violation by kind: dynamics (N m or N; also relative to max |RNEA|), integration
  (velocity and position rows), loop (m, knots 1..N), bounds (absolute and relative excess over
  the limits of the problem, see `limit_excess`);
- final tracking error per frame (m); per-actuator max |u| / limit and max |v| / limit with the
  knots where a limit is active (|x| >= (1 - 1e-6) limit).
"""

from __future__ import annotations

import json

import numpy as np

from .transcription import TERM_NAMES, Transcription

ACTIVE_REL = 1e-6


class TrajectoryError(ValueError):
    """A trajectory file that does not fit the problem (message names the file and the item)."""


def load_trajectory(path: str) -> dict:
    """Read trajectory.json (raises TrajectoryError naming the missing key)."""
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except (OSError, json.JSONDecodeError) as exc:
        raise TrajectoryError(f"{path}: cannot read trajectory: {exc}") from exc
    for key in ("joint_names", "q", "v", "a", "u", "actuator_names"):
        if key not in doc:
            raise TrajectoryError(f"{path}: missing key '{key}'")
    doc["_path"] = str(path)
    return doc


def _columns(rows, names_file: list, names_want: list, what: str, src: str, n_rows: int) -> np.ndarray:
    arr = np.asarray(rows, dtype=float).reshape(n_rows, len(names_file)) if len(names_file) else np.zeros((n_rows, 0))
    idx = {n: i for i, n in enumerate(names_file)}
    missing = [n for n in names_want if n not in idx]
    if missing:
        raise TrajectoryError(f"{src}: {what} has no entries for {missing[:5]}{'...' if len(missing) > 5 else ''}")
    return arr[:, [idx[n] for n in names_want]] if names_want else np.zeros((n_rows, 0))


def align(doc: dict, tr: Transcription) -> dict:
    """Arrays q, v (N+1 x nv), a (N x nv), u (N x na), lam (N x nc) of `doc` in the order of `tr`."""
    ocp, src = tr.ocp, doc.get("_path", "trajectory")
    n = len(doc["q"]) - 1
    if n != tr.N:
        raise TrajectoryError(f"{src}: {n} intervals, the problem has {tr.N}")
    jn, an = doc["joint_names"], doc["actuator_names"]
    out = {"q": _columns(doc["q"], jn, ocp.joint_names, "q", src, n + 1),
           "v": _columns(doc["v"], jn, ocp.joint_names, "v", src, n + 1),
           "a": _columns(doc["a"], jn, ocp.joint_names, "a", src, n),
           "u": _columns(doc["u"], an, ocp.active, "u", src, n)}
    if ocp.nc:
        out["lam"] = _columns(doc.get("lambda", []), doc.get("constraint_names", []), ocp.rows, "lambda", src, n)
    else:
        out["lam"] = np.zeros((n, 0))
    return out


def limit_excess(x: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
    """(absolute, relative) max excess of samples x over [lo, hi]; relative to max(|lo|, |hi|)."""
    exc = float(np.max(np.maximum(lo - x, x - hi), initial=0.0))
    exc = max(exc, 0.0)
    return exc, exc / max(abs(lo), abs(hi), 1e-12)


def evaluate(tr: Transcription, traj: dict) -> dict:
    """Figures of the aligned trajectory `traj` (see `align`) under the problem of `tr`."""
    ocp, N, nv, dt = tr.ocp, tr.N, tr.nv, tr.dt
    Q, V, A, U, L = traj["q"], traj["v"], traj["a"], traj["u"], traj["lam"]
    args = [Q[:-1].T, V[:-1].T, A.T, U.T, L.T, Q[1:].T, V[1:].T]
    G, lrun = tr.stage.map(N)(*args)
    G = np.array(G)
    obj = float(np.sum(np.array(lrun))) + float(tr.terminal(Q[-1], V[-1]))
    run = np.array(tr.running_terms.map(N)(Q[:-1].T, V[:-1].T, U.T))
    term = np.array(tr.terminal_terms(Q[-1], V[-1])).ravel()
    terms = {TERM_NAMES[0]: dt * float(np.sum(run[0])), TERM_NAMES[1]: float(term[0]),
             TERM_NAMES[2]: dt * float(np.sum(run[1])), TERM_NAMES[3]: dt * float(np.sum(run[2])),
             TERM_NAMES[4]: float(term[1]), TERM_NAMES[5]: dt * float(np.sum(run[3])),
             TERM_NAMES[6]: float(term[2])}
    tau = np.array(ocp.dyn.rnea.map(N)(Q[:-1].T, V[:-1].T, A.T))
    dyn = float(np.max(np.abs(G[:nv]))) if N else 0.0
    viol = {"dynamics": dyn, "dynamics_relative": dyn / max(1.0, float(np.max(np.abs(tau)))),
            "integration": float(np.max(np.abs(G[nv:3 * nv]))),
            "integration_velocity": float(np.max(np.abs(G[nv:2 * nv]))),
            "integration_position": float(np.max(np.abs(G[2 * nv:3 * nv])))}
    if ocp.nc:
        loop = np.abs(np.array(tr.phi.map(N + 1)(Q.T)))
        loop_knot = np.max(loop, axis=0)
    else:
        loop_knot = np.zeros(N + 1)
    viol["loop"] = float(np.max(loop_knot[1:]))
    viol["loop_knot0"] = float(loop_knot[0])
    # bounds
    worst_abs, worst_rel, worst_name = 0.0, 0.0, None
    jidx = {n: i for i, n in enumerate(ocp.joint_names)}
    aidx = {n: i for i, n in enumerate(ocp.active)}
    samples = {"position": lambda n: Q[1:, jidx[n]], "velocity": lambda n: V[1:, jidx[n]],
               "effort": lambda n: U[:, aidx[n]]}
    for kind, lims in ocp.limits.items():
        for n, (lo, hi) in lims.items():
            ab, rel = limit_excess(samples[kind](n), lo, hi)
            if rel > worst_rel:
                worst_abs, worst_rel, worst_name = ab, rel, f"{kind}:{n}"
    viol["bounds"] = worst_abs
    viol["bounds_relative"] = worst_rel
    viol["bounds_worst"] = worst_name
    # tracking
    track = {}
    if tr.fk is not None:
        pos = np.array(tr.fk(Q[-1])[0])
        for k, f in enumerate(ocp.problem.frames):
            track[f.frame] = float(np.linalg.norm(pos[:, k] - np.asarray(f.target)))
    # actuators
    acts = {}
    for n in ocp.active:
        u = np.abs(U[:, aidx[n]])
        v = np.abs(V[1:, jidx[n]])
        e = {"kind": ocp.actuator_kind.get(n), "max_abs_u": float(np.max(u)), "max_abs_v": float(np.max(v))}
        if n in ocp.limits["effort"]:
            lim = ocp.limits["effort"][n][1]
            e.update(effort_limit=lim, u_ratio=float(np.max(u)) / lim,
                     effort_active_knots=[int(k) for k in np.nonzero(u >= (1 - ACTIVE_REL) * lim)[0]])
        if n in ocp.limits["velocity"]:
            lim = ocp.limits["velocity"][n][1]
            e.update(speed_limit=lim, v_ratio=float(np.max(v)) / lim,
                     speed_active_knots=[int(k) + 1 for k in np.nonzero(v >= (1 - ACTIVE_REL) * lim)[0]])
        if n in ocp.limits["position"]:
            lo, hi = ocp.limits["position"][n]
            x = Q[1:, jidx[n]]
            tol = ACTIVE_REL * max(abs(lo), abs(hi), 1e-12)
            e.update(position_limits=[lo, hi], position_range=[float(np.min(x)), float(np.max(x))],
                     position_active_knots=[int(k) + 1 for k in np.nonzero((x <= lo + tol) | (x >= hi - tol))[0]])
        acts[n] = e
    start = {"q0": float(np.max(np.abs(Q[0] - ocp.q0))), "v0": float(np.max(np.abs(V[0] - ocp.v0)))}
    return {"objective": obj, "objective_terms": terms, "constraint_violation": viol, "tracking_error": track,
            "actuators": acts, "loop_residual": [float(x) for x in loop_knot],
            "loop_residual_max": float(np.max(loop_knot)), "start_error": start}
