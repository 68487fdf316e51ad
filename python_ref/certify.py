#!/usr/bin/env python3
"""Independent certification of a lift-OCP solution (trajectory.json of the sqp-solve output format, src/ocp/solution.rs).

The entry point here is `certify` (CLI: `main`). It rebuilds the model with Pinocchio from the
trajectory's "model" entry alone (URDF, locked joints via buildReducedModel, payloads as point masses
on the frame's parent joint through the frame placement, gravity), reads the loop file with its own
small reader (not python_ref/hybrid), and checks, with Pinocchio only:
  loop residual      phi(q_k) at every knot from frame placements (formats.md convention)
  dynamics residual  pin.rnea(q_k, v_k, a_k) - S^T u_k - J_c(q_k)^T lambda_k at every interval,
                     J_c from Pinocchio frame Jacobians (relative to max |rnea|)
  integration        v_{k+1} - v_k - dt a_k and q_{k+1} - q_k - dt v_{k+1}
  limits             every bound in trajectory["limits"] (q, v at knots 1..N, u at 0..N-1),
                     excess relative to max(|lo|, |hi|)
and with --problem PROBLEM.toml also: the horizon, the start, the final tracking error, that the
imposed actuator limits are those of the problem's limits file, and the objective recomputed with
Pinocchio forward kinematics against the reported one.
Prints a verdict table (check, max value, tolerance, PASS/FAIL, where) and exits 1 if any check fails.

Usage: python python_ref/certify.py DIR [--problem problems/hybrid_arm_lift.toml] [--json out.json]
       [--tol-loop 1e-9] [--tol-dynamics 1e-6] [--tol-integration 1e-9] [--tol-limits 1e-6]
       [--tol-tracking 1e-3] [--tol-objective 1e-6] [--model-dir DIR] [--tree-limits lower|middle|upper]
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin


DEFAULT_TOL = {"loop": 1e-9, "dynamics": 1e-6, "integration": 1e-9, "limits": 1e-6, "tracking": 1e-3,
               "objective": 1e-6, "start": 1e-9}
_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


# ------------------------------------------------------------------------------------- loop files
def read_loops(path: str) -> tuple[list[dict], list[dict]]:
    """(loops, submechanisms) of a submechanisms.yml or native .toml loop file.

    loop: {"name", "point", "offset" (3), "ref", "axes" (k x 3), "rows" (names)};
    submechanism: {"joints", "active", "independent"}.
    """
    loops, subs = [], []
    if path.endswith((".yml", ".yaml")):
        import yaml

        with open(path, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
        for s in doc["submechanisms"]:
            subs.append({"joints": s.get("jointnames_spanningtree") or [], "active": s.get("jointnames_active") or [],
                         "independent": s.get("jointnames_independent") or []})
            for c in s.get("loop_constraints") or []:
                point = f"{c['cut_joint']}_Link"
                ref = c["successor_body"] if c["predecessor_body"] == point else c["predecessor_body"]
                if point not in (c["predecessor_body"], c["successor_body"]):
                    raise ValueError(f"{path}: cut '{c['cut_joint']}': {point} is neither listed body")
                axes = [np.asarray(a["axis"], dtype=float)[3:] for a in c["constraint_axes"]]
                loops.append({"name": c["cut_joint"], "point": point, "offset": np.zeros(3), "ref": ref,
                              "axes": np.array([a / np.linalg.norm(a) for a in axes]),
                              "rows": [f"{c['cut_joint']}/{a['name']}" for a in c["constraint_axes"]]})
    else:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
        for s in doc.get("submechanism", []):
            subs.append({"joints": s.get("joints", []), "active": s.get("active", []),
                         "independent": s.get("independent", [])})
            for lp in s.get("loop", []):
                axes, rows = [], []
                for i, a in enumerate(lp["axes"]):
                    v = np.array(_AXES[a] if isinstance(a, str) else a, dtype=float)
                    axes.append(v / np.linalg.norm(v))
                    rows.append(f"{lp['name']}/{a if isinstance(a, str) else f'a{i}'}")
                loops.append({"name": lp["name"], "point": lp["point_frame"],
                              "offset": np.array(lp.get("point_offset", [0.0, 0.0, 0.0]), dtype=float),
                              "ref": lp["reference_frame"], "axes": np.array(axes), "rows": rows})
    return loops, subs


# ------------------------------------------------------------------------------------- Pinocchio model
class PinModel:
    """Pinocchio model of trajectory["model"], bound to the trajectory's joint order."""

    def __init__(self, spec: dict, joint_names: list[str]):
        self.full = pin.buildModelFromUrdf(spec["urdf"])
        self.full_data = self.full.createData()
        model = self.full
        locked = spec.get("locked_joints") or {}
        if locked:
            qref = pin.neutral(self.full)
            ids = []
            for name, val in locked.items():
                if not self.full.existJointName(name):
                    raise ValueError(f"locked joint '{name}' is not a joint of {spec['urdf']}")
                jid = self.full.getJointId(name)
                ids.append(jid)
                self._set(self.full, qref, jid, float(val))
            model = pin.buildReducedModel(self.full, ids, qref)
        for pl in spec.get("payloads") or []:
            fid = model.getFrameId(pl["frame"], pin.BODY)
            if fid >= len(model.frames):
                raise ValueError(f"payload frame '{pl['frame']}' is not a link of {spec['urdf']}")
            fr = model.frames[fid]
            local = pin.Inertia(float(pl["mass"]), np.asarray(pl["offset"], dtype=float), np.zeros((3, 3)))
            model.inertias[fr.parentJoint] = model.inertias[fr.parentJoint] + fr.placement.act(local)
        model.gravity.linear = np.asarray(spec.get("gravity", [0.0, 0.0, -9.81]), dtype=float)
        self.model, self.data = model, model.createData()
        pin.framesForwardKinematics(self.full, self.full_data, pin.neutral(self.full))
        names = [model.names[j] for j in range(1, model.njoints)]
        if sorted(names) != sorted(joint_names):
            extra = sorted(set(joint_names) - set(names))
            missing = sorted(set(names) - set(joint_names))
            raise ValueError(f"trajectory joints do not match the model: not in the model {extra[:5]}, "
                             f"missing from the trajectory {missing[:5]}")
        self.jids = [model.getJointId(n) for n in joint_names]
        self.iv = np.array([model.idx_vs[j] for j in self.jids])
        self.kind = {n: ("P" if model.joints[model.getJointId(n)].shortname().startswith("JointModelP")
                         and "Planar" not in model.joints[model.getJointId(n)].shortname() else "R")
                     for n in joint_names}

    @staticmethod
    def _set(model, qp, jid, val):
        iq, nq = model.idx_qs[jid], model.nqs[jid]
        if nq == 2:
            qp[iq], qp[iq + 1] = math.cos(val), math.sin(val)
        else:
            qp[iq] = val

    def q(self, x) -> np.ndarray:
        qp = pin.neutral(self.model)
        for k, jid in enumerate(self.jids):
            self._set(self.model, qp, jid, float(x[k]))
        return qp

    def tangent(self, x) -> np.ndarray:
        out = np.zeros(self.model.nv)
        out[self.iv] = x
        return out

    def frame_id(self, name: str) -> int:
        fid = self.model.getFrameId(name, pin.BODY)
        if fid >= len(self.model.frames):
            raise ValueError(f"no link frame '{name}' in the model")
        return fid

    def loop_residual(self, x, loops, jacobian=False):
        """(phi, J in trajectory joint order or None) at coordinates x."""
        qp = self.q(x)
        pin.framesForwardKinematics(self.model, self.data, qp)
        if jacobian:
            pin.computeJointJacobians(self.model, self.data, qp)
        rows, jrows = [], []
        for lp in loops:
            pz = self.full_data.oMf[self.full.getFrameId(lp["point"], pin.BODY)]
            rz = self.full_data.oMf[self.full.getFrameId(lp["ref"], pin.BODY)]
            r0 = rz.actInv(pz.act(lp["offset"]))
            fp, fr = self.frame_id(lp["point"]), self.frame_id(lp["ref"])
            mp, mr = self.data.oMf[fp], self.data.oMf[fr]
            point = mp.act(lp["offset"])
            rows.append(lp["axes"] @ (mr.actInv(point) - r0))
            if jacobian:
                jp = pin.getFrameJacobian(self.model, self.data, fp, pin.LOCAL_WORLD_ALIGNED)
                jr = pin.getFrameJacobian(self.model, self.data, fr, pin.LOCAL_WORLD_ALIGNED)
                arm = mp.rotation @ lp["offset"]
                d = point - mr.translation
                jpt = jp[:3] - pin.skew(arm) @ jp[3:]
                jrows.append(lp["axes"] @ mr.rotation.T @ (jpt - jr[:3] + pin.skew(d) @ jr[3:]))
        phi = np.concatenate(rows) if rows else np.zeros(0)
        jac = (np.vstack(jrows)[:, self.iv] if jrows else np.zeros((0, len(self.iv)))) if jacobian else None
        return phi, jac

    def rnea(self, q, v, a) -> np.ndarray:
        return pin.rnea(self.model, self.data, self.q(q), self.tangent(v), self.tangent(a))[self.iv]

    def frame_position(self, x, name: str) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, self.q(x))
        return self.data.oMf[self.frame_id(name)].translation.copy()


