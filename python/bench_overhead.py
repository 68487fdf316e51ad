#!/usr/bin/env python3
"""Overhead of the Python API against the Rust API on one problem, side by side in one process.

Each round runs, in alternating order, the Python path
    hybrid_trajopt.Problem.from_file(P) -> hybrid_trajopt.solve -> Result.q, .u, .lam, .summary
and the Rust path `hybrid_trajopt._core._rust_api_solve_seconds(P)` (ProblemFile::from_file,
LiftProblem::from_file, ocp::solve_problem with default options, all in Rust). Both are timed the
same way from here: wall time (time.perf_counter) and the process's CPU time (time.process_time,
all threads; less sensitive to other load on the machine). Prints every round, the fastest and the
median of each side and their ratios (Python / Rust); the objectives must agree exactly.

Usage (from the repository root):
    python python/bench_overhead.py [problems/rh5_lift_15kg.toml] [--rounds 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import hybrid_trajopt as ht
from hybrid_trajopt import _core


def python_path(path: str) -> float:
    r = ht.solve(ht.Problem.from_file(path))
    _ = (r.q, r.u, r.lam, r.summary)
    return r.objective


def rust_path(path: str) -> float:
    return _core._rust_api_solve_seconds(path)[1]


def timed(f, path: str) -> tuple[float, float, float]:
    """(wall s, CPU s, objective) of f(path)."""
    w, c = time.perf_counter(), time.process_time()
    obj = f(path)
    return time.perf_counter() - w, time.process_time() - c, obj


def report(what: str, tp: list[float], tr: list[float]) -> None:
    print(f"{what}: fastest python {min(tp):.3f} s, rust {min(tr):.3f} s, ratio {min(tp) / min(tr):.3f}; "
          f"median python {statistics.median(tp):.3f} s, rust {statistics.median(tr):.3f} s, "
          f"ratio {statistics.median(tp) / statistics.median(tr):.3f}; "
          f"median of per-round ratios {statistics.median(a / b for a, b in zip(tp, tr)):.3f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("problem", nargs="?", default="problems/rh5_lift_15kg.toml")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    py, rs = [], []
    python_path(args.problem)  # warm-up: page cache, rayon pool, allocator
    for k in range(args.rounds):
        order = [(py, python_path), (rs, rust_path)]
        for out, f in order if k % 2 == 0 else order[::-1]:
            out.append(timed(f, args.problem))
        print(f"round {k + 1}: wall python {py[-1][0]:.3f} s, rust {rs[-1][0]:.3f} s; "
              f"CPU python {py[-1][1]:.3f} s, rust {rs[-1][1]:.3f} s")
    objectives = {o for _, _, o in py + rs}
    if len(objectives) != 1:
        print(f"objectives differ: {sorted(objectives)}")
        return 1
    report("wall", [t for t, _, _ in py], [t for t, _, _ in rs])
    report("CPU ", [c for _, c, _ in py], [c for _, c, _ in rs])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
