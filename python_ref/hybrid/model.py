"""Kinematic tree model built from a URDF: the entry point here is `build_model`.

One body per movable joint (revolute, continuous, prismatic). Fixed joints are merged into the parent
body: their inertia is added to it and their child link stays as a frame. Locked joints (a dict
joint name -> value) are merged the same way at the given value, like Pinocchio's
`buildReducedModel`. Payloads (point masses or full rigid bodies attached to a named frame) are added
to the inertia of that frame's body.

Conventions: joint order is depth-first over the URDF tree from the root link, children in the order
their joints appear in the file (see formats.md). The universe (root link and everything fixed to it)
has body index -1. Every body frame is the frame of its joint (URDF convention). Units: m, rad, kg.

Every frame also stores `zero_rotation`/`zero_translation`: its world placement at q = 0 of the
ORIGINAL URDF (all joints, locked ones included, at 0). Loop residuals use this as their reference
(r0), so locking a joint at a non-zero value does not redefine what "assembled" means.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .urdf import UrdfRobot, UrdfError, parse_urdf


class ModelError(ValueError):
    """Bad model-building input (unknown joint or frame, bad payload, locked value out of limits)."""


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of `angle` (rad) about the unit vector `axis` (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    c, s = math.cos(angle), math.sin(angle)
    ax = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return c * np.eye(3) + s * ax + (1.0 - c) * np.outer(a, a)


@dataclass
class Inertia:
    """Spatial inertia about the body-frame origin, in body-frame axes.

    `mass` (kg), `first_moment` h = mass * com (kg m), `rot_origin` = rotational inertia about the
    frame origin (kg m^2). Additive when expressed in the same frame.
    """

    mass: float = 0.0
    first_moment: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rot_origin: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    @staticmethod
    def from_com(mass: float, com, inertia_com=None) -> "Inertia":
        """Inertia of a body of `mass` with centre of mass `com` and inertia `inertia_com` about the com."""
        c = np.asarray(com, dtype=float).reshape(3)
        ic = np.zeros((3, 3)) if inertia_com is None else np.asarray(inertia_com, dtype=float).reshape(3, 3)
        io = ic + mass * (float(c @ c) * np.eye(3) - np.outer(c, c))
        return Inertia(float(mass), mass * c, io)

    def com(self) -> np.ndarray:
        """Centre of mass (m); the origin for a massless body."""
        return self.first_moment / self.mass if self.mass > 0.0 else np.zeros(3)

    def transformed(self, rotation: np.ndarray, translation: np.ndarray) -> "Inertia":
        """This inertia (given in frame F) expressed in frame B, where F is placed in B by (R, p)."""
        c_f = self.com()
        ic_f = self.rot_origin - self.mass * (float(c_f @ c_f) * np.eye(3) - np.outer(c_f, c_f))
        c_b = rotation @ c_f + translation
        return Inertia.from_com(self.mass, c_b, rotation @ ic_f @ rotation.T)

    def __add__(self, other: "Inertia") -> "Inertia":
        return Inertia(
            self.mass + other.mass, self.first_moment + other.first_moment, self.rot_origin + other.rot_origin
        )


@dataclass
class Payload:
    """A rigid payload attached to frame `frame`.

    `mass` (kg) sits at `offset` (m, in the frame's axes). `inertia` (kg m^2, about the payload's
    centre of mass, in the frame's axes) defaults to zero, i.e. a point mass.
    """

    frame: str
    mass: float
    offset: tuple = (0.0, 0.0, 0.0)
    inertia: np.ndarray | None = None


@dataclass
class Joint:
    """A movable joint (one body). `parent` is the parent body index (-1: universe).

    (`rotation`, `translation`) place the joint frame at q = 0 in the parent body frame; `axis` is a
    unit vector in the joint frame. `kind` is "R" (revolute/continuous, rad) or "P" (prismatic, m).
    Limits as in the URDF (+-inf when absent).
    """

    name: str
    urdf_type: str
    parent: int
    rotation: np.ndarray
    translation: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    velocity: float
    effort: float
    urdf_xyz: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def origin_length(self) -> float:
        """Length (m) of the joint's URDF <origin xyz>. For the RH5v2 linear actuators the actuator
        length is q + origin_length (NOTES.md)."""
        return float(np.linalg.norm(self.urdf_xyz))

    @property
    def kind(self) -> str:
        return "P" if self.urdf_type == "prismatic" else "R"

    def motion(self, value: float) -> tuple[np.ndarray, np.ndarray]:
        """Numeric joint motion (R, p) at `value`, in the joint frame."""
        if self.kind == "P":
            return np.eye(3), self.axis * value
        return axis_rotation(self.axis, value), np.zeros(3)


@dataclass
class Frame:
    """A link frame: placed by (`rotation`, `translation`) in the frame of body `body` (-1: universe).

    `zero_rotation`/`zero_translation`: world placement at q = 0 of the original URDF.
    """

    name: str
    body: int
    rotation: np.ndarray
    translation: np.ndarray
    zero_rotation: np.ndarray
    zero_translation: np.ndarray


@dataclass
class Model:
    """The immutable tree model. `joints[i]` is body i; `inertias[i]` its inertia in its own frame."""

    name: str
    urdf_path: str
    joints: list[Joint]
    inertias: list[Inertia]
    frames: dict[str, Frame]
    locked: dict[str, float]
    payloads: list[Payload]

    @property
    def nq(self) -> int:
        """Number of coordinates (= nv; one per movable joint)."""
        return len(self.joints)

    @property
    def nv(self) -> int:
        """Number of velocities."""
        return len(self.joints)

    @property
    def joint_names(self) -> list[str]:
        """Joint names in model order."""
        return [j.name for j in self.joints]

    def index(self, joint: str) -> int:
        """Index of a movable joint; raises ModelError naming the joint if it is not in the model."""
        for i, j in enumerate(self.joints):
            if j.name == joint:
                return i
        why = " (it is locked)" if joint in self.locked else ""
        raise ModelError(f"{self.urdf_path}: '{joint}' is not a movable joint of the model{why}")

    def frame(self, name: str) -> Frame:
        """The frame of link `name`; raises ModelError if there is none."""
        if name not in self.frames:
            raise ModelError(f"{self.urdf_path}: no frame (link) named '{name}'")
        return self.frames[name]

    def vector(self, values: dict[str, float], default: float = 0.0) -> np.ndarray:
        """Vector in model order from a dict joint name -> value (unknown names are errors)."""
        out = np.full(self.nq, default, dtype=float)
        for k, val in values.items():
            out[self.index(k)] = float(val)
        return out

    def as_dict(self, x) -> dict[str, float]:
        """Dict joint name -> value of a vector in model order."""
        x = np.asarray(x, dtype=float).reshape(-1)
        return {j.name: float(x[i]) for i, j in enumerate(self.joints)}

    def lower_limits(self) -> np.ndarray:
        return np.array([j.lower for j in self.joints])

    def upper_limits(self) -> np.ndarray:
        return np.array([j.upper for j in self.joints])

    def velocity_limits(self) -> np.ndarray:
        return np.array([j.velocity for j in self.joints])

    def effort_limits(self) -> np.ndarray:
        return np.array([j.effort for j in self.joints])

    def total_mass(self) -> float:
        """Mass of all moving bodies (kg); the universe's mass is not stored."""
        return float(sum(i.mass for i in self.inertias))


def _link_inertia(robot: UrdfRobot, link: str) -> Inertia:
    ine = robot.links[link].inertial
    if ine is None or ine.mass == 0.0 and not np.any(ine.inertia):
        return Inertia()
    return Inertia.from_com(ine.mass, ine.com, ine.rotation @ ine.inertia @ ine.rotation.T)


def build_model(
    urdf: str | Path | UrdfRobot,
    locked: dict[str, float] | None = None,
    payloads: list[Payload] | None = None,
) -> Model:
    """Build the tree model of a URDF (path or parsed `UrdfRobot`).

    `locked`: joint name -> value (rad or m) of movable joints to fix (merged like fixed joints).
    `payloads`: rigid payloads added to the inertia of their frame's body.
    Raises UrdfError / ModelError with the file and the offending joint or frame.
    """
    robot = urdf if isinstance(urdf, UrdfRobot) else parse_urdf(urdf)
    locked = dict(locked or {})
    payloads = list(payloads or [])
    for name, value in locked.items():
        j = robot.joint(name)
        if j.type == "fixed":
            raise ModelError(f"{robot.path}: cannot lock joint '{name}': it is a fixed joint")
        if not (j.lower - 1e-12 <= float(value) <= j.upper + 1e-12) or not math.isfinite(float(value)):
            raise ModelError(
                f"{robot.path}: locked value {value} of joint '{name}' is outside its limits [{j.lower}, {j.upper}]"
            )

    joints: list[Joint] = []
    inertias: list[Inertia] = []
    universe_inertia = Inertia()
    # link name -> (body index, R, p of the link frame in the body frame)
    place: dict[str, tuple[int, np.ndarray, np.ndarray]] = {robot.root: (-1, np.eye(3), np.zeros(3))}
    zero: dict[str, tuple[np.ndarray, np.ndarray]] = {robot.root: (np.eye(3), np.zeros(3))}

    def add_inertia(body: int, inertia: Inertia) -> None:
        nonlocal universe_inertia
        if body < 0:
            universe_inertia = universe_inertia + inertia
        else:
            inertias[body] = inertias[body] + inertia

    add_inertia(-1, _link_inertia(robot, robot.root))
    for uj in robot.depth_first_joints():
        body, r_pb, p_pb = place[uj.parent]
        # joint frame at q = 0 in the parent body frame
        r0 = r_pb @ uj.rotation
        p0 = r_pb @ uj.xyz + p_pb
        rz, pz = zero[uj.parent]
        zero[uj.child] = (rz @ uj.rotation, rz @ uj.xyz + pz)
        if uj.type == "fixed" or uj.name in locked:
            if uj.name in locked:
                jt = Joint(uj.name, uj.type, body, r0, p0, uj.axis, uj.lower, uj.upper, uj.velocity, uj.effort,
                           uj.xyz)
                rm, pm = jt.motion(float(locked[uj.name]))
                r_child, p_child = r0 @ rm, r0 @ pm + p0
            else:
                r_child, p_child = r0, p0
            place[uj.child] = (body, r_child, p_child)
            add_inertia(body, _link_inertia(robot, uj.child).transformed(r_child, p_child))
            continue
        joints.append(
            Joint(uj.name, uj.type, body, r0, p0, uj.axis, uj.lower, uj.upper, uj.velocity, uj.effort, uj.xyz)
        )
        inertias.append(_link_inertia(robot, uj.child))
        place[uj.child] = (len(joints) - 1, np.eye(3), np.zeros(3))

    frames = {
        name: Frame(name, b, r, p, zero[name][0], zero[name][1]) for name, (b, r, p) in place.items()
    }
    for pl in payloads:
        if pl.frame not in frames:
            raise ModelError(f"{robot.path}: payload frame '{pl.frame}' is not a link of the model")
        if not (math.isfinite(pl.mass) and pl.mass >= 0.0):
            raise ModelError(f"{robot.path}: payload at '{pl.frame}' has invalid mass {pl.mass}")
        fr = frames[pl.frame]
        inertia = Inertia.from_com(pl.mass, pl.offset, pl.inertia)
        add_inertia(fr.body, inertia.transformed(fr.rotation, fr.translation))
    return Model(robot.name, robot.path, joints, inertias, frames, locked, payloads)


__all__ = ["Inertia", "Payload", "Joint", "Frame", "Model", "ModelError", "UrdfError", "build_model"]
