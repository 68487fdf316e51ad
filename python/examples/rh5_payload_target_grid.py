#!/usr/bin/env python3
"""A payload x target grid of the RH5 lift (problems/rh5_lift_15kg.toml), solved in parallel,
written as one table.

Every grid point is the problem file with the payload on each hand set to MASS kg and both hand
targets raised by DZ m. Neighbours (consecutive masses at one height) warm-start each other
(hybrid_trajopt.batch.solve_many). The table (CSV, and Markdown on stdout) has one row per grid
point: status, iterations, objective, the most loaded actuator (max |u| / limit), the target
error and the solve time.

Usage (from the repository root):
    python python/examples/rh5_payload_target_grid.py [--backend process|thread|ray]
        [--masses 5,7.5,10] [--dz -0.05,0,0.05] [--intervals N] [--workers K] [--out grid.csv]
With --backend ray it runs on the cluster that ray.init() connects to (RAY_ADDRESS, else a local
one).
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import hybrid_trajopt as ht
from hybrid_trajopt.batch import solve_many

ROOT = Path(__file__).resolve().parents[2]
HANDS = ("GLBase_Link", "GRBase_Link")


def floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x.strip()]


def grid(base: ht.Problem, masses: list[float], dzs: list[float]) -> list[tuple[float, float, ht.Problem]]:
    """(mass per hand, dz, problem) for every grid point; masses vary fastest (neighbours)."""
    points = []
    for dz in dzs:
        p = base
        for hand in HANDS:
            x, y, z = base.targets[hand]
            p = p.with_target(hand, [x, y, z + dz])
        for m in masses:
            q = p
            for hand in HANDS:
                q = q.with_payload(hand, m)
            points.append((m, dz, q))
    return points


def row(mass: float, dz: float, r: ht.Result) -> dict:
    s = r.summary
    loaded = max((a for a in s["actuators"] if a["effort_ratio"] is not None), key=lambda a: a["effort_ratio"])
    return {
        "mass_per_hand_kg": mass,
        "target_dz_m": dz,
        "status": r.status,
        "iterations": r.iterations,
        "objective": f"{r.objective:.6f}",
        "max_effort_ratio": f"{loaded['effort_ratio']:.3f}",
        "most_loaded_actuator": loaded["name"],
        "max_target_error_mm": f"{1000 * max(s['tracking_error'].values()):.3f}",
        "solve_time_s": f"{r.wall_time:.2f}",
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--backend", default="process", choices=["process", "thread", "ray"])
    ap.add_argument("--masses", type=floats, default=[5.0, 7.5, 10.0], help="kg per hand")
    ap.add_argument("--dz", type=floats, default=[-0.05, 0.0, 0.05], help="target height offsets (m)")
    ap.add_argument("--intervals", type=int, default=None, help="N instead of the file's")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--model-dir", default=None, help="RH5v2 directory (default ../shared/models/rh5v2)")
    ap.add_argument("--out", type=Path, default=Path("out/rh5_payload_target_grid.csv"))
    args = ap.parse_args(argv)

    base = ht.Problem.from_file(ROOT / "problems" / "rh5_lift_15kg.toml", model_dir=args.model_dir)
    if args.intervals:
        base = base.with_intervals(args.intervals)
    points = grid(base, args.masses, args.dz)
    start = time.perf_counter()
    results = solve_many([p for _, _, p in points], backend=args.backend, workers=args.workers)
    wall = time.perf_counter() - start
    rows = [row(m, dz, r) for (m, dz, _), r in zip(points, results)]

    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print("| " + " | ".join(rows[0]) + " |")
    print("|" + "---|" * len(rows[0]))
    for r in rows:
        print("| " + " | ".join(str(v) for v in r.values()) + " |")
    print(f"\n{len(rows)} solves on backend {args.backend!r} in {wall:.1f} s; wrote {args.out}", file=sys.stderr)
    return 0 if all(r.success for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
