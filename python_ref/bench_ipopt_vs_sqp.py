#!/usr/bin/env python3
"""Time IPOPT (python_ref/solve_ipopt.py) against `sqp-solve solve` on the same problem, in one run.

The entry point here is `main`. Runs, one after the other (never concurrently, so they do not
share the cores), `sqp-solve solve PROBLEM --out DIR/sqp` and `solve_ipopt.py PROBLEM --out
DIR/ipopt` with the same variant options, `--repeat` times each, and prints per solver the status,
iterations, the solve time each reports in summary.json (`wall_time_s`) and the wall time of the
whole process (model loading and NLP building included), the minimum over the repeats, and the
ratios IPOPT / sqp-solve. Then it runs compare.py on the two results. Each solver's output goes to
DIR/sqp.log and DIR/ipopt.log while it runs (IPOPT's iteration log with
`--ipopt-arg=--print-level=5`).

Usage (from the repository root):
  python python_ref/bench_ipopt_vs_sqp.py problems/hybrid_arm_lift.toml [--sqp-solve target/release/sqp-solve]
        [--variant full|tree] [--tree-limits lower|middle|upper] [--repeat 3] [--out DIR] [--ipopt-arg ARG ...]
If the sqp-solve binary is missing, that part is skipped with a message (IPOPT is still timed).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def run(cmd: list[str], out: Path) -> dict:
    """Runs `cmd` (its output streamed to OUT.log, so a long run can be watched) and reads
    OUT/summary.json."""
    out.parent.mkdir(parents=True, exist_ok=True)
    log = out.parent / f"{out.name}.log"
    t0 = time.perf_counter()
    with open(log, "w") as f:
        p = subprocess.run(cmd, stdout=f, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    stdout = log.read_text()
    summ = {}
    if (out / "summary.json").exists():
        summ = json.loads((out / "summary.json").read_text())
    return {"cmd": " ".join(cmd), "rc": p.returncode, "process_s": wall, "solve_s": summ.get("wall_time_s"),
            "iterations": summ.get("iterations"), "status": summ.get("status"),
            "objective": summ.get("objective"), "stderr": p.stderr[-2000:], "stdout": stdout[-3000:]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problem")
    ap.add_argument("--sqp-solve", default=str(ROOT / "target" / "release" / "sqp-solve"))
    ap.add_argument("--variant", choices=["full", "tree"])
    ap.add_argument("--tree-limits", choices=["lower", "middle", "upper"])
    ap.add_argument("--model-dir")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--out", help="output directory (default: a temporary one)")
    ap.add_argument("--ipopt-arg", action="append", default=[], help="extra argument for solve_ipopt.py")
    args = ap.parse_args(argv)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="bench_ipopt_sqp_"))
    common = []
    if args.variant:
        common += ["--variant", args.variant]
    if args.tree_limits:
        common += ["--tree-limits", args.tree_limits]
    if args.model_dir:
        common += ["--model-dir", args.model_dir]
    sqp = Path(args.sqp_solve)
    runs: dict[str, list[dict]] = {"sqp-solve": [], "ipopt": []}
    for _ in range(args.repeat):
        if sqp.is_file():
            runs["sqp-solve"].append(run([str(sqp), "solve", args.problem, "--out", str(out / "sqp")] + common,
                                         out / "sqp"))
        runs["ipopt"].append(run([sys.executable, str(HERE / "solve_ipopt.py"), args.problem, "--out",
                                  str(out / "ipopt"), "--print-level", "0"] + common + args.ipopt_arg, out / "ipopt"))
    if not sqp.is_file():
        print(f"sqp-solve binary {sqp} not found: skipping it (build it with `cargo build --release`); "
              f"no ratio can be computed")
    print(f"problem {args.problem} {' '.join(common)}; {args.repeat} run(s) each, sequential; results in {out}")
    best = {}
    print(f"{'solver':10s} {'status':16s} {'iter':>6s} {'solve s':>9s} {'process s':>10s} {'objective':>16s}")
    for name, rs in runs.items():
        for r in rs:
            if r["rc"] not in (0, 1):
                print(f"{name}: exit code {r['rc']}: {r['stderr'].strip()[-500:]}")
        if not rs:
            continue
        b = min(rs, key=lambda r: r["process_s"])
        solve = min((r["solve_s"] for r in rs if isinstance(r["solve_s"], (int, float))), default=None)
        best[name] = (b, solve)
        solve_txt = f"{solve:.3f}" if solve is not None else "?"
        obj = b["objective"]
        obj_txt = f"{obj:.10g}" if isinstance(obj, (int, float)) else "?"
        proc = min(r["process_s"] for r in rs)
        print(f"{name:10s} {str(b['status']):16s} {str(b['iterations']):>6s} {solve_txt:>9s} {proc:10.3f} {obj_txt:>16s}")
    if "sqp-solve" in best and "ipopt" in best:
        (bs, ss), (bi, si) = best["sqp-solve"], best["ipopt"]
        if ss and si:
            print(f"ratio IPOPT / sqp-solve: solve time {si / ss:.2f}x", end="")
        print(f", process time {bi['process_s'] / bs['process_s']:.2f}x")
        if (out / "sqp" / "trajectory.json").exists() and (out / "ipopt" / "trajectory.json").exists():
            p = subprocess.run([sys.executable, str(HERE / "compare.py"), str(out / "sqp"), str(out / "ipopt")],
                               capture_output=True, text=True, cwd=ROOT)
            print(p.stdout.strip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
