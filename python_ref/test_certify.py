#!/usr/bin/env python3
"""Test of python_ref/certify.py: the entry point here is `main`.

Takes a solution of problems/hybrid_arm_lift.toml: the one in --solution DIR (e.g. an `sqp-solve
solve` result; CI passes sqp-solve's), else it solves the problem with python_ref/solve_ipopt.py into
a temporary directory. Checks that certify.py passes on it (with --problem), then corrupts copies of
the trajectory and checks that certify.py exits 1 and names the failing check:
  - one q entry (elbow, knot 25) moved by 1e-3 rad        -> "integration position" (and loop)
  - one u entry pushed 1 % beyond its effort limit          -> "limit: effort"
  - lambda scaled by 1.01 at every interval                 -> "dynamics residual"
  - an effort limit widened in trajectory["limits"]         -> "imposed limits = limits file"
  - a NaN in v                                              -> "finite values"
Run from the repository root: python python_ref/test_certify.py [--solution DIR] [--keep DIR].
Exits 1 on failure.
"""

from __future__ import annotations

import argparse
import copy
import json
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PROBLEM = ROOT / "problems" / "hybrid_arm_lift.toml"


def run_certify(traj: Path, out: Path, problem: Path | None = PROBLEM) -> tuple[int, list[str], str]:
    out.unlink(missing_ok=True)
    cmd = [sys.executable, str(HERE / "certify.py"), str(traj), "--json", str(out)]
    if problem:
        cmd += ["--problem", str(problem)]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    failed = json.loads(out.read_text())["failed"] if out.exists() else []
    return p.returncode, failed, p.stdout + p.stderr


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solution", help="result directory of hybrid_arm_lift to certify and corrupt "
                                           "(default: solve it with solve_ipopt.py)")
    ap.add_argument("--keep", help="work in this directory (and reuse its ipopt/trajectory.json if present)")
    args = ap.parse_args(argv)
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="test_certify_"))
    work.mkdir(parents=True, exist_ok=True)
    base = Path(args.solution) if args.solution else work / "ipopt"
    if args.solution and not (base / "trajectory.json").exists():
        print(f"FAIL: no trajectory.json in {base}")
        return 1
    if not (base / "trajectory.json").exists():
        p = subprocess.run([sys.executable, str(HERE / "solve_ipopt.py"), str(PROBLEM), "--out", str(base),
                            "--print-level", "0"], capture_output=True, text=True, cwd=ROOT)
        print(p.stdout.strip())
        if p.returncode != 0:
            print(p.stderr)
            print("FAIL: solve_ipopt.py did not solve hybrid_arm_lift")
            return 1
    doc = json.loads((base / "trajectory.json").read_text())
    results = []

    rc, failed, text = run_certify(base / "trajectory.json", work / "verdicts_clean.json")
    results.append((f"clean solution ({base}) passes", rc == 0 and not failed, f"rc {rc}, failed {failed}"))
    if rc != 0:
        print(text)

    names, acts = doc["joint_names"], doc["actuator_names"]
    j_elbow = names.index("elbow")
    a_sp = acts.index("shoulder_pitch")
    lim = doc["limits"]["effort"]["shoulder_pitch"][1]

    def q_shift(d):
        d["q"][25][j_elbow] += 1e-3

    def u_over(d):
        d["u"][10][a_sp] = 1.01 * lim

    def lam_scale(d):
        d["lambda"] = [[1.01 * x for x in row] for row in d["lambda"]]

    def widen(d):
        d["limits"]["effort"]["shoulder_pitch"] = [-2 * lim, 2 * lim]

    def nan_v(d):
        d["v"][3][0] = float("nan")

    cases = [("q entry + 1e-3", q_shift, "integration position"),
             ("u 1 % beyond its limit", u_over, "limit: effort (rel.)"),
             ("lambda x 1.01", lam_scale, "dynamics residual (rel. max|tau|)"),
             ("effort limit widened", widen, "imposed limits = limits file (rel.)"),
             ("NaN in v", nan_v, "finite values")]
    for label, corrupt, expected in cases:
        d = copy.deepcopy(doc)
        corrupt(d)
        case_dir = work / label.replace(" ", "_").replace("%", "pc").replace("+", "p")
        case_dir.mkdir(exist_ok=True)
        (case_dir / "trajectory.json").write_text(json.dumps(d))
        rc, failed, text = run_certify(case_dir / "trajectory.json", case_dir / "verdicts.json")
        ok = rc == 1 and expected in failed
        results.append((f"{label}: fails naming '{expected}'", ok, f"rc {rc}, failed {failed}"))
        if not ok:
            print(text)
    n_bad = sum(not ok for _, ok, _ in results)
    for label, ok, detail in results:
        print(f"{'PASS' if ok else 'FAIL'}  {label}  ({detail})")
    print(f"{len(results) - n_bad} passed, {n_bad} failed")
    return 1 if n_bad else 0


if __name__ == "__main__":
    sys.exit(main())
