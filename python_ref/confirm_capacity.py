#!/usr/bin/env python3
"""Confirm the capacity boundaries of a `sqp-solve capacity` run by direct `sqp-solve solve` runs.

The entry point here is `main`. For every variant of CAPACITY_DIR/capacity.json (or those given
with --variants) whose bracket is resolved, with C = capacity_kg and U = upper_kg:

  just below: `sqp-solve solve PROBLEM --payload-mass C [--variant tree --tree-limits SET]
              --warm-start CAPACITY_DIR/<variant>/trajectory.json`
              must end `solved`, every tracked frame within the study's target tolerance, a tree
              plan executable once mapped into actuator space (sqp-solve's own mapping, printed
              by `solve`), and the plan must pass python_ref/certify.py (Pinocchio: dynamics, loop
              closures, integration, every imposed limit, start, objective; tracking within the
              target tolerance);
  just above: the same solve at U (also when the study left U unknown), warm-started from the plan just below
              (for an interior-point plan of the study: from it and its multipliers.json, with
              `--solver ipm --warm-multipliers`, as the study's solves start); must end `solved` (or
              `locally_infeasible`) and not be liftable, for a reason printed here: a frame beyond
              the target tolerance, or a tree plan that the actuators cannot execute.

Prints one line per check and exits 1 if any boundary is not confirmed.

Each solve may take up to --max-iter iterations (default 200) and, as in the study, stops early only
when `solved` (--acceptable-iter above --max-iter).

Usage: python python_ref/confirm_capacity.py CAPACITY_DIR --problem problems/rh5_lift_15kg.toml
       [--sqp target/release/sqp-solve] [--variants full,tree-upper] [--model-dir DIR] [--max-iter 200]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def solve(args, variant: str, mass: float, warm: Path, out: Path,
          multipliers: Path | None = None) -> tuple[dict, str]:
    """Runs `sqp-solve solve` at `mass` from the plan `warm`: (summary.json, stderr). With
    `multipliers` (the study's multipliers.json beside that plan), the interior point starts from
    them as the study's solves do (barrier 1e-4, bound push 1e-6)."""
    # As in the study, only `solved` ends a solve early (no stop at the acceptable tolerances).
    cmd = [args.sqp, "solve", args.problem, "--payload-mass", repr(mass), "--warm-start", str(warm),
           "--out", str(out), "--quiet", "--max-iter", str(args.max_iter), "--acceptable-iter",
           str(args.max_iter + 1)]
    if multipliers is not None:
        cmd += ["--solver", "ipm", "--warm-multipliers", str(multipliers),
                "--ipm", "mu_init=1e-4", "--ipm", "bound_push=1e-6", "--ipm", "bound_frac=1e-6",
                "--ipm", f"acceptable_iter={args.max_iter + 1}"]
    if variant != "full":
        cmd += ["--variant", "tree", "--tree-limits", variant.removeprefix("tree-")]
    if args.model_dir:
        cmd += ["--model-dir", args.model_dir]
    print("$ " + " ".join(cmd), flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode not in (0, 2):
        raise SystemExit(f"sqp-solve failed ({r.returncode}):\n{r.stderr}")
    with open(out / "summary.json", encoding="utf-8") as fh:
        return json.load(fh), r.stderr


def mapped_executable(stderr: str) -> tuple[bool, str]:
    """The tree plan's actuator-space verdict printed by `sqp-solve solve`."""
    line = next((l for l in stderr.splitlines() if "mapped into actuator space" in l), None)
    if line is None:
        raise SystemExit(f"no actuator-space line in the output of a tree solve:\n{stderr}")
    return line.rstrip().endswith(": executable"), line.strip()


def reasons(summary: dict, stderr: str, variant: str, tol: float) -> list[str]:
    """Why the plan is not liftable (empty: liftable)."""
    if summary["status"] == "locally_infeasible":
        return ["locally infeasible"]
    out = [f"{f} ends {e * 1e3:.2f} mm from its target (tolerance {tol * 1e3:.1f} mm)"
           for f, e in summary["tracking_error"].items() if not e <= tol]
    if variant != "full":
        ok, line = mapped_executable(stderr)
        if not ok:
            out.append(line.removeprefix("mapped into actuator space: "))
    return out


def confirm(args, report: dict, v: dict, work: Path) -> bool:
    name = v["variant"]
    tol = report["target_tolerance_m"]
    c, u = v["capacity_kg"], v["upper_kg"]
    if c is None or u is None:
        print(f"{name}: no bracket ({v['resolution']}); nothing to confirm")
        return False
    if v["resolution"] != "resolved":
        # The study's upper end is unknown (the solver did not converge there): the point below is
        # still checked, and the point above is tried again with this script's iteration limit.
        print(f"{name}: bracket [{c}, {u}] kg not resolved ({v['resolution']}): checking both ends")
    ok = True
    below = work / f"{name}-below"
    plan = Path(args.dir) / name / "trajectory.json"
    # The study's interior-point plans start the direct solves with their multipliers, as in the
    # study (from a plan alone the interior point's first barrier leaves it: README, capacity).
    mult = Path(args.dir) / name / "multipliers.json"
    ipm = any(r["mass_kg"] == c and r["status"] == "solved" and r["solver"] == "ipm"
              for r in v["solves"])
    mult = mult if ipm and mult.is_file() else None
    s, err = solve(args, name, c, plan, below, mult)
    why = reasons(s, err, name, tol)
    good = s["status"] == "solved" and not why
    print(f"{name} just below, {c} kg: {s['status']} in {s['iterations']} iterations, "
          f"target {max(s['tracking_error'].values()) * 1e3:.2f} mm: "
          + ("liftable" if good else "NOT liftable: " + "; ".join(why or [s["status"]])))
    ok &= good
    cert = [sys.executable, str(HERE / "certify.py"), str(below), "--problem", args.problem,
            "--tol-tracking", repr(tol)]
    if name != "full":
        cert += ["--tree-limits", name.removeprefix("tree-")]
    if args.model_dir:
        cert += ["--model-dir", args.model_dir]
    r = subprocess.run(cert, capture_output=True, text=True)
    verdict = next((l for l in r.stdout.splitlines() if l.startswith("verdict")), r.stdout[-400:])
    print(f"{name} just below, {c} kg: certify.py {verdict}")
    if r.returncode != 0:
        print(r.stdout + r.stderr)
    ok &= r.returncode == 0
    # Above: from the plan just below (the study's own plan and multipliers for the interior point).
    s, err = solve(args, name, u, plan if mult else below / "trajectory.json", work / f"{name}-above",
                   mult)
    why = reasons(s, err, name, tol)
    converged = s["status"] in ("solved", "locally_infeasible")
    print(f"{name} just above, {u} kg: {s['status']} in {s['iterations']} iterations: "
          + ("not liftable: " + "; ".join(why) if converged and why else
             "NOT CONFIRMED: " + ("liftable" if converged else "the solve did not converge")))
    return ok and converged and bool(why)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", help="output directory of `sqp-solve capacity`")
    ap.add_argument("--problem", required=True, help="the problem file of the capacity run")
    ap.add_argument("--sqp", default="target/release/sqp-solve", help="the sqp-solve binary")
    ap.add_argument("--variants", help="comma-separated variants to confirm (default: all in capacity.json)")
    ap.add_argument("--model-dir", help="value of ${RH5V2_DIR}")
    ap.add_argument("--max-iter", type=int, default=200, help="SQP iteration limit of each solve (default 200)")
    args = ap.parse_args()
    with open(Path(args.dir) / "capacity.json", encoding="utf-8") as fh:
        report = json.load(fh)
    wanted = args.variants.split(",") if args.variants else [v["variant"] for v in report["variants"]]
    work = Path(args.dir) / "confirm"
    ok = True
    for name in wanted:
        v = next((v for v in report["variants"] if v["variant"] == name), None)
        if v is None:
            raise SystemExit(f"{args.dir}/capacity.json has no variant `{name}`")
        ok &= confirm(args, report, v, work)
    print("capacity boundaries: " + ("CONFIRMED" if ok else "NOT CONFIRMED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
