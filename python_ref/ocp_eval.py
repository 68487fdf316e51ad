#!/usr/bin/env python3
"""Evaluate any trajectory.json (sqp-solve's or solve_ipopt.py's) under a problem file.

The entry point here is `evaluate_files` (CLI: `main`). For each trajectory it prints the objective
of the transcription in README.md, "The OCP" and its terms, the constraint violations by kind (dynamics,
integration, loop, bounds), the final tracking error and the start mismatch, computed with
python_ref/ocp (CasADi functions of our own model) with vectors matched by name. Use it to show
"both solutions' costs under each other's evaluation": the objective each solver reports next to
the one recomputed here.

Usage: python python_ref/ocp_eval.py PROBLEM.toml TRAJ_OR_DIR [...] [--variant full|tree]
       [--tree-limits lower|middle|upper] [--model-dir DIR] [--json OUT]
The variant defaults to the trajectory's "variant". Exit status 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ocp.evaluate import TrajectoryError, align, evaluate, load_trajectory
from ocp.problem import ProblemError, read_problem
from ocp.setup import build_ocp
from ocp.transcription import TERM_NAMES, Transcription

_CACHE: dict = {}


def traj_path(p: str) -> str:
    q = Path(p)
    return str(q / "trajectory.json") if q.is_dir() else str(q)


def evaluate_files(problem: str, trajectories: list[str], variant: str | None = None,
                   tree_limits: str | None = None, model_dir: str | None = None) -> list[dict]:
    """Report dicts (ocp.evaluate.evaluate + "reported_objective", "path") for each trajectory."""
    out = []
    for t in trajectories:
        doc = load_trajectory(traj_path(t))
        var = variant or doc.get("variant") or None
        key = (problem, var, tree_limits, model_dir)
        if key not in _CACHE:
            tr = Transcription(build_ocp(read_problem(problem, model_dir, var, tree_limits)))
            _CACHE[key] = tr
        tr = _CACHE[key]
        rep = evaluate(tr, align(doc, tr))
        rep["reported_objective"] = doc.get("objective")
        rep["path"] = traj_path(t)
        rep["variant"] = tr.ocp.variant
        out.append(rep)
    return out


def format_report(rep: dict) -> str:
    cv = rep["constraint_violation"]
    lines = [f"{rep['path']} [{rep['variant']}]",
             f"  objective        {rep['objective']:.10g} (reported {rep['reported_objective']})"]
    lines += [f"    {k:18s} {rep['objective_terms'][k]:.6g}" for k in TERM_NAMES]
    lines += [f"  dynamics         {cv['dynamics']:.3e} ({cv['dynamics_relative']:.2e} relative)",
              f"  integration      {cv['integration']:.3e}",
              f"  loop (knots 1..N){cv['loop']:.3e} m (knot 0: {cv['loop_knot0']:.1e})",
              f"  bounds           {cv['bounds']:.3e} ({cv['bounds_relative']:.2e} relative, {cv['bounds_worst']})",
              f"  start error      q0 {rep['start_error']['q0']:.2e}, v0 {rep['start_error']['v0']:.2e}"]
    lines += [f"  tracking {k:14s} {1e3 * v:.4f} mm" for k, v in rep["tracking_error"].items()]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problem")
    ap.add_argument("trajectories", nargs="+")
    ap.add_argument("--variant", choices=["full", "tree"])
    ap.add_argument("--tree-limits", choices=["lower", "middle", "upper"])
    ap.add_argument("--model-dir")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    try:
        reps = evaluate_files(args.problem, args.trajectories, args.variant, args.tree_limits, args.model_dir)
    except (ProblemError, TrajectoryError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for r in reps:
        print(format_report(r))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(reps, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