# ------------------------------------------------------------------------------------- checks
class Verdicts:
    def __init__(self):
        self.rows: list[dict] = []

    def add(self, check: str, value: float, tol: float, where: str = "", info: bool = False):
        ok = bool(np.isfinite(value) and value <= tol)
        self.rows.append({"check": check, "value": float(value), "tol": float(tol),
                          "verdict": "INFO" if info else ("PASS" if ok else "FAIL"), "where": where})

    def fail(self, check: str, where: str):
        self.rows.append({"check": check, "value": float("nan"), "tol": float("nan"), "verdict": "FAIL",
                          "where": where})

    @property
    def failed(self) -> list[str]:
        return [r["check"] for r in self.rows if r["verdict"] == "FAIL"]

    def table(self) -> str:
        out = [f"{'check':34s} {'max value':>12s} {'tolerance':>10s}  verdict  where"]
        for r in self.rows:
            out.append(f"{r['check']:34s} {r['value']:12.3e} {r['tol']:10.1e}  {r['verdict']:7s}  {r['where']}")
        return "\n".join(out)


def _arr(doc, key, rows, cols):
    a = np.asarray(doc.get(key, []), dtype=float)
    if cols == 0:
        return np.zeros((rows, 0))
    return a.reshape(rows, cols)


def _excess(x, lo, hi):
    """(signed max excess relative to max(|lo|, |hi|), where): negative = margin to the nearest bound."""
    e = np.maximum(lo - x, x - hi)
    k = int(np.argmax(e))
    return float(e[k]) / max(abs(lo), abs(hi), 1e-12), k


