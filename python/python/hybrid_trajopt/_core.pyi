"""Type stubs of the extension module hybrid_trajopt._core (re-exported by hybrid_trajopt).

Units are SI (m, rad, s, kg, N, N m). Joint-indexed vectors follow `Model.joint_names` (the
Rust model's order: depth-first over the URDF tree). Every array returned is a new float64
numpy array. Bad input raises ValueError, unreadable files OSError, with the CLI's messages.
"""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike[str]]
_Vector = npt.ArrayLike
_F64 = npt.NDArray[np.float64]

class Model:
    """A robot model: URDF spanning tree, loop closures, locked joints, payloads."""

    @staticmethod
    def from_urdf(
        urdf: _Path,
        loops: Optional[_Path] = None,
        lock: Union[Mapping[str, float], Sequence[str], None] = None,
        payloads: Optional[Sequence[Mapping[str, Any]]] = None,
        gravity: Optional[Sequence[float]] = None,
    ) -> "Model":
        """Loads a model.

        Args:
            urdf: URDF file (the spanning tree of the mechanism).
            loops: loop description: the makers' ``submechanisms.yml`` or our ``.loops.toml``.
            lock: joints to fix: ``{joint: value}`` (rad or m), or joint names / shell patterns
                (``"Head*"``) fixed at 0.
            payloads: rigidly attached masses ``[{"frame": link, "mass": kg, "offset": [x, y, z],
                "inertia": [ixx, ixy, ixz, iyy, iyz, izz]}]`` (offset and inertia optional; the
                inertia is about the centre of mass, in the frame's axes).
            gravity: in the base frame (m/s²), default ``[0, 0, -9.81]``.
        """
    @property
    def name(self) -> str: ...
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def joint_names(self) -> List[str]:
        """Movable joints in model order (the order of q, v, a, tau)."""
    @property
    def frame_names(self) -> List[str]:
        """Frames: one per URDF link."""
    @property
    def actuator_names(self) -> List[str]:
        """Actuated joints (columns of u), in model order."""
    @property
    def independent_names(self) -> List[str]:
        """Independent joints (what `assemble` takes), in model order."""
    @property
    def constraint_names(self) -> List[str]:
        """Rows of the loop residual, ``"<loop>/<axis>"``."""
    @property
    def locked_joints(self) -> Dict[str, float]: ...
    @property
    def gravity(self) -> _F64: ...
    def rnea(self, q: _Vector, v: _Vector, a: _Vector) -> _F64:
        """Inverse dynamics tau (nv): M(q) a + b(q, v), gravity and payloads included."""
    def crba(self, q: _Vector) -> _F64:
        """Joint-space mass matrix M(q), nv x nv."""
    def rnea_derivatives(self, q: _Vector, v: _Vector, a: _Vector) -> Tuple[_F64, _F64]:
        """(dtau_dq, dtau_dv), each nv x nv (row i = tau_i)."""
    def frame_placement(self, q: _Vector, name: str) -> _F64:
        """4 x 4 homogeneous placement [[R, p], [0, 1]] of frame `name` in the base frame."""
    def loop_residual(self, q: _Vector) -> _F64:
        """Loop residual phi(q) (m), rows in `constraint_names` order."""
    def loop_jacobian(self, q: _Vector) -> _F64:
        """Loop Jacobian d phi / d q (rows x nv)."""
    def assemble(self, independent: Mapping[str, float], warm_start: Optional[_Vector] = None) -> _F64:
        """Configuration q (nq) with every loop closed and the independent joints at the given
        values (others 0): continuation from q = 0, or Newton from `warm_start`."""
    def actuator_map(self, q: _Vector) -> "ActuationMap":
        """Velocity maps between independent joints and actuators at an assembled q."""
    def vector(self, values: Mapping[str, float], default: float = 0.0) -> _F64:
        """Joint-space vector (nv) from ``{joint: value}``; others `default`."""
    def as_dict(self, x: _Vector) -> Dict[str, float]:
        """``{joint: value}`` from a joint-space vector."""

class ActuationMap:
    """Velocity maps at one configuration: qdot = G qdot_I, qdot_A = G_A qdot_I."""

    @property
    def g(self) -> _F64:
        """G, nv x n_independent."""
    @property
    def g_act(self) -> _F64:
        """G_A (actuator Jacobian), n_actuators x n_independent."""
    def independent_efforts(self, u: _Vector) -> _F64:
        """Independent-joint efforts G_A^T u produced by actuator efforts u."""
    def actuator_efforts(self, tau_i: _Vector) -> _F64:
        """Actuator efforts producing independent-joint efforts tau_i (inverse statics)."""

