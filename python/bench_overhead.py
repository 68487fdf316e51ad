#!/usr/bin/env python3
"""Overhead of the Python API against the Rust API on one problem, side by side in one process.

Each round runs, in alternating order, the Python path
    hybrid_trajopt.Problem.from_file(P) -> hybrid_trajopt.solve -> Result.q, .u, .lam (numpy)
timed with time.perf_counter, and the Rust path `hybrid_trajopt._core._rust_api_solve_seconds(P)`
(ProblemFile::from_file, LiftProblem::from_file, ocp::solve_problem with default options, all in
Rust, timed in Rust). Prints every round, the fastest and the median of each side and their
ratios (Python / Rust); the objectives must agree exactly.

Usage (from the repository root):
    python python/bench_overhead.py [problems/rh5_lift_15kg.toml] [--rounds 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import hybrid_trajopt as ht
from hybrid_trajopt import _core


def python_path(path: str) -> tuple[float, float]:
    start = time.perf_counter()
    r = ht.solve(ht.Problem.from_file(path))
    _ = (r.q, r.u, r.lam, r.summary)
    return time.perf_counter() - start, r.objective


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("problem", nargs="?", default="problems/rh5_lift_15kg.toml")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    py, rs = [], []
    python_path(args.problem)  # warm-up: page cache, rayon pool, allocator
    for k in range(args.rounds):
        order = [("python", python_path), ("rust", _core._rust_api_solve_seconds)]
        for name, f in order if k % 2 == 0 else order[::-1]:
            t, obj = f(args.problem)
            (py if name == "python" else rs).append((t, obj))
        print(f"round {k + 1}: python {py[-1][0]:.3f} s, rust {rs[-1][0]:.3f} s, ratio {py[-1][0] / rs[-1][0]:.3f}")
    objectives = {o for _, o in py + rs}
    if len(objectives) != 1:
        print(f"objectives differ: {sorted(objectives)}")
        return 1
    tp, tr = [t for t, _ in py], [t for t, _ in rs]
    print(f"fastest: python {min(tp):.3f} s, rust {min(tr):.3f} s, ratio {min(tp) / min(tr):.3f}")
    print(f"median:  python {statistics.median(tp):.3f} s, rust {statistics.median(tr):.3f} s, "
          f"ratio {statistics.median(tp) / statistics.median(tr):.3f}")
    print(f"per-round ratios: median {statistics.median(a / b for a, b in zip(tp, tr)):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