def certify(traj_path: str, problem_path: str | None = None, tol: dict | None = None,
            model_dir: str | None = None, tree_limits: str | None = None) -> Verdicts:
    """Run every check on trajectory file `traj_path` (see the module doc)."""
    tol = dict(DEFAULT_TOL, **(tol or {}))
    vd = Verdicts()
    with open(traj_path, encoding="utf-8") as fh:
        doc = json.load(fh)
    names, acts = doc["joint_names"], doc["actuator_names"]
    rows = doc.get("constraint_names") or []
    nk = len(doc["q"])
    N, nv, na, nc = nk - 1, len(names), len(acts), len(rows)
    dt = float(doc["dt"])
    Q, V = _arr(doc, "q", N + 1, nv), _arr(doc, "v", N + 1, nv)
    A, U = _arr(doc, "a", N, nv), _arr(doc, "u", N, na)
    L = _arr(doc, "lambda", N, nc) if nc else np.zeros((N, 0))
    finite = all(np.all(np.isfinite(x)) for x in (Q, V, A, U, L))
    vd.add("finite values", 0.0 if finite else float("inf"), 0.0, "" if finite else "NaN or inf in q/v/a/u/lambda")
    try:
        pm = PinModel(doc["model"], names)
    except (ValueError, RuntimeError) as exc:
        vd.fail("model", str(exc))
        return vd
    loops = []
    if doc["model"].get("loops"):
        loops, _ = read_loops(doc["model"]["loops"])
        file_rows = [r for lp in loops for r in lp["rows"]]
        if file_rows != rows:
            vd.fail("constraint rows", f"trajectory lists {len(rows)} rows, the loop file {len(file_rows)}"
                    f" (first difference: {next((a, b) for a, b in zip(rows + [''] * 99, file_rows + [''] * 99) if a != b)})")
            return vd
    elif nc:
        vd.fail("constraint rows", f"{nc} multipliers but no loop file in the model entry")
        return vd
    # loop residual
    worst, where = 0.0, ""
    jacs, taus = [], []
    for k in range(N + 1):
        phi, jac = pm.loop_residual(Q[k], loops, jacobian=k < N)
        if phi.size and np.max(np.abs(phi)) > worst:
            i = int(np.argmax(np.abs(phi)))
            worst, where = float(np.max(np.abs(phi))), f"knot {k}, row {rows[i]}"
        if k < N:
            jacs.append(jac)
    vd.add("loop residual (m)", worst, tol["loop"], where)
    # dynamics
    ia = np.array([names.index(a) for a in acts], dtype=int)
    res = np.zeros((N, nv))
    for k in range(N):
        tau = pm.rnea(Q[k], V[k], A[k])
        taus.append(tau)
        r = tau.copy()
        r[ia] -= U[k]
        if nc:
            r -= jacs[k].T @ L[k]
        res[k] = r
    scale = max(1.0, float(np.max(np.abs(taus)))) if N else 1.0
    k, j = np.unravel_index(int(np.argmax(np.abs(res))), res.shape) if N else (0, 0)
    vd.add("dynamics residual (rel. max|tau|)", float(np.max(np.abs(res))) / scale if N else 0.0, tol["dynamics"],
           f"interval {k}, joint {names[j]} ({res[k, j]:.3e}; max|tau| {scale:.3g})")
    # integration
    for label, r in (("integration velocity", V[1:] - V[:-1] - dt * A), ("integration position", Q[1:] - Q[:-1] - dt * V[1:])):
        k, j = np.unravel_index(int(np.argmax(np.abs(r))), r.shape)
        vd.add(label, float(np.max(np.abs(r))), tol["integration"], f"interval {k}, joint {names[j]}")
    t = np.asarray(doc.get("t", []), dtype=float)
    vd.add("time grid", float(np.max(np.abs(t - dt * np.arange(N + 1)))) if t.size == N + 1 else float("inf"),
           1e-12 * max(1.0, dt * N), f"{t.size} times for {N + 1} knots")
    # limits
    lim = doc.get("limits") or {}
    samples = {"position": (lambda n: Q[1:, names.index(n)], 1), "velocity": (lambda n: V[1:, names.index(n)], 1),
               "effort": (lambda n: U[:, acts.index(n)], 0)}
    for kind in ("position", "velocity", "effort"):
        worst, where = -np.inf, "none imposed"
        for n, (lo, hi) in (lim.get(kind) or {}).items():
            lo = -np.inf if lo is None else lo
            hi = np.inf if hi is None else hi
            known = names if kind != "effort" else acts
            if n not in known:
                vd.fail(f"limit: {kind}", f"limit on unknown '{n}'")
                continue
            x = samples[kind][0](n)
            e, k = _excess(x, lo, hi)
            if e >= worst:
                worst, where = e, f"{n} at {'knot' if samples[kind][1] else 'interval'} {k + samples[kind][1]} " \
                                   f"({x[k]:.6g} in [{lo:.6g}, {hi:.6g}])"
        vd.add(f"limit: {kind} (rel.)", max(worst, 0.0), tol["limits"],
               where if worst > 0 else f"closest: {where}")
    if problem_path:
        if tree_limits:
            doc = dict(doc, tree_limits=tree_limits)
        _problem_checks(vd, doc, pm, loops, problem_path, tol, model_dir, Q, V, U, N, dt)
    return vd


