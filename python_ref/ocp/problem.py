"""Reading a lift-OCP problem file (README.md, "Problem files"): the entry point here is `read_problem`.

Pure data: this module parses and checks the TOML, resolves paths and `${VAR}` references and
reads the limits file and the joint position limits file, but builds no model (see
`ocp/setup.py`). Unknown keys are errors, like the Rust reader (serde `deny_unknown_fields`).

Paths in the file are relative to the problem file. `${RH5V2_DIR}` is replaced by, in this order,
the `model_dir` argument (CLI `--model-dir`), the environment variable RH5V2_DIR, or
`../shared/models/rh5v2` relative to the current directory; it is made absolute before the
relative-path rule applies. Any other `${VAR}` must be set in the environment.

Units: SI (m, rad, s, kg, N, N m). `*_deg` keys of the limits file are converted to rad / rad/s.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path


class ProblemError(ValueError):
    """Bad problem, limits or joint-limits file (message names the file and the key)."""


# `mpc` configures `sqp-solve mpc` (the controller), not the lift's OCP: accepted and not read.
_TOP = {"name", "model", "variant", "horizon", "start", "cost", "limits", "solver", "mpc"}
_MODEL = {"urdf", "loops", "gravity", "lock", "locked", "payloads", "limits", "joint_position_limits"}
_PAYLOAD = {"frame", "mass", "offset"}
_VARIANT = {"kind", "tree_limits"}
_HORIZON = {"duration", "intervals", "transcription"}
_START = {"independent", "velocity"}
_COST = {"frame", "control", "posture", "velocity"}
_FRAME = {"frame", "target", "running", "terminal"}
_CONTROL = {"weight", "linear_scale", "motor_scale", "tree_scale", "scales"}
_POSTURE = {"running", "terminal", "factors", "reference"}
_VELOCITY = {"running", "terminal"}
_LIMIT_FLAGS = {"stroke": True, "actuator_speed": True, "actuator_force": True, "motor_effort": True,
                "motor_speed": False, "serial_positions": True, "tree_positions": True}
_LIMIT_NUMS = {"tree_default_torque": 400.0, "tree_default_speed": 3.14}


@dataclass
class FrameCost:
    """Position tracking of the origin of link `frame` towards `target` (m, base frame)."""

    frame: str
    target: tuple
    running: float
    terminal: float


@dataclass
class LinearGroup:
    """`[[linear]]`: actuator length = joint value + offset within stroke (m); |force| (N), |speed| (m/s)."""

    joints: list
    offset: float
    stroke: tuple
    force: float
    speed: float


@dataclass
class MotorGroup:
    """`[[motor]]`: |effort| (N m); |speed| (rad/s), None = the URDF velocity limit."""

    joints: list
    effort: float
    speed: float | None


@dataclass
class TreeGroup:
    """`[[tree]]`: range (rad, or None), torque and speed capacities [lower, upper] (N m, rad/s)."""

    joints: list
    range: tuple | None
    torque: tuple
    speed: tuple

    def capacity(self, which: str) -> tuple[float, float]:
        """(torque, speed) of the limit set `which` ("lower", "middle" = mean, "upper")."""
        if which == "lower":
            return self.torque[0], self.speed[0]
        if which == "upper":
            return self.torque[1], self.speed[1]
        return 0.5 * (self.torque[0] + self.torque[1]), 0.5 * (self.speed[0] + self.speed[1])


@dataclass
class LimitsSpec:
    """The limits file (ocp_spec.md section 1, src/model/limits.rs)."""

    path: str | None
    linear: list = field(default_factory=list)
    motor: list = field(default_factory=list)
    tree: list = field(default_factory=list)


@dataclass
class Problem:
    """A parsed problem file. Paths are absolute; maps are joint name -> value."""

    path: str
    name: str
    urdf: str
    loops: str | None
    gravity: tuple
    lock: list
    locked: dict
    payloads: list  # of (frame, mass, (x, y, z))
    limits: LimitsSpec
    joint_position_limits_path: str | None
    joint_position_limits: dict  # name -> (lo, hi); joints absent here use the URDF limits
    variant: str
    tree_limits: str
    duration: float
    intervals: int
    transcription: str
    start_independent: dict
    start_velocity: dict
    frames: list
    control_weight: float
    linear_scale: float
    motor_scale: float
    tree_scale: float
    control_scales: dict
    posture_running: float
    posture_terminal: float
    posture_factors: dict
    velocity_running: float
    velocity_terminal: float
    flags: dict
    tree_default_torque: float
    tree_default_speed: float
    solver: dict

    @property
    def dt(self) -> float:
        return self.duration / self.intervals


def _keys(table, allowed: set, where: str) -> dict:
    if not isinstance(table, dict):
        raise ProblemError(f"{where}: expected a table, found {table!r}")
    extra = sorted(set(table) - allowed)
    if extra:
        raise ProblemError(f"{where}: unknown keys {extra} (allowed: {sorted(allowed)})")
    return table


def _num(val, where: str, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(float(val)):
        raise ProblemError(f"{where}: expected a finite number, found {val!r}")
    x = float(val)
    if positive and x <= 0.0:
        raise ProblemError(f"{where}: expected a positive number, found {x}")
    if nonneg and x < 0.0:
        raise ProblemError(f"{where}: expected a non-negative number, found {x}")
    return x


def _vec(val, n: int, where: str) -> tuple:
    if not isinstance(val, list) or len(val) != n:
        raise ProblemError(f"{where}: expected {n} numbers, found {val!r}")
    return tuple(_num(x, f"{where}[{i}]") for i, x in enumerate(val))


def _num_map(val, where: str) -> dict:
    if not isinstance(val, dict):
        raise ProblemError(f"{where}: expected a table name = number, found {val!r}")
    return {str(k): _num(v, f"{where}.{k}") for k, v in val.items()}


def default_model_dir(model_dir: str | None = None) -> str:
    """The value of ${RH5V2_DIR}: `model_dir`, else $RH5V2_DIR, else ../shared/models/rh5v2 (CWD)."""
    d = model_dir or os.environ.get("RH5V2_DIR") or "../shared/models/rh5v2"
    return str(Path(d).resolve())


def resolve_path(text: str, base: Path, where: str, model_dir: str | None = None) -> str:
    """Expand ${VAR} and make `text` absolute (relative paths are relative to `base`)."""

    def sub(m: re.Match) -> str:
        var = m.group(1)
        if var == "RH5V2_DIR":
            return default_model_dir(model_dir)
        if var not in os.environ:
            raise ProblemError(f"{where}: environment variable '{var}' in '{text}' is not set")
        return str(Path(os.environ[var]).resolve())

    expanded = re.sub(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}", sub, text)
    p = Path(expanded)
    return str((p if p.is_absolute() else base / p).resolve())


def read_limits(path: str | None) -> LimitsSpec:
    """Parse a limits file (None: no limits)."""
    if path is None:
        return LimitsSpec(None)
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ProblemError(f"{path}: cannot read limits file: {exc}") from exc
    _keys(doc, {"linear", "motor", "tree"}, path)
    out = LimitsSpec(path)
    for i, g in enumerate(doc.get("linear", [])):
        w = f"{path}: linear[{i}]"
        _keys(g, {"joints", "offset", "stroke", "force", "speed"}, w)
        stroke = _vec(g.get("stroke"), 2, f"{w}.stroke")
        if not stroke[0] < stroke[1]:
            raise ProblemError(f"{w}.stroke: expected min < max, found {list(stroke)}")
        out.linear.append(LinearGroup(list(g.get("joints", [])), _num(g.get("offset", 0.0), f"{w}.offset"),
                                      stroke, _num(g.get("force"), f"{w}.force", positive=True),
                                      _num(g.get("speed"), f"{w}.speed", positive=True)))
    for i, g in enumerate(doc.get("motor", [])):
        w = f"{path}: motor[{i}]"
        _keys(g, {"joints", "effort", "speed"}, w)
        sp = g.get("speed")
        out.motor.append(MotorGroup(list(g.get("joints", [])), _num(g.get("effort"), f"{w}.effort", positive=True),
                                    None if sp is None else _num(sp, f"{w}.speed", positive=True)))
    for i, g in enumerate(doc.get("tree", [])):
        w = f"{path}: tree[{i}]"
        _keys(g, {"joints", "range", "range_deg", "torque", "speed", "speed_deg"}, w)
        if "range" in g and "range_deg" in g:
            raise ProblemError(f"{w}: give `range` or `range_deg`, not both")
        rng = None
        if "range" in g:
            rng = _vec(g["range"], 2, f"{w}.range")
        elif "range_deg" in g:
            rng = tuple(math.radians(x) for x in _vec(g["range_deg"], 2, f"{w}.range_deg"))
        if ("speed" in g) == ("speed_deg" in g):
            raise ProblemError(f"{w}: give exactly one of `speed` (rad/s) or `speed_deg`")
        speed = _vec(g["speed"], 2, f"{w}.speed") if "speed" in g else tuple(
            math.radians(x) for x in _vec(g["speed_deg"], 2, f"{w}.speed_deg"))
        torque = _vec(g.get("torque"), 2, f"{w}.torque")
        if torque[0] <= 0 or speed[0] <= 0 or torque[1] < torque[0] or speed[1] < speed[0]:
            raise ProblemError(f"{w}: torque {list(torque)} / speed {list(speed)}: need 0 < lower <= upper")
        out.tree.append(TreeGroup(list(g.get("joints", [])), rng, torque, speed))
    return out


def read_joint_position_limits(path: str | None) -> dict:
    """Position limits name -> (lo, hi) from a makers' joint_limits.yml or a TOML `[positions]` file."""
    if path is None:
        return {}
    if path.endswith((".yml", ".yaml")):
        import yaml

        try:
            with open(path, encoding="utf-8") as fh:
                doc = yaml.safe_load(fh)
        except (OSError, yaml.YAMLError) as exc:
            raise ProblemError(f"{path}: cannot read YAML: {exc}") from exc
        lim = doc.get("limits") if isinstance(doc, dict) else None
        if not isinstance(lim, dict) or not isinstance(lim.get("names"), list) \
                or not isinstance(lim.get("elements"), list) or len(lim["names"]) != len(lim["elements"]):
            raise ProblemError(f"{path}: expected limits.names and limits.elements of equal length")
        out = {}
        for name, el in zip(lim["names"], lim["elements"]):
            try:
                lo, hi = float(el["min"]["position"]), float(el["max"]["position"])
            except (KeyError, TypeError, ValueError) as exc:
                raise ProblemError(f"{path}: joint '{name}': need min.position and max.position") from exc
            out[str(name)] = (lo, hi)
        return out
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ProblemError(f"{path}: cannot read TOML: {exc}") from exc
    _keys(doc, {"positions"}, path)
    return {str(k): _vec(v, 2, f"{path}: positions.{k}") for k, v in doc.get("positions", {}).items()}


