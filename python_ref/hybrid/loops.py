"""Loop-closure descriptions: the entry point here is `load_loops` (dispatches on the file suffix).

Two formats (see formats.md):
- the robot makers' `submechanisms.yml` (RH5v2): each `loop_constraints` entry with `cut_joint: C`
  constrains the origin of link `C_Link` (one of the two listed bodies) in the frame of the other
  listed body, along 6-vector axes [angular; linear] of which only linear ones are supported.
  Rows are named `<C>/<axis name>`. Keys we do not use are ignored (`contextual_name` is kept,
  `baumgarte_stabilization_parameter` and `jointnames` are ignored).
- the project-native TOML loop file (`[[submechanism]]` with `[[submechanism.loop]]`). Unknown keys
  are errors. Rows are named `<loop name>/<axis>` with axis "x", "y", "z" or "a<i>" for the i-th
  axis of the loop given as a vector.

Axes must be unit vectors (|norm - 1| <= 1e-6, then normalised exactly); anything else is an error,
so a residual is always in metres.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .model import Model


class LoopFileError(ValueError):
    """Malformed or inconsistent loop description (message names the file and the entry)."""


@dataclass
class Loop:
    """One loop closure: point P = origin of `point_frame` + `point_offset` (m, in point_frame) is held
    at its q = 0 position in `reference_frame` along `axes` (unit vectors in reference_frame).
    `axis_names[i]` names row i: the row is `<name>/<axis_names[i]>`."""

    name: str
    point_frame: str
    reference_frame: str
    axes: np.ndarray  # (k, 3)
    axis_names: list[str]
    point_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def row_names(self) -> list[str]:
        return [f"{self.name}/{a}" for a in self.axis_names]


@dataclass
class Submechanism:
    """A submechanism: its movable spanning-tree joints, actuated (`active`) and `independent` ones, and
    its loops (empty for serial submechanisms)."""

    name: str
    type: str
    joints: list[str]
    active: list[str]
    independent: list[str]
    loops: list[Loop] = field(default_factory=list)
    contextual_name: str | None = None
    file_path: str | None = None


@dataclass
class LoopSet:
    """All submechanisms of a robot, read from `source`."""

    source: str
    submechanisms: list[Submechanism]

    @property
    def loops(self) -> list[Loop]:
        return [lp for s in self.submechanisms for lp in s.loops]

    @property
    def row_names(self) -> list[str]:
        """Name of every constraint row, in the order of the residual vector."""
        return [r for lp in self.loops for r in lp.row_names]

    @property
    def n_rows(self) -> int:
        return sum(len(lp.axis_names) for lp in self.loops)

    def check(self, model: Model) -> None:
        """Raise LoopFileError if a frame or joint named here is not in `model` (locked joints are fine)."""
        for lp in self.loops:
            for role, fr in (("point_frame", lp.point_frame), ("reference_frame", lp.reference_frame)):
                if fr not in model.frames:
                    raise LoopFileError(
                        f"{self.source}: loop '{lp.name}' {role} '{fr}' is not a link of {model.urdf_path}"
                    )
        movable = set(model.joint_names) | set(model.locked)
        for s in self.submechanisms:
            for role, names in (("joints", s.joints), ("active", s.active), ("independent", s.independent)):
                for n in names:
                    if n not in movable:
                        raise LoopFileError(
                            f"{self.source}: submechanism '{s.contextual_name or s.name}' {role} names '{n}',"
                            f" which is not a movable joint of {model.urdf_path}"
                        )

    def _collect(self, model: Model, attr: str) -> list[str]:
        listed: set[str] = set()
        chosen: set[str] = set()
        for s in self.submechanisms:
            listed |= set(s.joints) | set(s.active) | set(s.independent)
            chosen |= set(getattr(s, attr))
        # joints in no submechanism are serial joints: active and independent
        return [n for n in model.joint_names if n in chosen or n not in listed]

    def independent_joints(self, model: Model) -> list[str]:
        """Independent joints of `model` in model order (locked ones dropped, unlisted ones added)."""
        return self._collect(model, "independent")

    def active_joints(self, model: Model) -> list[str]:
        """Actuated joints of `model` in model order (locked ones dropped, unlisted ones added)."""
        return self._collect(model, "active")


def _unit(vec, where: str) -> np.ndarray:
    try:
        v = np.asarray(vec, dtype=float).reshape(3)
    except (TypeError, ValueError) as exc:
        raise LoopFileError(f"{where}: axis must be 3 numbers, found {vec!r}") from exc
    n = float(np.linalg.norm(v))
    if not math.isfinite(n) or abs(n - 1.0) > 1e-6:
        raise LoopFileError(f"{where}: axis {v.tolist()} is not a unit vector (norm {n})")
    return v / n


def _check_unique(loops: list[Loop], source: str) -> None:
    seen: set[str] = set()
    for lp in loops:
        if lp.name in seen:
            raise LoopFileError(f"{source}: loop name '{lp.name}' appears twice")
        seen.add(lp.name)


def load_submechanisms_yml(path: str | Path, file_path: str | None = None) -> LoopSet:
    """Read a makers' submechanisms.yml. With `file_path`, keep only the submechanisms whose
    `file_path` equals it (e.g. "ALElbow.urdf" to go with that single-mechanism URDF)."""
    import yaml  # PyYAML, pinned in python_ref/requirements.txt

    src = str(path)
    try:
        with open(path, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
    except (OSError, yaml.YAMLError) as exc:
        raise LoopFileError(f"{src}: cannot read YAML: {exc}") from exc
    if not isinstance(doc, dict) or not isinstance(doc.get("submechanisms"), list):
        raise LoopFileError(f"{src}: expected a top-level list 'submechanisms'")
    subs: list[Submechanism] = []
    for k, s in enumerate(doc["submechanisms"]):
        where = f"{src}: submechanisms[{k}]"
        if not isinstance(s, dict):
            raise LoopFileError(f"{where}: expected a mapping")
        if file_path is not None and s.get("file_path") != file_path:
            continue
        loops: list[Loop] = []
        for c in s.get("loop_constraints") or []:
            cut = c.get("cut_joint")
            pred, succ = c.get("predecessor_body"), c.get("successor_body")
            if not cut or not pred or not succ:
                raise LoopFileError(f"{where}: loop constraint needs cut_joint, predecessor_body, successor_body")
            point = f"{cut}_Link"
            if point == pred:
                ref = succ
            elif point == succ:
                ref = pred
            else:
                raise LoopFileError(
                    f"{where}: cut joint '{cut}': neither predecessor_body '{pred}' nor successor_body"
                    f" '{succ}' is '{point}'"
                )
            axes, names = [], []
            for a in c.get("constraint_axes") or []:
                aw = f"{where} cut '{cut}' axis '{a.get('name')}'"
                vec = np.asarray(a.get("axis"), dtype=float).reshape(-1)
                if vec.shape != (6,):
                    raise LoopFileError(f"{aw}: expected a 6-vector [angular; linear], found {a.get('axis')!r}")
                if np.any(vec[:3] != 0.0):
                    raise LoopFileError(f"{aw}: angular constraint axes are not supported")
                if not a.get("name"):
                    raise LoopFileError(f"{aw}: axis without a name")
                axes.append(_unit(vec[3:], aw))
                names.append(str(a["name"]))
            if not axes:
                raise LoopFileError(f"{where}: cut joint '{cut}' has no constraint_axes")
            loops.append(Loop(cut, point, ref, np.array(axes), names))
        subs.append(
            Submechanism(
                name=str(s.get("name", "")),
                type=str(s.get("type", "")),
                joints=list(s.get("jointnames_spanningtree") or []),
                active=list(s.get("jointnames_active") or []),
                independent=list(s.get("jointnames_independent") or []),
                loops=loops,
                contextual_name=s.get("contextual_name"),
                file_path=s.get("file_path"),
            )
        )
    if file_path is not None and not subs:
        raise LoopFileError(f"{src}: no submechanism has file_path '{file_path}'")
    out = LoopSet(src, subs)
    _check_unique(out.loops, src)
    return out


_SUB_KEYS = {"name", "type", "joints", "active", "independent", "loop"}
_LOOP_KEYS = {"name", "point_frame", "point_offset", "reference_frame", "axes"}
_NAMED_AXES = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}


def _str_list(val, where: str) -> list[str]:
    if not isinstance(val, list) or not all(isinstance(x, str) for x in val):
        raise LoopFileError(f"{where}: expected a list of joint names, found {val!r}")
    return list(val)


def load_loops_toml(path: str | Path) -> LoopSet:
    """Read a project-native loop file (formats.md). Unknown keys are errors."""
    src = str(path)
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise LoopFileError(f"{src}: cannot read TOML: {exc}") from exc
    extra = set(doc) - {"submechanism"}
    if extra:
        raise LoopFileError(f"{src}: unknown top-level keys {sorted(extra)} (expected [[submechanism]])")
    subs: list[Submechanism] = []
    names: set[str] = set()
    for k, s in enumerate(doc.get("submechanism", [])):
        where = f"{src}: submechanism[{k}]"
        extra = set(s) - _SUB_KEYS
        if extra:
            raise LoopFileError(f"{where}: unknown keys {sorted(extra)}")
        name = s.get("name")
        if not isinstance(name, str) or not name:
            raise LoopFileError(f"{where}: needs a 'name'")
        if name in names:
            raise LoopFileError(f"{where}: submechanism name '{name}' appears twice")
        names.add(name)
        where = f"{src}: submechanism '{name}'"
        loops: list[Loop] = []
        for i, lp in enumerate(s.get("loop", [])):
            lw = f"{where} loop[{i}]"
            extra = set(lp) - _LOOP_KEYS
            if extra:
                raise LoopFileError(f"{lw}: unknown keys {sorted(extra)}")
            for key in ("name", "point_frame", "reference_frame", "axes"):
                if key not in lp:
                    raise LoopFileError(f"{lw}: missing key '{key}'")
            lw = f"{where} loop '{lp['name']}'"
            axes, anames = [], []
            if not isinstance(lp["axes"], list) or not lp["axes"]:
                raise LoopFileError(f"{lw}: 'axes' must be a non-empty list")
            for ai, ax in enumerate(lp["axes"]):
                if isinstance(ax, str):
                    if ax not in _NAMED_AXES:
                        raise LoopFileError(f"{lw}: axis '{ax}' is not \"x\", \"y\", \"z\" or a 3-vector")
                    axes.append(_NAMED_AXES[ax])
                    anames.append(ax)
                else:
                    axes.append(_unit(ax, f"{lw} axis {ai}"))
                    anames.append(f"a{ai}")
            if len(set(anames)) != len(anames):
                raise LoopFileError(f"{lw}: an axis is listed twice")
            off = lp.get("point_offset", [0.0, 0.0, 0.0])
            try:
                off = np.asarray(off, dtype=float).reshape(3)
            except (TypeError, ValueError) as exc:
                raise LoopFileError(f"{lw}: point_offset must be 3 numbers, found {off!r}") from exc
            loops.append(Loop(str(lp["name"]), str(lp["point_frame"]), str(lp["reference_frame"]),
                              np.array(axes), anames, off))
        subs.append(
            Submechanism(
                name=name,
                type=str(s.get("type", "")),
                joints=_str_list(s.get("joints", []), f"{where} joints"),
                active=_str_list(s.get("active", []), f"{where} active"),
                independent=_str_list(s.get("independent", []), f"{where} independent"),
                loops=loops,
            )
        )
    out = LoopSet(src, subs)
    _check_unique(out.loops, src)
    return out


def load_loops(path: str | Path, file_path: str | None = None) -> LoopSet:
    """Load a loop description: `.yml`/`.yaml` (makers' format) or `.toml` (project format)."""
    suffix = Path(path).suffix.lower()
    if suffix in (".yml", ".yaml"):
        return load_submechanisms_yml(path, file_path)
    if suffix == ".toml":
        if file_path is not None:
            raise LoopFileError(f"{path}: file_path selection applies to submechanisms.yml only")
        return load_loops_toml(path)
    raise LoopFileError(f"{path}: unknown loop file type '{suffix}' (expected .yml, .yaml or .toml)")
