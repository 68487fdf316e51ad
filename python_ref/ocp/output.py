"""Writing trajectory.json and summary.json (ocp_spec.md section 4): the entry point here is `write_outputs`.

trajectory.json has exactly the keys of the spec. summary.json holds the solve report: status,
iterations, wall time, objective (and its terms), constraint violations by kind, final tracking
error per frame, per-actuator limit usage with active knots, loop residual max and solver
statistics (see ocp/evaluate.py for the definitions).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .transcription import Transcription


def _clean(x):
    """JSON-safe copy: numpy to lists/floats, non-finite floats to None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


def trajectory_doc(tr: Transcription, traj: dict, objective: float, loop_residual: list) -> dict:
    """The trajectory.json document of aligned arrays `traj` (q, v, a, u, lam)."""
    ocp = tr.ocp
    p = ocp.problem
    model = {"urdf": p.urdf, "loops": p.loops if ocp.variant == "full" else None,
             "locked_joints": dict(ocp.locked),
             "payloads": [{"frame": f, "mass": m, "offset": list(o)} for f, m, o in p.payloads],
             "gravity": list(p.gravity)}
    lim = {kind: {n: [lo, hi] for n, (lo, hi) in d.items()} for kind, d in ocp.limits.items()}
    rows = lambda a: [[float(x) for x in r] for r in np.asarray(a)]  # noqa: E731
    extra = {"tree_limits": p.tree_limits} if ocp.variant == "tree" else {}
    return {"problem": p.name, "variant": ocp.variant, **extra, "dt": tr.dt,
            "t": [k * tr.dt for k in range(tr.N + 1)], "joint_names": list(ocp.joint_names),
            "q": rows(traj["q"]), "v": rows(traj["v"]), "a": rows(traj["a"]), "u": rows(traj["u"]),
            "lambda": rows(traj["lam"]), "actuator_names": list(ocp.active),
            "constraint_names": list(ocp.rows), "loop_residual": [float(x) for x in loop_residual],
            "model": model, "limits": lim, "objective": float(objective)}


def write_outputs(out_dir: str, tr: Transcription, traj: dict, report: dict, summary: dict) -> tuple[Path, Path]:
    """Write DIR/trajectory.json and DIR/summary.json; `report` is ocp.evaluate.evaluate's result,
    `summary` the solver part (status, iterations, wall_time_s, ...)."""
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    tdoc = trajectory_doc(tr, traj, report["objective"], report["loop_residual"])
    sdoc = dict(summary)
    sdoc.update({k: report[k] for k in ("objective", "objective_terms", "constraint_violation", "tracking_error",
                                         "actuators", "loop_residual_max", "start_error")})
    tp, sp = d / "trajectory.json", d / "summary.json"
    with open(tp, "w", encoding="utf-8") as fh:
        json.dump(_clean(tdoc), fh, indent=None, separators=(",", ":"))
        fh.write("\n")
    with open(sp, "w", encoding="utf-8") as fh:
        json.dump(_clean(sdoc), fh, indent=2)
        fh.write("\n")
    return tp, sp
