"""Check a Rerun recording written by `sqp-solve solve --rerun` (or `view`) against its result,
independently of the Rust code: the recording is decoded by the pinned Rerun SDK
(python_ref/requirements-viz.txt), the forward kinematics are Pinocchio's, and the names come
from the URDF, the loop file and the problem file.

Checks, for the plan of DIR (entity prefix: its variant, `full` or `tree-<set>`):
- entity paths: every URDF link (`P/robot/links/LINK`), every loop closure of the loop file
  (`P/robot/loops/LOOP`), every payload (`P/robot/payloads/I`), every tracked frame of the problem
  file (`P/robot/targets/FRAME`, `P/robot/tracking/FRAME`, `P/series/tracking_error/FRAME`), and
  for every actuator of trajectory.json the series `effort`, `speed` and `stroke` or `angle`
  (`P/series/GROUP/ACTUATOR/...`), and `P/series/loop_residual`;
- time steps: every link has N + 1 rows, at the knot times t_k of trajectory.json (1 ns), and
  every effort series N rows (one per interval);
- positions: at the last knot, every link's `position_m` (f64) equals Pinocchio's forward
  kinematics of q_N within 1e-9 m, and its Transform3D translation (f32, what the viewer shows)
  within 1e-6 m.
A tree plan (`view` of a `solve --variant tree` result) is recorded on the full model: its actuator
series are the full model's actuators (the limits file's [[linear]] and [[motor]] tables), and its
positions are checked on the links its tree model moves (the links inside the loops are placed by
assembling the plan on the full model).

With --compare DIR (the output of `sqp-solve compare --rerun`): the four plans side by side (each
at its own static offset, at least 1 m apart), each with every link of the URDF and the same
number of knots; with --plan SOLVE_DIR (repeatable, the output of a separate `solve` of one
variant), that variant's links at the last knot against Pinocchio's FK of the solve.

Usage: python python_ref/check_recording.py DIR [--problem P.toml] [--tol 1e-9]
       python python_ref/check_recording.py --compare DIR --urdf RH5v2.urdf --knots 121 \
           [--plan SOLVE_DIR ...]
Prints one line per check; exits 1 if any fails.
"""

from __future__ import annotations

import argparse
import json
import sys
import tomllib
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import numpy as np
import pinocchio as pin
from rerun.experimental import RrdReader

from certify import PinModel, read_loops


def path_parts(escaped: str) -> tuple[str, ...]:
    """The parts of a Rerun entity path as written, unescaped: parts are split at unescaped '/',
    and a backslash escapes the next character (`\\/` in `Connector_Body\\/Torso_Link`, a URDF
    link name with a slash), or a code point as `\\u{HEX}`."""
    parts, cur, i = [], [], 0
    s = escaped.lstrip("/")
    while i < len(s):
        ch = s[i]
        if ch == "\\" and i + 1 < len(s):
            if s[i + 1] == "u" and s[i + 2:i + 3] == "{" and "}" in s[i + 3:]:
                end = s.index("}", i + 3)
                cur.append(chr(int(s[i + 3:end], 16)))
                i = end + 1
                continue
            cur.append(s[i + 1])
            i += 2
            continue
        if ch == "/":
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
        i += 1
    parts.append("".join(cur))
    return tuple(parts)


def read_recording(path: Path) -> dict[str, list]:
    """Entity path -> list of (is_static, pyarrow record batch) of its chunks. The key is the
    path's unescaped parts joined by '/', as built from the names (`full/robot/links/LINK`)."""
    chunks: dict[str, list] = defaultdict(list)
    for c in RrdReader(str(path)).stream():
        chunks["/".join(path_parts(c.entity_path))].append((c.is_static, c.to_record_batch()))
    return chunks


def column(batches: list, suffix: str) -> list:
    """Rows of the first column whose name ends with `suffix`, over the temporal chunks,
    ordered by time, with their times (ns): [(time_ns, value), ...]."""
    rows = []
    for static, b in batches:
        if static:
            continue
        names = b.schema.names
        col = next((n for n in names if n.endswith(suffix)), None)
        if col is None or "time" not in names:
            continue
        times = b.column("time").cast("int64").to_pylist()
        for t, v in zip(times, b.column(col).to_pylist()):
            if v is not None:
                rows.append((t, v))
    rows.sort(key=lambda r: r[0])
    return rows


def urdf_links(urdf: str) -> list[str]:
    return [link.get("name") for link in ET.parse(urdf).getroot().findall("link")]


def links_moved_by(urdf: str, joints: set[str]) -> list[str]:
    """The links whose chain to the root has only fixed joints and joints in `joints`: the links
    that a tree plan (whose model locks the loops' joints) places as the full model does. The
    others (inside the loops) are placed in the recording by assembling the plan on the full model,
    checked through the loop residual instead."""
    root = ET.parse(urdf).getroot()
    parent = {j.find("child").get("link"): (j.get("name"), j.get("type"), j.find("parent").get("link"))
              for j in root.findall("joint")}
    out = []
    for link in urdf_links(urdf):
        l, ok = link, True
        while l in parent:
            name, kind, l = parent[l]
            if kind != "fixed" and name not in joints:
                ok = False
                break
        if ok:
            out.append(link)
    return out


