"""Minimal URDF reader (our own, xml.etree only): the entry point here is `parse_urdf`.

Reads the kinematic tree and the inertial data of a URDF file. Supported joint types: revolute,
continuous (treated like revolute, angle in rad, unbounded), prismatic (m) and fixed. Mimic tags and
floating, planar or spherical joints are rejected with a `UrdfError` naming the file and the joint.

Ignored URDF content: visual and collision geometry, materials, transmissions, gazebo tags,
`<dynamics>` (damping, friction), `<calibration>`, `<safety_controller>`.

Conventions: a link frame is the frame of the joint whose child it is. A joint's `<origin>` is the
placement of the joint frame in the parent link frame, rotation R = Rz(yaw) Ry(pitch) Rx(roll).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MOVABLE_TYPES = ("revolute", "continuous", "prismatic")
SUPPORTED_TYPES = MOVABLE_TYPES + ("fixed",)


class UrdfError(ValueError):
    """A URDF file that this reader cannot or will not load (message names file and element)."""


def rpy_to_matrix(rpy) -> np.ndarray:
    """Rotation matrix Rz(yaw) Ry(pitch) Rx(roll) of a URDF `rpy` triple (rad)."""
    r, p, y = (float(a) for a in rpy)
    cr, sr = math.cos(r), math.sin(r)
    cp, sp = math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass
class UrdfInertial:
    """Inertial data of a link, as in the file.

    `mass` in kg; `com` (m) and `rotation` place the inertial frame in the link frame; `inertia`
    (kg m^2) is the 3x3 rotational inertia about the centre of mass in the inertial frame axes.
    """

    mass: float
    com: np.ndarray
    rotation: np.ndarray
    inertia: np.ndarray


@dataclass
class UrdfLink:
    """A URDF link: name and optional inertial data (None: massless)."""

    name: str
    inertial: UrdfInertial | None


@dataclass
class UrdfJoint:
    """A URDF joint.

    `xyz` (m) and `rotation` place the joint frame in the parent link frame. `axis` is a unit vector
    in the joint frame. Limits: `lower`/`upper` in rad or m (+-inf for continuous joints), `velocity`
    in rad/s or m/s and `effort` in N m or N (inf when absent).
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: np.ndarray
    rotation: np.ndarray
    axis: np.ndarray
    lower: float = -math.inf
    upper: float = math.inf
    velocity: float = math.inf
    effort: float = math.inf


@dataclass
class UrdfRobot:
    """The parsed tree. `joints` keeps file order; `root` is the one link that is no joint's child."""

    name: str
    path: str
    links: dict[str, UrdfLink]
    joints: list[UrdfJoint]
    root: str
    children: dict[str, list[UrdfJoint]] = field(default_factory=dict)

    def joint(self, name: str) -> UrdfJoint:
        """The joint called `name`; raises UrdfError if there is none."""
        for j in self.joints:
            if j.name == name:
                return j
        raise UrdfError(f"{self.path}: no joint named '{name}'")

    def depth_first_joints(self) -> list[UrdfJoint]:
        """All joints depth-first from the root link, children in the order they appear in the file."""
        out: list[UrdfJoint] = []
        stack = [self.root]
        # iterative pre-order traversal keeping file order among siblings
        order: list[str] = []
        while stack:
            link = stack.pop()
            order.append(link)
            for j in reversed(self.children.get(link, [])):
                stack.append(j.child)
        by_child = {j.child: j for j in self.joints}
        for link in order:
            if link in by_child:
                out.append(by_child[link])
        return out


def _floats(text: str | None, n: int, default: float, where: str) -> np.ndarray:
    if text is None:
        return np.full(n, default, dtype=float)
    parts = text.split()
    if len(parts) != n:
        raise UrdfError(f"{where}: expected {n} numbers, found '{text}'")
    try:
        vals = np.array([float(p) for p in parts])
    except ValueError as exc:
        raise UrdfError(f"{where}: expected {n} numbers, found '{text}'") from exc
    if not np.all(np.isfinite(vals)):
        raise UrdfError(f"{where}: non-finite number in '{text}'")
    return vals


def _float_attr(elem: ET.Element, name: str, default: float | None, where: str) -> float:
    text = elem.get(name)
    if text is None:
        if default is None:
            raise UrdfError(f"{where}: missing attribute '{name}'")
        return default
    try:
        val = float(text)
    except ValueError as exc:
        raise UrdfError(f"{where}: attribute '{name}' is not a number: '{text}'") from exc
    if math.isnan(val):
        raise UrdfError(f"{where}: attribute '{name}' is NaN")
    return val


def _origin(elem: ET.Element, where: str) -> tuple[np.ndarray, np.ndarray]:
    o = elem.find("origin")
    if o is None:
        return np.zeros(3), np.eye(3)
    xyz = _floats(o.get("xyz"), 3, 0.0, f"{where} <origin xyz>")
    rpy = _floats(o.get("rpy"), 3, 0.0, f"{where} <origin rpy>")
    return xyz, rpy_to_matrix(rpy)


