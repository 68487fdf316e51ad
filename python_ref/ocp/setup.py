"""Models, bounds, cost weights and initial guess of a lift OCP: the entry point here is `build_ocp`.

From a parsed `Problem` (ocp/problem.py) this builds, for the variant of ocp_spec.md section 2:
- full: the URDF with `lock`/`locked` joints and payloads, plus the loop file; active joints A
  and independent joints I from the loop file;
- tree: the same URDF with every non-independent joint (of the full model) locked at 0 too, no
  loops, every joint actuated and independent;
the simple bounds of section 3 (as "position" / "velocity" per joint, "effort" per actuator, the
same dict layout as trajectory.json["limits"]), the control scales W, the posture factors c_j,
the start q0, v0 (full: assembled by continuation from q = 0 with python_ref/assembly.py, v0 =
G v_ind) and the inverse-statics guess for u and lambda.
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass

import numpy as np

from assembly import assemble
from hybrid import Dynamics, Payload, build_model, load_loops, parse_urdf

from .problem import Problem, ProblemError


@dataclass
class Ocp:
    """Everything the transcription needs. Vectors are in model order (`joint_names`), u in
    `active` order, lambda in `rows` order, posture/velocity residuals in `independent` order."""

    problem: Problem
    dyn: Dynamics
    locked: dict
    joint_names: list
    active: list
    independent: list
    rows: list
    limits: dict  # {"position": {j: (lo, hi)}, "velocity": {j: (lo, hi)}, "effort": {a: (lo, hi)}}
    control_scale: np.ndarray  # W (n_A)
    posture_factor: np.ndarray  # c_j (n_I)
    q_ref: np.ndarray  # independent-joint posture reference (n_I)
    q0: np.ndarray
    v0: np.ndarray
    u_guess: np.ndarray
    lam_guess: np.ndarray
    assembly_residual: float
    actuator_kind: dict  # actuator -> "linear" | "motor" | "tree"

    @property
    def variant(self) -> str:
        return self.problem.variant

    @property
    def nv(self) -> int:
        return len(self.joint_names)

    @property
    def na(self) -> int:
        return len(self.active)

    @property
    def nc(self) -> int:
        return len(self.rows)

    @property
    def N(self) -> int:
        return self.problem.intervals

    @property
    def dt(self) -> float:
        return self.problem.dt

    def index(self, names) -> np.ndarray:
        """Model-order indices of joint `names`."""
        return np.array([self.dyn.model.index(n) for n in names], dtype=int)


def _match(pattern: str, name: str) -> bool:
    return pattern == name or fnmatch.fnmatchcase(name, pattern)


def _resolve_locks(problem: Problem) -> dict:
    robot = parse_urdf(problem.urdf)
    movable = [j.name for j in robot.depth_first_joints() if j.type != "fixed"]
    locked = {}
    for pat in problem.lock:
        hits = [n for n in movable if _match(pat, n)]
        if not hits:
            raise ProblemError(f"{problem.path}: model.lock pattern '{pat}' matches no movable joint of {problem.urdf}")
        locked.update({n: 0.0 for n in hits})
    for n, val in problem.locked.items():
        if n not in movable:
            raise ProblemError(f"{problem.path}: model.locked names '{n}', not a movable joint of {problem.urdf}")
        locked[n] = float(val)
    return locked


def _factor(patterns: dict, name: str, default: float = 1.0) -> float:
    """Exact name first, else the first matching pattern (file order), else `default`."""
    if name in patterns:
        return patterns[name]
    for pat, val in patterns.items():
        if fnmatch.fnmatchcase(name, pat):
            return val
    return default


def _check_patterns(patterns: dict, names: list, where: str) -> None:
    for pat in patterns:
        if not any(_match(pat, n) for n in names):
            raise ProblemError(f"{where}: '{pat}' matches none of {names}")


def _serial_tree_limit(problem, m, j: str) -> tuple[float, float]:
    """(torque, speed) bound of tree joint `j` without a tree limit group: a serial motor keeps its own
    effort (and its speed when motor speeds are limited); other joints get the tree defaults."""
    fl = problem.flags
    motor = next((g for g in problem.limits.motor if j in g.joints), None)
    if motor is None:
        return problem.tree_default_torque, problem.tree_default_speed
    tq = motor.effort if fl["motor_effort"] else problem.tree_default_torque
    sp = problem.tree_default_speed
    if fl["motor_speed"]:
        sp = motor.speed if motor.speed is not None else m.joints[m.index(j)].velocity
    return tq, sp


def _position_limit(problem: Problem, model, name: str):
    """joint_position_limits entry of `name`, else its URDF limits (None if unbounded)."""
    if name in problem.joint_position_limits:
        return tuple(problem.joint_position_limits[name])
    j = model.joints[model.index(name)]
    if np.isfinite(j.lower) and np.isfinite(j.upper):
        return (float(j.lower), float(j.upper))
    return None


def velocity_map(dyn: Dynamics, q: np.ndarray, independent: list) -> tuple[np.ndarray, np.ndarray]:
    """(G, J): q_dot = G q_dot_I with G_I = 1, G_D = -J_D^+ J_I (least-norm, like the Rust
    actuation map), J = d phi / d q at q."""
    m = dyn.model
    nv = m.nv
    ii = np.array([m.index(n) for n in independent], dtype=int)
    dd = np.array([k for k in range(nv) if k not in set(ii.tolist())], dtype=int)
    g = np.zeros((nv, len(ii)))
    g[ii, np.arange(len(ii))] = 1.0
    if dyn.loops is None or not dyn.loops.loops:
        return g, np.zeros((0, nv))
    jac = np.array(dyn.phi_jac(q)[1])
    if len(dd):
        g[dd, :] = -np.linalg.pinv(jac[:, dd]) @ jac[:, ii]
    return g, jac


def build_ocp(problem: Problem) -> Ocp:
    """Build the variant `problem.variant` of the problem (see the module doc)."""
    locked = _resolve_locks(problem)
    payloads = [Payload(f, m, tuple(o)) for f, m, o in problem.payloads]
    full_model = build_model(problem.urdf, locked=locked, payloads=payloads)
    loops = None if problem.loops is None else load_loops(problem.loops)
    full = Dynamics(full_model, loops, problem.gravity)
    if loops is None:
        ind_full = list(full_model.joint_names)
        act_full = list(full_model.joint_names)
    else:
        ind_full = loops.independent_joints(full_model)
        act_full = loops.active_joints(full_model)
    for n in problem.start_independent:
        if n not in ind_full:
            raise ProblemError(f"{problem.path}: start.independent names '{n}', not an independent joint"
                               f" (independent: {ind_full})")
    for n in problem.start_velocity:
        if n not in ind_full:
            raise ProblemError(f"{problem.path}: start.velocity names '{n}', not an independent joint")

    if problem.variant == "tree":
        locked = dict(locked)
        locked.update({n: 0.0 for n in full_model.joint_names if n not in ind_full})
        dyn = Dynamics(build_model(problem.urdf, locked=locked, payloads=payloads), None, problem.gravity)
        active = independent = list(dyn.model.joint_names)
        rows = []
    else:
        dyn, active, independent, rows = full, act_full, ind_full, list(full.row_names)
    m = dyn.model
    names = list(m.joint_names)

    # ---------------------------------------------------------------- bounds
    fl = problem.flags
    pos, vel, eff = {}, {}, {}
    kind = {}
    if problem.variant == "full":
        for g in problem.limits.linear:
            for j in g.joints:
                if j not in active or m.joints[m.index(j)].kind != "P":
                    raise ProblemError(f"{problem.limits.path}: linear actuator '{j}' is not a prismatic active joint")
                kind[j] = "linear"
                if fl["stroke"]:
                    pos[j] = (g.stroke[0] - g.offset, g.stroke[1] - g.offset)
                if fl["actuator_speed"]:
                    vel[j] = (-g.speed, g.speed)
                if fl["actuator_force"]:
                    eff[j] = (-g.force, g.force)
        for g in problem.limits.motor:
            for j in g.joints:
                if j not in active:
                    raise ProblemError(f"{problem.limits.path}: motor '{j}' is not an active joint")
                if j in kind:
                    raise ProblemError(f"{problem.limits.path}: joint '{j}' is listed twice")
                kind[j] = "motor"
                if fl["motor_effort"]:
                    eff[j] = (-g.effort, g.effort)
                if fl["motor_speed"]:
                    s = g.speed if g.speed is not None else m.joints[m.index(j)].velocity
                    vel[j] = (-s, s)
        for j in active:
            kind.setdefault(j, "linear" if m.joints[m.index(j)].kind == "P" else "motor")
        if fl["serial_positions"]:
            for j in independent:
                if j in active:
                    lim = _position_limit(problem, m, j)
                    if lim is not None:
                        pos[j] = lim
    else:
        tree = {}
        for g in problem.limits.tree:
            for j in g.joints:
                if j not in names:
                    raise ProblemError(f"{problem.limits.path}: tree limits name '{j}', not an independent joint")
                tree[j] = g
        for j in names:
            kind[j] = "tree"
            g = tree.get(j)
            if fl["tree_positions"]:
                lim = _position_limit(problem, m, j)
                if g is not None and g.range is not None:
                    lim = g.range if lim is None else (max(lim[0], g.range[0]), min(lim[1], g.range[1]))
                if lim is not None:
                    if lim[0] > lim[1]:
                        raise ProblemError(f"{problem.path}: joint '{j}': empty position range {lim}")
                    pos[j] = lim
            tq, sp = g.capacity(problem.tree_limits) if g is not None else _serial_tree_limit(problem, m, j)
            eff[j] = (-tq, tq)
            vel[j] = (-sp, sp)
    limits = {"position": {n: pos[n] for n in names if n in pos},
              "velocity": {n: vel[n] for n in names if n in vel},
              "effort": {a: eff[a] for a in active if a in eff}}

    # ---------------------------------------------------------------- cost weights
    _check_patterns(problem.control_scales, active, f"{problem.path}: cost.control.scales") \
        if problem.variant == "full" else None
    scale = []
    for a in active:
        base = problem.tree_scale if kind[a] == "tree" else (
            problem.linear_scale if kind[a] == "linear" else problem.motor_scale)
        scale.append(_factor(problem.control_scales, a, base))
    _check_patterns(problem.posture_factors, independent, f"{problem.path}: cost.posture.factors")
    factors = np.array([_factor(problem.posture_factors, j) for j in independent])
    q_ref = np.array([problem.start_independent.get(j, 0.0) for j in independent])

    # ---------------------------------------------------------------- start and initial guess
    targets = {j: problem.start_independent.get(j, 0.0) for j in independent}
    if problem.variant == "full" and loops is not None and loops.loops:
        res = assemble(dyn, targets)
        q0, resid = res.q, res.residual
    else:
        q0, resid = m.vector(targets), 0.0
    gmap, jac = velocity_map(dyn, q0, independent) if problem.variant == "full" else (np.eye(m.nv), None)
    v_ind = np.array([problem.start_velocity.get(j, 0.0) for j in independent])
    v0 = gmap @ v_ind
    grav = np.array(dyn.rnea(q0, np.zeros(m.nv), np.zeros(m.nv))).ravel()
    if problem.variant == "tree":
        u0, lam0 = grav.copy(), np.zeros(0)
    else:
        ia = np.array([m.index(a) for a in active], dtype=int)
        ga = gmap[ia, :]
        tau_i = gmap.T @ grav
        if ga.shape[0] == ga.shape[1] and np.linalg.matrix_rank(ga) == ga.shape[0]:
            u0 = np.linalg.solve(ga.T, tau_i)
        else:
            u0 = np.linalg.lstsq(ga.T, tau_i, rcond=None)[0]
        rest = grav.copy()
        rest[ia] -= u0
        lam0 = np.linalg.lstsq(jac.T, rest, rcond=None)[0] if len(rows) else np.zeros(0)
    return Ocp(problem, dyn, locked, names, list(active), list(independent), rows, limits,
               np.array(scale), factors, q_ref, q0, v0, u0, lam0, resid, kind)