class Report:
    def __init__(self):
        self.failed = 0

    def check(self, name: str, ok: bool, detail: str = ""):
        print(f"{'ok  ' if ok else 'FAIL'} {name}{': ' + detail if detail else ''}")
        self.failed += not ok


def check_last_knot(r: Report, rec: dict, prefix: str, doc: dict, links: list[str], tol: float) -> float:
    """At the last knot, every link's `position_m` (f64) of plan `prefix` against Pinocchio's
    forward kinematics of the plan's q_N (trajectory.json `doc`) within `tol`, and its Transform3D
    translation (f32) within 1e-6 m; for a tree plan, the links its model moves (links_moved_by).
    Returns the largest f64 error (m)."""
    if doc["variant"] != "full":
        links = links_moved_by(doc["model"]["urdf"], set(doc["joint_names"]))
    pm = PinModel(doc["model"], doc["joint_names"])
    pin.framesForwardKinematics(pm.model, pm.data, pm.q(np.asarray(doc["q"][-1], dtype=float)))
    worst64, worst32, where, compared = 0.0, 0.0, "", 0
    for l in links:
        batches = rec.get(f"{prefix}/robot/links/{l}", [])
        p64 = column(batches, "position_m")
        p32 = column(batches, "Transform3D:translation")
        if not p64 or not p32:
            continue
        compared += 1
        x = pm.data.oMf[pm.model.getFrameId(l, pin.BODY)].translation
        e64 = float(np.max(np.abs(np.asarray(p64[-1][1], dtype=float) - x)))
        e32 = float(np.max(np.abs(np.asarray(p32[-1][1][0], dtype=float) - x)))
        if e64 > worst64:
            worst64, where = e64, l
        worst32 = max(worst32, e32)
    r.check(f"{prefix}: position_m of {len(links)} links at knot N equals Pinocchio's FK within {tol:g} m",
            compared == len(links) and worst64 <= tol,
            f"max error {worst64:.2e} m ({where}), {compared}/{len(links)} links compared")
    r.check(f"{prefix}: Transform3D translation (f32) of {len(links)} links at knot N equals Pinocchio's FK within 1e-6 m",
            compared == len(links) and worst32 <= 1e-6, f"max error {worst32:.2e} m")
    return worst64


def full_actuators(problem: str | None) -> list[str]:
    """The full model's actuators, as named by the [[linear]] and [[motor]] tables of the problem
    file's limits file: a tree plan is recorded mapped into the full model's actuator space, while
    its trajectory.json names the tree model's joints."""
    if not problem:
        return []
    with open(problem, "rb") as fh:
        limits = tomllib.load(fh).get("model", {}).get("limits")
    if not limits:
        return []
    with open(Path(problem).parent / limits, "rb") as fh:
        tables = tomllib.load(fh)
    return [j for kind in ("linear", "motor") for t in tables.get(kind, []) for j in t["joints"]]


def check_plan(out: Path, problem: str | None, tol: float) -> int:
    r = Report()
    doc = json.loads((out / "trajectory.json").read_text())
    prefix = "full" if doc["variant"] == "full" else f"tree-{doc['tree_limits']}"
    rec = read_recording(out / "plan.rrd")
    paths = set(rec)
    N = len(doc["t"]) - 1
    knots_ns = [round(t * 1e9) for t in doc["t"]]
    model = doc["model"]
    # Entity paths.
    links = urdf_links(model["urdf"])
    missing = [l for l in links if f"{prefix}/robot/links/{l}" not in paths]
    r.check(f"a link entity for each of the {len(links)} URDF links", not missing, f"missing {missing[:5]}")
    loops = [lp["name"] for lp in read_loops(model["loops"])[0]] if model.get("loops") else []
    missing = [l for l in loops if f"{prefix}/robot/loops/{l}" not in paths]
    r.check(f"a loop entity for each of the {len(loops)} loop closures", not missing, f"missing {missing[:5]}")
    payloads = model.get("payloads") or []
    missing = [i for i in range(len(payloads)) if f"{prefix}/robot/payloads/{i}" not in paths]
    r.check(f"a payload entity for each of the {len(payloads)} payloads", not missing, f"missing {missing}")
    problem = problem or model.get("problem_file")
    if problem:
        with open(problem, "rb") as fh:
            frames = [f["frame"] for f in tomllib.load(fh).get("cost", {}).get("frame", [])]
        want = [f"{prefix}/robot/{kind}/{f}" for f in frames for kind in ("targets", "tracking")]
        want += [f"{prefix}/series/tracking_error/{f}" for f in frames]
        missing = [p for p in want if p not in paths]
        r.check(f"target, tracking and tracking-error entities for the {len(frames)} tracked frames",
                bool(frames) and not missing, f"missing {missing[:5]}")
    else:
        r.check("tracked frames", False, "no problem file: give --problem")
    series, groups = defaultdict(set), defaultdict(set)
    for p in paths:
        parts = p.split("/")  # actuator and group names have no '/'
        if len(parts) == 5 and parts[0] == prefix and parts[1] == "series":
            series[parts[3]].add(parts[4])
            groups[parts[2]].add(parts[3])
    actuators = doc["actuator_names"] if doc["variant"] == "full" else full_actuators(problem)
    bad = [a for a in actuators
           if not ({"effort", "speed"} <= series[a] and ({"stroke", "angle"} & series[a]))]
    r.check(f"effort, speed and stroke/angle series for each of the {len(actuators)} actuators",
            bool(actuators) and not bad, f"incomplete: {bad[:5]}")
    r.check("loop residual series", f"{prefix}/series/loop_residual" in paths)
    # Time steps.
    wrong = []
    for l in links:
        times = [t for t, _ in column(rec.get(f"{prefix}/robot/links/{l}", []), "position_m")]
        if times != knots_ns:
            wrong.append((l, len(times)))
    r.check(f"every link has the N + 1 = {N + 1} knots of trajectory.json", not wrong, f"{wrong[:3]}")
    group = {}
    for g, members in groups.items():
        for a in members:
            if a in actuators and a not in bad:
                group[a] = g
    wrong = [a for a, g in group.items()
             if len(column(rec[f"{prefix}/series/{g}/{a}/effort"], "Scalars:scalars")) != N]
    r.check(f"every effort series has the N = {N} intervals", not wrong and bool(group), f"{wrong[:5]}")
    worst64 = check_last_knot(r, rec, prefix, doc, links, tol)
    print(f"{prefix}: {N + 1} knots, {len(links)} links, {len(loops)} loops, max |position_m - FK| {worst64:.2e} m")
    return r.failed