def _parse_link(elem: ET.Element, path: str) -> UrdfLink:
    name = elem.get("name")
    if not name:
        raise UrdfError(f"{path}: <link> without a name")
    where = f"{path}: link '{name}'"
    ine = elem.find("inertial")
    if ine is None:
        return UrdfLink(name, None)
    com, rot = _origin(ine, f"{where} <inertial>")
    m = ine.find("mass")
    if m is None:
        raise UrdfError(f"{where}: <inertial> without <mass>")
    mass = _float_attr(m, "value", None, f"{where} <mass>")
    if mass < 0.0:
        raise UrdfError(f"{where}: negative mass {mass}")
    inertia = np.zeros((3, 3))
    ie = ine.find("inertia")
    if ie is not None:
        v = {k: _float_attr(ie, k, 0.0, f"{where} <inertia>") for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        inertia = np.array(
            [
                [v["ixx"], v["ixy"], v["ixz"]],
                [v["ixy"], v["iyy"], v["iyz"]],
                [v["ixz"], v["iyz"], v["izz"]],
            ]
        )
    return UrdfLink(name, UrdfInertial(mass, com, rot, inertia))


def _parse_joint(elem: ET.Element, path: str) -> UrdfJoint:
    name = elem.get("name")
    if not name:
        raise UrdfError(f"{path}: <joint> without a name")
    where = f"{path}: joint '{name}'"
    jtype = elem.get("type")
    if jtype not in SUPPORTED_TYPES:
        raise UrdfError(
            f"{where}: joint type '{jtype}' is not supported (expected one of {', '.join(SUPPORTED_TYPES)})"
        )
    if elem.find("mimic") is not None:
        raise UrdfError(f"{where}: <mimic> joints are not supported")
    parent = elem.find("parent")
    child = elem.find("child")
    if parent is None or not parent.get("link") or child is None or not child.get("link"):
        raise UrdfError(f"{where}: needs <parent link=...> and <child link=...>")
    xyz, rot = _origin(elem, where)
    axis = np.array([1.0, 0.0, 0.0])
    if jtype in MOVABLE_TYPES:
        ax = elem.find("axis")
        if ax is not None:
            axis = _floats(ax.get("xyz"), 3, 0.0, f"{where} <axis xyz>")
        norm = float(np.linalg.norm(axis))
        if norm < 1e-12:
            raise UrdfError(f"{where}: zero joint axis")
        axis = axis / norm
    j = UrdfJoint(name, jtype, parent.get("link"), child.get("link"), xyz, rot, axis)
    lim = elem.find("limit")
    if jtype in ("revolute", "prismatic"):
        if lim is None:
            raise UrdfError(f"{where}: {jtype} joint without <limit>")
        j.lower = _float_attr(lim, "lower", 0.0, f"{where} <limit>")
        j.upper = _float_attr(lim, "upper", 0.0, f"{where} <limit>")
        if j.lower > j.upper:
            raise UrdfError(f"{where}: <limit> lower {j.lower} > upper {j.upper}")
    if jtype in MOVABLE_TYPES and lim is not None:
        j.velocity = _float_attr(lim, "velocity", math.inf, f"{where} <limit>")
        j.effort = _float_attr(lim, "effort", math.inf, f"{where} <limit>")
    return j


def parse_urdf(path: str | Path) -> UrdfRobot:
    """Read a URDF file into a `UrdfRobot`; raises `UrdfError` on anything unsupported or malformed."""
    path = str(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise UrdfError(f"{path}: cannot read URDF: {exc}") from exc
    if root.tag != "robot":
        raise UrdfError(f"{path}: root element is <{root.tag}>, expected <robot>")
    links: dict[str, UrdfLink] = {}
    for le in root.findall("link"):
        link = _parse_link(le, path)
        if link.name in links:
            raise UrdfError(f"{path}: duplicate link name '{link.name}'")
        links[link.name] = link
    joints: list[UrdfJoint] = []
    names: set[str] = set()
    child_of: dict[str, str] = {}
    for je in root.findall("joint"):
        j = _parse_joint(je, path)
        if j.name in names:
            raise UrdfError(f"{path}: duplicate joint name '{j.name}'")
        names.add(j.name)
        for role, link in (("parent", j.parent), ("child", j.child)):
            if link not in links:
                raise UrdfError(f"{path}: joint '{j.name}' names {role} link '{link}', which does not exist")
        if j.child in child_of:
            raise UrdfError(
                f"{path}: link '{j.child}' is the child of two joints ('{child_of[j.child]}' and '{j.name}');"
                " URDF must be a tree (describe loops in the loop file)"
            )
        child_of[j.child] = j.name
        joints.append(j)
    roots = [n for n in links if n not in child_of]
    if len(roots) != 1:
        raise UrdfError(f"{path}: expected exactly one root link, found {len(roots)}: {roots}")
    children: dict[str, list[UrdfJoint]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)
    robot = UrdfRobot(root.get("name", ""), path, links, joints, roots[0], children)
    reached = {robot.root} | {j.child for j in robot.depth_first_joints()}
    if len(reached) != len(links):
        missing = sorted(set(links) - reached)
        raise UrdfError(f"{path}: links not connected to the root '{robot.root}' (kinematic cycle?): {missing}")
    return robot