def _problem_checks(vd, doc, pm, loops, problem_path, tol, model_dir, Q, V, U, N, dt):
    from ocp.problem import read_problem  # the TOML reader only (no model, no CasADi)

    p = read_problem(problem_path, model_dir, doc.get("variant"), None)
    names = doc["joint_names"]
    vd.add("horizon (N, dt)", abs(N - p.intervals) + abs(dt - p.dt) / p.dt, 1e-12, f"N {N} vs {p.intervals}, dt {dt} vs {p.dt}")
    # independent joints (full: from the loop file; tree: every joint)
    if doc.get("variant") == "tree" or not doc["model"].get("loops"):
        ind = list(names)
    else:
        _, subs = read_loops(doc["model"]["loops"])
        listed = {j for s in subs for j in s["joints"] + s["active"] + s["independent"]}
        chosen = {j for s in subs for j in s["independent"]}
        ind = [n for n in names if n in chosen or n not in listed]
    ii = np.array([names.index(n) for n in ind], dtype=int)
    q_ref = np.array([p.start_independent.get(n, 0.0) for n in ind])
    v_ref = np.array([p.start_velocity.get(n, 0.0) for n in ind])
    err = max(float(np.max(np.abs(Q[0, ii] - q_ref))), float(np.max(np.abs(V[0, ii] - v_ref))))
    vd.add("start (independent q0, v0)", err, tol["start"], "")
    for f in p.frames:
        e = float(np.linalg.norm(pm.frame_position(Q[N], f.frame) - np.asarray(f.target)))
        vd.add(f"tracking error {f.frame} (m)", e, tol["tracking"], "final knot")
    # imposed actuator limits vs the limits file
    lim = doc.get("limits") or {}
    fl = p.flags
    expect = []
    if doc.get("variant") == "tree":
        tree = {j: g for g in p.limits.tree for j in g.joints}
        motors = {j: g for g in p.limits.motor for j in g.joints}
        for n in names:
            g = tree.get(n)
            if g:
                tq, sp = g.capacity(doc.get("tree_limits") or _tree_set(doc, p, g, n))
            elif n in motors:  # a serial motor keeps its own limits in the tree abstraction
                tq = motors[n].effort if fl["motor_effort"] else p.tree_default_torque
                sp = p.tree_default_speed if not fl["motor_speed"] else motors[n].speed
            else:
                tq, sp = p.tree_default_torque, p.tree_default_speed
            expect += [("effort", n, tq)] + ([("velocity", n, sp)] if sp is not None else [])
    else:
        for g in p.limits.linear:
            for n in g.joints:
                if fl["stroke"]:
                    expect += [("position", n, (g.stroke[0] - g.offset, g.stroke[1] - g.offset))]
                if fl["actuator_speed"]:
                    expect += [("velocity", n, g.speed)]
                if fl["actuator_force"]:
                    expect += [("effort", n, g.force)]
        for g in p.limits.motor:
            for n in g.joints:
                if fl["motor_effort"]:
                    expect += [("effort", n, g.effort)]
    worst, where = 0.0, "all present"
    for kind, n, val in expect:
        got = (lim.get(kind) or {}).get(n)
        want = (-val, val) if not isinstance(val, tuple) else val
        if got is None:
            worst, where = float("inf"), f"{kind} limit of {n} missing"
            break
        d = max(abs(got[0] - want[0]), abs(got[1] - want[1])) / max(abs(want[0]), abs(want[1]))
        if d > worst:
            worst, where = d, f"{kind} {n}: {got} vs {list(want)}"
    vd.add("imposed limits = limits file (rel.)", worst, 1e-9, where)
    # objective with Pinocchio kinematics
    if "objective" in doc:
        obj = _objective(p, pm, doc, ind, Q, V, U, N, dt)
        rep = float(doc["objective"])
        vd.add("objective (rel. diff.)", abs(obj - rep) / max(abs(obj), 1e-12), tol["objective"],
               f"recomputed {obj:.10g}, reported {rep:.10g}")