class Problem:
    """A lift problem resolved against its model. Picklable (as its input: files and edits)."""

    @staticmethod
    def from_file(path: _Path, model_dir: Optional[_Path] = None) -> "Problem":
        """Reads a problem file (TOML). `model_dir` replaces ``${RH5V2_DIR}`` (default: the
        environment variable RH5V2_DIR, else ../shared/models/rh5v2)."""
    @staticmethod
    def from_toml(text: str, base_dir: _Path, model_dir: Optional[_Path] = None) -> "Problem":
        """A problem given as TOML text; its relative paths are relative to `base_dir`."""
    @staticmethod
    def from_dict(sections: Mapping[str, Any], base_dir: _Path, model_dir: Optional[_Path] = None) -> "Problem":
        """A problem given as a dict of a problem file's sections (read and checked as TOML)."""
    def with_payload(self, frame: str, mass: float, offset: Optional[Sequence[float]] = None) -> "Problem":
        """Payload of `mass` kg on `frame` (replacing the mass of the one there; 0 removes it)."""
    def with_target(self, frame: str, xyz: Sequence[float]) -> "Problem":
        """Target (m, base frame) of the frame tracking term of `frame`."""
    def with_intervals(self, n: int) -> "Problem":
        """N intervals over the same duration."""
    def with_variant(self, kind: str, tree_limits: Optional[str] = None) -> "Problem":
        """``"full"`` or ``"tree"`` (limit set ``"lower"``, ``"middle"``, ``"upper"``)."""
    def with_start(self, independent: Mapping[str, float]) -> "Problem":
        """Start at these independent-joint values (others 0), assembled."""
    @property
    def name(self) -> str: ...
    @property
    def variant(self) -> str: ...
    @property
    def tree_limits(self) -> Optional[str]: ...
    @property
    def intervals(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def model(self) -> Model:
        """The model solved on (tree abstraction for the tree variant), with the problem's
        locked joints and payloads."""
    @property
    def full_model(self) -> Model: ...
    @property
    def q0(self) -> _F64: ...
    @property
    def v0(self) -> _F64: ...
    @property
    def targets(self) -> Dict[str, List[float]]: ...
    @property
    def payloads(self) -> List[Dict[str, Any]]: ...
    @property
    def path(self) -> str: ...

class Result:
    """A solve's status, trajectory and summary. Picklable."""

    @property
    def status(self) -> str:
        """``"solved"``, ``"acceptable_solved"``, ``"max_iterations"``, ``"time_limit"``, ..."""
    @property
    def success(self) -> bool: ...
    @property
    def iterations(self) -> int: ...
    @property
    def objective(self) -> float: ...
    @property
    def wall_time(self) -> float:
        """Seconds."""
    @property
    def t(self) -> _F64:
        """Knot times (s), N + 1."""
    @property
    def q(self) -> _F64:
        """(N + 1) x nv positions."""
    @property
    def v(self) -> _F64:
        """(N + 1) x nv velocities."""
    @property
    def a(self) -> _F64:
        """N x nv accelerations."""
    @property
    def u(self) -> _F64:
        """N x n_actuators efforts (N or N m)."""
    @property
    def lam(self) -> _F64:
        """N x n_rows loop-closure forces."""
    @property
    def loop_residual(self) -> _F64:
        """max |phi(q_k)| per knot (m)."""
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def actuator_names(self) -> List[str]: ...
    @property
    def constraint_names(self) -> List[str]: ...
    @property
    def summary(self) -> Dict[str, Any]:
        """summary.json as a dict."""
    @property
    def trajectory(self) -> Dict[str, Any]:
        """trajectory.json as a dict."""
    def save(self, dir: _Path) -> None:
        """Writes trajectory.json, summary.json and the SVG plots into `dir`."""

def solve(
    problem: Problem,
    *,
    solver: str = "auto",
    max_iter: Optional[int] = None,
    max_time: Optional[float] = None,
    warm_start: Union[Result, _Path, None] = None,
    log: bool = False,
    settings: Optional[Mapping[str, Any]] = None,
) -> Result:
    """Solves `problem` (the GIL is released meanwhile).

    Args:
        solver: ``"auto"`` (the Gauss-Newton SQP, and the interior point from its best
            iterate when the SQP stalls or fails), ``"sqp"`` (Gauss-Newton SQP) or ``"ipm"`` (interior
            point with the exact Hessian; `settings` apply to the SQP only).
        max_iter: iteration limit instead of the problem file's.
        max_time: wall-time limit (s); the status is then ``"time_limit"`` (either solver).
        warm_start: a previous Result or a trajectory.json path (matched by joint name,
            resampled in time).
        log: print the iteration log to stderr.
        settings: SQP settings over the file's ``[solver]`` table (same keys).

    A solve that does not converge is not an error: check `Result.status` / `Result.success`.
    """
