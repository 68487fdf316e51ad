"""hybrid: our own CasADi (SX) rigid-body model of series-parallel hybrid robots.

The entry point here is `load_robot` (URDF + optional loop file -> Model, LoopSet, Dynamics).
Modules: `urdf` (URDF reader), `model` (tree model: fixed/locked joint merging, payloads),
`loops` (submechanisms.yml / native TOML loop files), `symbolic` (SX kinematics, RNEA, loop residual).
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
