"""hybrid: our own CasADi (SX) rigid-body model of series-parallel hybrid robots.

The entry point here is `load_robot` (URDF + optional loop file -> `Dynamics`, holding `.model`
and `.loops`). Modules: `urdf` (URDF reader), `model` (tree model: fixed/locked joint merging,
payloads), `loops` (submechanisms.yml / native TOML loop files), `symbolic` (SX kinematics, RNEA,
loop residual). Validated against Pinocchio by python_ref/test_symbolic_dynamics.py.

Typical use (an OCP transcription, N knots):

    dyn = load_robot("../shared/models/rh5v2/RH5v2.urdf", "../shared/models/rh5v2/submechanisms.yml",
                     locked={"HeadPitch": 0.0, ...}, payloads=[Payload("GLBase_Link", 7.5, (0, 0, 0.1))])
    m = dyn.model                                  # m.nq, m.joint_names, m.lower_limits(), ...
    act = dyn.loops.active_joints(m)               # actuated joints (u), model order
    ind = dyn.loops.independent_joints(m)
    r = dyn.id_residual(act).map(N)(Q, V, A, U, LAM)   # RNEA - S^T u - J^T lam, columns = knots
    c = dyn.phi.map(N)(Q)                          # loop residuals (m), rows dyn.row_names
    p, R = dyn.fk(["GLBase_Link"])(q)              # world placement of frames

Joint vectors are in model order (depth-first, formats.md); use `m.vector(dict)` / `m.as_dict(x)`
to go from and to joint names.
"""

from __future__ import annotations

from pathlib import Path

from .loops import Loop, LoopFileError, LoopSet, Submechanism, load_loops, load_loops_toml, load_submechanisms_yml
from .model import Frame, Inertia, Joint, Model, ModelError, Payload, build_model
from .symbolic import Dynamics
from .urdf import UrdfError, parse_urdf


def load_robot(
    urdf: str | Path,
    loops: str | Path | None = None,
    locked: dict[str, float] | None = None,
    payloads: list[Payload] | None = None,
    gravity=(0.0, 0.0, -9.81),
    loops_file_path: str | None = None,
) -> Dynamics:
    """Build the model of `urdf` (with `locked` joints and `payloads`), read `loops` (.yml or .toml,
    optionally only the submechanisms whose `file_path` is `loops_file_path`) and return the
    `Dynamics` object; its `.model` and `.loops` hold the model and the loop set."""
    model = build_model(urdf, locked=locked, payloads=payloads)
    loop_set = None if loops is None else load_loops(loops, loops_file_path)
    return Dynamics(model, loop_set, gravity)


__all__ = [
    "Dynamics", "Frame", "Inertia", "Joint", "Loop", "LoopFileError", "LoopSet", "Model", "ModelError",
    "Payload", "Submechanism", "UrdfError", "build_model", "load_loops", "load_loops_toml",
    "load_robot", "load_submechanisms_yml", "parse_urdf",
]
