#!/usr/bin/env python3
"""Confirm the capacity boundaries of a `sqp-solve capacity` run by direct `sqp-solve solve` runs.

The entry point here is `main`. For every variant of CAPACITY_DIR/capacity.json (or those given
with --variants) whose bracket is resolved, with C = capacity_kg and U = upper_kg:

  just below: `sqp-solve solve PROBLEM --payload-mass C [--variant tree --tree-limits SET]
              --warm-start CAPACITY_DIR/<variant>/trajectory.json`
              must end `solved`, every tracked frame within the study's target tolerance, the plan
              executable by the actuators (a tree plan once mapped into actuator space: sqp-solve's
              own mapping, printed by `solve`; a full-model plan, when the study's judge is
              `executable`, its default: every actuator of the problem's limits file within its
              force, speed and stroke limits, imposed by the problem or not, checked here from the
              plan's joint values, speeds and efforts and the limits file alone), and the plan must
              pass python_ref/certify.py (Pinocchio: dynamics, loop closures, integration, every
              imposed limit, start, objective; tracking within the target tolerance);
  just above: the same solve at U (also when the study left U unknown), warm-started from the plan just below
              (for an interior-point plan of the study: from it and its multipliers.json, with
              `--solver ipm --warm-multipliers`, as the study's solves start); must end `solved` (or
              `locally_infeasible`) and not be liftable, for a reason printed here: a frame beyond
              the target tolerance, or a plan that the actuators cannot execute (which actuator,
              which limit, by how much).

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


# The tolerances of sqp-solve's executability check (src/ocp/compare.rs: 1e-6 relative on forces and
# speeds, STROKE_TOLERANCE on strokes).
RATIO_TOL, STROKE_TOL = 1e-6, 1e-7


def full_plan_excess(args, out: Path) -> list[str]:
    """The actuator limits a full-model plan (out/trajectory.json) exceeds, from its joint values,
    speeds and efforts and the problem's limits file alone: every linear actuator's force, speed and
    stroke, every serial motor's effort and speed, whether the problem imposes them or not."""
    sys.path.insert(0, str(HERE))
    from ocp.problem import read_problem  # the TOML reader only

    p = read_problem(args.problem, args.model_dir, "full", None)
    with open(out / "trajectory.json", encoding="utf-8") as fh:
        doc = json.load(fh)
    names, acts = doc["joint_names"], doc["actuator_names"]
    col = lambda key, i: [row[i] for row in doc[key]]
    found = []
    groups = [(g, g.force, g.speed, (g.stroke, g.offset)) for g in p.limits.linear] + \
             [(g, g.effort, g.speed, None) for g in p.limits.motor]
    for g, force, speed, stroke in groups:
        for n in g.joints:
            u = max(abs(x) for x in col("u", acts.index(n))) / force
            if u > 1 + RATIO_TOL:
                found.append(f"{n} force {u:.5f}x its limit {force:g}")
            if speed is not None:
                v = max(abs(x) for x in col("v", names.index(n))) / speed
                if v > 1 + RATIO_TOL:
                    found.append(f"{n} speed {v:.5f}x its limit {speed:g}")
            if stroke is not None:
                (lo, hi), off = stroke
                lengths = [x + off for x in col("q", names.index(n))]
                e = max(max(lo - x, x - hi) for x in lengths)
                if e > STROKE_TOL:
                    found.append(f"{n} leaves its stroke by {e * 1e3:.3f} mm")
    return found


def reasons(args, summary: dict, stderr: str, variant: str, tol: float, judge: str, out: Path) -> list[str]:
    """Why the plan in `out` is not liftable (empty: liftable), judged as the study did (`judge`)."""
    if summary["status"] == "locally_infeasible":
        return ["locally infeasible"]
    found = [f"{f} ends {e * 1e3:.2f} mm from its target (tolerance {tol * 1e3:.1f} mm)"
             for f, e in summary["tracking_error"].items() if not e <= tol]
    if variant != "full":
        ok, line = mapped_executable(stderr)
        if not ok:
            found.append(line.removeprefix("mapped into actuator space: "))
    elif judge == "executable":
        found += full_plan_excess(args, out)
    return found


def confirm(args, report: dict, v: dict, work: Path) -> bool:
    name = v["variant"]
    tol = report["target_tolerance_m"]
    # capacity.json before the `judge` option judged the full model on its imposed limits only.
    judge = report.get("judge", "imposed")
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
    why = reasons(args, s, err, name, tol, judge, below)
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
    above = work / f"{name}-above"
    s, err = solve(args, name, u, plan if mult else below / "trajectory.json", above, mult)
    why = reasons(args, s, err, name, tol, judge, above)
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
