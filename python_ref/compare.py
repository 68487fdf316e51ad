#!/usr/bin/env python3
"""Compare two lift-OCP results (trajectory.json + summary.json of the sqp-solve output format, src/ocp/solution.rs).

The entry point here is `compare` (CLI: `main`). Prints each result's status, iterations, wall
time and objective, the objective difference (absolute and relative), and the largest differences
max |dq|, |dv| (knots), |da|, |du|, |dlambda| (intervals), with the joint/actuator/row and knot,
all matched by name. With --problem it also evaluates both trajectories under the problem file
(python_ref/ocp_eval.py) and prints each solution's cost as its solver reported it and as
recomputed here, so a difference in objective can be told apart from a difference in evaluation.

Usage: python python_ref/compare.py DIR_A DIR_B [--problem PROBLEM.toml] [--rtol 1e-4] [--model-dir DIR]
It also checks that both results are of the same transcription (variant, horizon, names, start,
the imposed bounds in trajectory["limits"]).
Exit status: 0 if both statuses are solved/acceptable, the transcriptions are the same and the
objectives agree within --rtol; 1 otherwise; 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


OK_STATUS = ("solved", "acceptable")


def _load(d: str) -> tuple[dict, dict, str]:
    p = Path(d)
    traj = p / "trajectory.json" if p.is_dir() else p
    with open(traj, encoding="utf-8") as fh:
        doc = json.load(fh)
    summ = traj.parent / "summary.json"
    sdoc = {}
    if summ.exists():
        with open(summ, encoding="utf-8") as fh:
            sdoc = json.load(fh)
    return doc, sdoc, str(traj)


def _max_diff(a: dict, b: dict, key: str, names_key: str, knots: bool) -> tuple[float, str]:
    na, nb = a.get(names_key) or [], b.get(names_key) or []
    common = [n for n in na if n in set(nb)]
    if not common:
        return 0.0, "no common names" if (na or nb) else "-"
    xa = np.asarray(a[key], dtype=float).reshape(-1, len(na))[:, [na.index(n) for n in common]]
    xb = np.asarray(b[key], dtype=float).reshape(-1, len(nb))[:, [nb.index(n) for n in common]]
    if xa.shape != xb.shape:
        raise ValueError(f"{key}: {xa.shape[0]} vs {xb.shape[0]} {'knots' if knots else 'intervals'}")
    d = np.abs(xa - xb)
    k, j = np.unravel_index(int(np.argmax(d)), d.shape)
    extra = f", {len(set(na) ^ set(nb))} names not in both" if set(na) != set(nb) else ""
    return float(d[k, j]), f"{common[j]} at {'knot' if knots else 'interval'} {k}{extra}"


def _same_problem(a: dict, b: dict) -> list[str]:
    """Differences in the transcription the two results claim to solve (empty if none): variant
    (and tree limit set), horizon, joint / actuator / constraint-row names, the start (knot 0) and the imposed bounds."""
    diff = []
    for key in ("variant", "tree_limits", "dt"):
        if a.get(key) != b.get(key):
            diff.append(f"{key}: {a.get(key)} vs {b.get(key)}")
    if len(a["q"]) != len(b["q"]):
        diff.append(f"knots: {len(a['q'])} vs {len(b['q'])}")
    for key in ("joint_names", "actuator_names", "constraint_names"):
        if sorted(a.get(key) or []) != sorted(b.get(key) or []):
            diff.append(f"{key} differ ({len(set(a.get(key) or []) ^ set(b.get(key) or []))} not in both)")
    if not diff:
        na, nb = a["joint_names"], b["joint_names"]
        d0 = max((abs(a["q"][0][i] - b["q"][0][nb.index(n)]) for i, n in enumerate(na)), default=0.0)
        if d0 > 1e-9:
            diff.append(f"start q_0 differs by {d0:.2e}")
    la, lb = a.get("limits") or {}, b.get("limits") or {}
    for kind in ("position", "velocity", "effort"):
        ka, kb = la.get(kind) or {}, lb.get(kind) or {}
        if set(ka) != set(kb):
            diff.append(f"{kind} bounds on different variables: {sorted(set(ka) ^ set(kb))[:5]}")
            continue
        for n, (lo, hi) in ka.items():
            lo2, hi2 = kb[n]
            inf = lambda x, s: s * np.inf if x is None else x  # noqa: E731
            pair_a, pair_b = (inf(lo, -1), inf(hi, 1)), (inf(lo2, -1), inf(hi2, 1))
            for x, y in zip(pair_a, pair_b):
                if not (x == y or abs(x - y) <= 1e-12 * max(abs(x), abs(y))):
                    diff.append(f"{kind} bound of {n}: {[lo, hi]} vs {[lo2, hi2]}")
                    break
    return diff


def compare(dir_a: str, dir_b: str) -> dict:
    """Differences between results A and B (see the module doc)."""
    a, sa, pa = _load(dir_a)
    b, sb, pb = _load(dir_b)
    oa, ob = float(a["objective"]), float(b["objective"])

    def solver(sdoc):  # solve_ipopt.py writes a name; sqp-solve writes its statistics table there
        s = sdoc.get("solver")
        return s if isinstance(s, str) or s is None else "sqp-solve"

    out = {"a": {"path": pa, "status": sa.get("status"), "iterations": sa.get("iterations"),
                 "wall_time_s": sa.get("wall_time_s"), "objective": oa, "solver": solver(sa)},
           "b": {"path": pb, "status": sb.get("status"), "iterations": sb.get("iterations"),
                 "wall_time_s": sb.get("wall_time_s"), "objective": ob, "solver": solver(sb)},
           "objective_abs": abs(oa - ob), "objective_rel": abs(oa - ob) / max(abs(oa), abs(ob), 1e-300)}
    out["same_problem"] = _same_problem(a, b)
    for key, names, knots in (("q", "joint_names", True), ("v", "joint_names", True), ("a", "joint_names", False),
                              ("u", "actuator_names", False), ("lambda", "constraint_names", False)):
        out[f"max_d{key}"] = _max_diff(a, b, key, names, knots)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir_a")
    ap.add_argument("dir_b")
    ap.add_argument("--problem", help="also evaluate both trajectories under this problem file")
    ap.add_argument("--model-dir")
    ap.add_argument("--rtol", type=float, default=1e-4)
    ap.add_argument("--json")
    ap.add_argument("--any-status", action="store_true",
                    help="do not require solved/acceptable (e.g. to compare initial guesses)")
    args = ap.parse_args(argv)
    try:
        res = compare(args.dir_a, args.dir_b)
    except (OSError, ValueError, KeyError, json.JSONDecodeError) as exc:
        print(f"compare: {exc}", file=sys.stderr)
        return 2
    for tag in ("a", "b"):
        r = res[tag]
        wt = f"{r['wall_time_s']:.2f} s" if isinstance(r["wall_time_s"], (int, float)) else "?"
        print(f"{tag.upper()}: {r['path']}\n   solver {r['solver']}, status {r['status']}, {r['iterations']} iterations, "
              f"{wt}, objective {r['objective']:.10g}")
    print(f"objective difference: {res['objective_abs']:.3e} absolute, {res['objective_rel']:.3e} relative")
    same = res["same_problem"]
    print("same transcription (variant, horizon, names, start, imposed bounds): "
          + ("yes" if not same else "NO: " + "; ".join(same[:6])))
    for key in ("q", "v", "a", "u", "lambda"):
        val, where = res[f"max_d{key}"]
        print(f"max |d{key}| = {val:.3e}  ({where})")
    if args.problem:
        from ocp_eval import evaluate_files

        reps = evaluate_files(args.problem, [res["a"]["path"], res["b"]["path"]], model_dir=args.model_dir)
        res["evaluation"] = [{"path": r["path"], "reported": r["reported_objective"], "recomputed": r["objective"],
                              "constraint_violation": r["constraint_violation"]} for r in reps]
        print(f"costs under {args.problem} (ocp_eval.py) vs as reported by each solver:")
        for tag, r in zip("AB", reps):
            cv = r["constraint_violation"]
            print(f"   {tag}: reported {r['reported_objective']:.10g}, recomputed {r['objective']:.10g}; "
                  f"dynamics {cv['dynamics_relative']:.1e} rel, integration {cv['integration']:.1e}, "
                  f"loop {cv['loop']:.1e} m, bounds {cv['bounds_relative']:.1e} rel")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(res, fh, indent=2)
    ok = (args.any_status or all(res[t]["status"] in OK_STATUS for t in "ab")) and res["objective_rel"] <= args.rtol and not same
    print(f"verdict: {'AGREE' if ok else 'DIFFER'} (rtol {args.rtol:g})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