def static_translation(batches: list) -> list | None:
    """The translation of the static Transform3D of an entity, or None."""
    for static, b in batches:
        col = next((n for n in b.schema.names if n.endswith("Transform3D:translation")), None)
        if static and col is not None:
            rows = [v for v in b.column(col).to_pylist() if v is not None]
            if rows:
                return rows[-1][0]
    return None


PLANS = ("full", "tree-lower", "tree-middle", "tree-upper")


def check_compare(out: Path, urdf: str, knots: int, plans: list[str], tol: float) -> int:
    """The recording of `compare --rerun`: the four plans, each with every URDF link at `knots`
    knots, each at its own offset (side by side, PLAN_SPACING = 1.2 m apart along -y); and, for
    each output directory in `plans` (a separate `solve` of one variant), the compare recording's
    links of that variant at the last knot against Pinocchio's FK of that solve."""
    r = Report()
    rec = read_recording(out / "plan.rrd")
    links = urdf_links(urdf)
    offsets = {}
    for prefix in PLANS:
        missing = [l for l in links if f"{prefix}/robot/links/{l}" not in rec]
        r.check(f"{prefix}: every URDF link", not missing, f"missing {missing[:5]}")
        n = len(column(rec.get(f"{prefix}/robot/links/{links[0]}", []), "position_m"))
        r.check(f"{prefix}: {knots} knots", n == knots, f"{n}")
        offsets[prefix] = static_translation(rec.get(f"{prefix}/robot", []))
        r.check(f"{prefix}: a static offset of the plan", offsets[prefix] is not None)
    placed = [np.asarray(o, dtype=float) for o in offsets.values() if o is not None]
    gaps = [float(np.linalg.norm(a - b)) for i, a in enumerate(placed) for b in placed[i + 1:]]
    r.check("plans side by side: offsets pairwise at least 1 m apart",
            len(placed) == len(PLANS) and min(gaps, default=0.0) >= 1.0,
            f"offsets {[o for o in offsets.values()]}")
    for d in plans:
        doc = json.loads((Path(d) / "trajectory.json").read_text())
        prefix = "full" if doc["variant"] == "full" else f"tree-{doc['tree_limits']}"
        check_last_knot(r, rec, prefix, doc, links, tol)
    return r.failed


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", nargs="?", help="output directory of sqp-solve solve --rerun")
    ap.add_argument("--problem", help="problem file (default: the one named in trajectory.json)")
    ap.add_argument("--tol", type=float, default=1e-9, help="position tolerance (m)")
    ap.add_argument("--compare", help="output directory of sqp-solve compare --rerun")
    ap.add_argument("--urdf", help="URDF of the compared plans (with --compare)")
    ap.add_argument("--knots", type=int, help="knots per plan (with --compare)")
    ap.add_argument("--plan", action="append", default=[],
                    help="with --compare: output directory of a solve of one of the variants; its "
                         "last knot is checked in the compare recording (repeat for each)")
    args = ap.parse_args(argv)
    failed = 0
    if args.dir:
        failed += check_plan(Path(args.dir), args.problem, args.tol)
    if args.compare:
        failed += check_compare(Path(args.compare), args.urdf, args.knots, args.plan, args.tol)
    print(f"{'FAILED' if failed else 'passed'}: {failed} check(s) failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