def _tree_set(doc, p, g, n):
    """Tree limit set of the trajectory: the one whose torque matches the imposed effort limit."""
    got = ((doc.get("limits") or {}).get("effort") or {}).get(n)
    for which in ("lower", "middle", "upper"):
        if got is not None and abs(got[1] - g.capacity(which)[0]) <= 1e-9 * g.capacity(which)[0]:
            return which
    return p.tree_limits


def _factor(patterns: dict, name: str, default: float) -> float:
    if name in patterns:
        return patterns[name]
    for pat, val in patterns.items():
        if fnmatch.fnmatchcase(name, pat):
            return val
    return default


def _objective(p, pm, doc, ind, Q, V, U, N, dt) -> float:
    names, acts = doc["joint_names"], doc["actuator_names"]
    ii = np.array([names.index(n) for n in ind], dtype=int)
    c = np.array([_factor(p.posture_factors, n, 1.0) for n in ind])
    q_ref = np.array([p.start_independent.get(n, 0.0) for n in ind])
    tree = doc.get("variant") == "tree"
    w = np.array([_factor(p.control_scales, a, p.tree_scale if tree else (
        p.linear_scale if pm.kind[a] == "P" else p.motor_scale)) for a in acts])

    def track(k, which):
        tot = 0.0
        for f in p.frames:
            r = pm.frame_position(Q[k], f.frame) - np.asarray(f.target)
            tot += 0.5 * (f.running if which == "run" else f.terminal) * float(r @ r)
        return tot

    total = 0.0
    for k in range(N):
        post = 0.5 * float(np.sum(c * (Q[k, ii] - q_ref) ** 2))
        run = track(k, "run") + p.control_weight * 0.5 * float(np.sum((w * U[k]) ** 2)) \
            + p.posture_running * post + p.velocity_running * 0.5 * float(np.sum(V[k, ii] ** 2))
        total += dt * run
    post = 0.5 * float(np.sum(c * (Q[N, ii] - q_ref) ** 2))
    total += track(N, "term") + p.posture_terminal * post + p.velocity_terminal * 0.5 * float(np.sum(V[N, ii] ** 2))
    return total


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", help="result directory (with trajectory.json) or a trajectory.json file")
    ap.add_argument("--problem", help="problem file: also check horizon, start, tracking, limits, objective")
    ap.add_argument("--model-dir", help="value of ${RH5V2_DIR} for --problem")
    ap.add_argument("--tree-limits", choices=["lower", "middle", "upper"],
                    help="tree variant: the limit set the imposed limits must equal (default: the trajectory's "
                         "'tree_limits' entry, else the set whose torques match the imposed ones)")
    ap.add_argument("--json", help="write the verdicts to this file")
    for k, v in DEFAULT_TOL.items():
        ap.add_argument(f"--tol-{k}", type=float, default=v)
    args = ap.parse_args(argv)
    path = Path(args.dir)
    traj = path / "trajectory.json" if path.is_dir() else path
    tol = {k: getattr(args, f"tol_{k}") for k in DEFAULT_TOL}
    try:
        vd = certify(str(traj), args.problem, tol, args.model_dir, args.tree_limits)
    except (OSError, ValueError, KeyError, json.JSONDecodeError) as exc:
        print(f"certify: cannot check {traj}: {exc}", file=sys.stderr)
        return 2
    print(f"certify {traj}")
    print(vd.table())
    bad = vd.failed
    print(f"verdict: {'FAIL (' + ', '.join(bad) + ')' if bad else 'PASS'}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"trajectory": str(traj), "checks": vd.rows, "failed": bad}, fh, indent=2)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