def read_problem(path: str | Path, model_dir: str | None = None, variant: str | None = None,
                 tree_limits: str | None = None) -> Problem:
    """Parse problem file `path`. `variant` / `tree_limits` override the file's [variant] table."""
    src = str(Path(path).resolve())
    base = Path(src).parent
    try:
        with open(src, "rb") as fh:
            doc = tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ProblemError(f"{src}: cannot read problem file: {exc}") from exc
    _keys(doc, _TOP, src)
    m = _keys(doc.get("model", {}), _MODEL, f"{src}: [model]")
    if "urdf" not in m:
        raise ProblemError(f"{src}: [model] needs `urdf`")
    rp = lambda key: None if m.get(key) is None else resolve_path(str(m[key]), base, f"{src}: model.{key}", model_dir)  # noqa: E731
    payloads = []
    for i, p in enumerate(m.get("payloads", [])):
        w = f"{src}: model.payloads[{i}]"
        _keys(p, _PAYLOAD, w)
        if not isinstance(p.get("frame"), str):
            raise ProblemError(f"{w}: needs `frame`")
        payloads.append((p["frame"], _num(p.get("mass"), f"{w}.mass", nonneg=True),
                         _vec(p.get("offset", [0.0, 0.0, 0.0]), 3, f"{w}.offset")))
    lock = m.get("lock", [])
    if not isinstance(lock, list) or not all(isinstance(x, str) for x in lock):
        raise ProblemError(f"{src}: model.lock: expected a list of joint names or patterns, found {lock!r}")
    var = _keys(doc.get("variant", {}), _VARIANT, f"{src}: [variant]")
    kind = variant or var.get("kind", "full")
    tl = tree_limits or var.get("tree_limits", "upper")
    if kind not in ("full", "tree"):
        raise ProblemError(f"{src}: variant.kind: expected \"full\" or \"tree\", found {kind!r}")
    if tl not in ("lower", "middle", "upper"):
        raise ProblemError(f"{src}: variant.tree_limits: expected lower|middle|upper, found {tl!r}")
    hz = _keys(doc.get("horizon", {}), _HORIZON, f"{src}: [horizon]")
    n = hz.get("intervals")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ProblemError(f"{src}: horizon.intervals: expected a positive integer, found {n!r}")
    trans = hz.get("transcription", "euler")
    if trans != "euler":
        raise ProblemError(f"{src}: horizon.transcription: only \"euler\" is implemented, found {trans!r}")
    st = _keys(doc.get("start", {}), _START, f"{src}: [start]")
    cost = _keys(doc.get("cost", {}), _COST, f"{src}: [cost]")
    frames = []
    for i, f in enumerate(cost.get("frame", [])):
        w = f"{src}: cost.frame[{i}]"
        _keys(f, _FRAME, w)
        if not isinstance(f.get("frame"), str):
            raise ProblemError(f"{w}: needs `frame`")
        frames.append(FrameCost(f["frame"], _vec(f.get("target"), 3, f"{w}.target"),
                                _num(f.get("running", 0.0), f"{w}.running", nonneg=True),
                                _num(f.get("terminal", 0.0), f"{w}.terminal", nonneg=True)))
    ctl = _keys(cost.get("control", {}), _CONTROL, f"{src}: cost.control")
    pos = _keys(cost.get("posture", {}), _POSTURE, f"{src}: cost.posture")
    if pos.get("reference", "start") != "start":
        raise ProblemError(f"{src}: cost.posture.reference: only \"start\" is an option, found {pos['reference']!r}")
    vel = _keys(cost.get("velocity", {}), _VELOCITY, f"{src}: cost.velocity")
    lim = _keys(doc.get("limits", {}), set(_LIMIT_FLAGS) | set(_LIMIT_NUMS), f"{src}: [limits]")
    flags = {}
    for k, d in _LIMIT_FLAGS.items():
        val = lim.get(k, d)
        if not isinstance(val, bool):
            raise ProblemError(f"{src}: limits.{k}: expected true or false, found {val!r}")
        flags[k] = val
    limits_path = rp("limits")
    jpl_path = rp("joint_position_limits")
    solver = doc.get("solver", {})
    if not isinstance(solver, dict):
        raise ProblemError(f"{src}: [solver]: expected a table")
    nn = lambda t, k, w, d=0.0: _num(t.get(k, d), f"{src}: {w}.{k}", nonneg=True)  # noqa: E731
    return Problem(
        path=src, name=str(doc.get("name", Path(src).stem)), urdf=rp("urdf"), loops=rp("loops"),
        gravity=_vec(m.get("gravity", [0.0, 0.0, -9.81]), 3, f"{src}: model.gravity"),
        lock=list(lock), locked=_num_map(m.get("locked", {}), f"{src}: model.locked"), payloads=payloads,
        limits=read_limits(limits_path), joint_position_limits_path=jpl_path,
        joint_position_limits=read_joint_position_limits(jpl_path), variant=kind, tree_limits=tl,
        duration=_num(hz.get("duration"), f"{src}: horizon.duration", positive=True), intervals=n,
        transcription=trans,
        start_independent=_num_map(st.get("independent", {}), f"{src}: start.independent"),
        start_velocity=_num_map(st.get("velocity", {}), f"{src}: start.velocity"),
        frames=frames, control_weight=nn(ctl, "weight", "cost.control"),
        linear_scale=nn(ctl, "linear_scale", "cost.control", 1.0),
        motor_scale=nn(ctl, "motor_scale", "cost.control", 1.0),
        tree_scale=nn(ctl, "tree_scale", "cost.control", 1.0),
        control_scales=_num_map(ctl.get("scales", {}), f"{src}: cost.control.scales"),
        posture_running=nn(pos, "running", "cost.posture"), posture_terminal=nn(pos, "terminal", "cost.posture"),
        posture_factors=_num_map(pos.get("factors", {}), f"{src}: cost.posture.factors"),
        velocity_running=nn(vel, "running", "cost.velocity"), velocity_terminal=nn(vel, "terminal", "cost.velocity"),
        flags=flags, tree_default_torque=_num(lim.get("tree_default_torque", 400.0), f"{src}: limits.tree_default_torque", positive=True),
        tree_default_speed=_num(lim.get("tree_default_speed", 3.14), f"{src}: limits.tree_default_speed", positive=True),
        solver=solver,
    )
