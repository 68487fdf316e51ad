#!/usr/bin/env python3
"""Check the closed-form loop solutions against an independent numerical closure with Pinocchio.

The entry point here is `main()`. For each of our models (models/*.urdf + *.loops.toml):
1. q = 0 has zero loop residual, and the cut points coincide at q = 0: the constrained point,
   expressed in the reference frame at q = 0, equals the designed pin location on the reference
   body (from the geometry constants in closed_forms.py), both < 1e-12.
2. The closed forms in closed_forms.py (mirrored in tests/common/closed_form.rs) agree with a
   Newton closure of the loop residual (Pinocchio frame placements and Jacobians, independent
   joints fixed, continuation from q = 0) to 1e-10 at >= 20 values over each independent joint's
   range: four-bar rocker and coupler angles; RRPR actuator length, slide and base-pivot joint
   values and the lever arm dL/d(elbow) (from the closure's Jacobian: -K_dep^-1 K_elbow).
Exits non-zero on any failure. With --out it writes the Pinocchio closure samples (JSON) that
tests/closed_form_vs_pinocchio.rs compares the Rust closed forms with.

Run from the repository root: python python_ref/check_closed_forms.py [--out FILE]
"""

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

import closed_forms as cf
from pinutil import LoopModel

ROOT = Path(__file__).resolve().parent.parent
TOL = 1e-10
FAILURES = []


def check(label, got, want, tol=TOL):
    err = abs(got - want)
    if not err <= tol:
        FAILURES.append(f"{label}: closure {got!r} vs closed form {want!r} (|diff| = {err:.3e})")
    return err


def load(name):
    return LoopModel(ROOT / "models" / f"{name}.urdf", ROOT / "models" / f"{name}.loops.toml")


def check_structure(name, lm):
    """Every movable joint in exactly one submechanism; active/independent inside it; the loop
    Jacobian has full row rank at q = 0 and the dependent block is invertible there."""
    seen = {}
    for sm in lm.submechanisms:
        for j in sm["joints"]:
            if j in seen:
                FAILURES.append(f"{name}: joint '{j}' in submechanisms '{seen[j]}' and '{sm['name']}'")
            seen[j] = sm["name"]
        for key in ("active", "independent"):
            extra = set(sm[key]) - set(sm["joints"])
            if extra:
                FAILURES.append(f"{name}/{sm['name']}: {key} joints {sorted(extra)} not in its joints")
    missing = set(lm.joint_names) - set(seen)
    unknown = set(seen) - set(lm.joint_names)
    if missing or unknown:
        FAILURES.append(f"{name}: joints in no submechanism {sorted(missing)}, unknown joints {sorted(unknown)}")
    k = lm.jacobian(np.zeros(lm.n))
    ind = {lm.iv[j] for j in independent(lm)}
    dep = [i for i in range(lm.n) if i not in ind]
    rank, rank_dep = np.linalg.matrix_rank(k), np.linalg.matrix_rank(k[:, dep])
    if rank != lm.m or rank_dep != lm.m or len(dep) != lm.m:
        FAILURES.append(f"{name}: loop Jacobian rank {rank}, dependent block {rank_dep} ({len(dep)} columns), {lm.m} rows")
    print(f"{name}: {lm.n} joints in {len(lm.submechanisms)} submechanisms, {lm.m} constraints, Jacobian rank {rank}")


def check_q0(name, lm, designed):
    """Residual at q = 0 and coincidence of the cut points with their designed locations."""
    check_structure(name, lm)
    x0 = np.zeros(lm.n)
    res = np.max(np.abs(lm.residual(x0))) if lm.m else 0.0
    if not res < 1e-12:
        FAILURES.append(f"{name}: loop residual at q = 0 is {res:.3e}")
    worst = 0.0
    for lp, r0 in zip(lm.loops, lm._r0):
        want = np.array(designed[lp["name"]])
        err = np.max(np.abs(r0 - want))
        worst = max(worst, err)
        if not err < 1e-12:
            FAILURES.append(f"{name}/{lp['name']}: cut point at q = 0 is {r0} in the reference frame, designed {want}")
    print(f"{name}: q = 0 loop residual {res:.1e}, cut points vs design {worst:.1e} m")


def independent(lm):
    return [j for sm in lm.submechanisms for j in sm["independent"]]


def dependent_rates(lm, x, ind, joint):
    """d x_dep / d joint at an assembled x (dict joint name -> rate)."""
    k = lm.jacobian(x)
    dep = [n for n in lm.joint_names if n not in ind]
    kd = k[:, [lm.iv[n] for n in dep]]
    rates = np.linalg.solve(kd, -k[:, lm.iv[joint]])
    return dict(zip(dep, rates))


def four_bar(samples):
    lm = load("four_bar")
    check_q0("four_bar", lm, {"coupler_rocker": [0.0, 0.0, cf.FB_C]})
    ind = independent(lm)
    cranks = list(np.linspace(-math.pi, math.pi, 41))
    xs = lm.follow(ind, [{"crank": t} for t in cranks])
    worst = {"rocker": 0.0, "rocker_freudenstein": 0.0, "coupler": 0.0}
    rows = []
    for t, x in zip(cranks, xs):
        rk, cp = x[lm.iv["rocker"]], x[lm.iv["coupler"]]
        worst["rocker"] = max(worst["rocker"], check(f"four_bar rocker at crank {t:.4f}", rk, cf.four_bar_rocker_angle(t)))
        worst["rocker_freudenstein"] = max(
            worst["rocker_freudenstein"],
            check(f"four_bar rocker (Freudenstein) at crank {t:.4f}", rk, cf.four_bar_rocker_angle_freudenstein(t)),
        )
        worst["coupler"] = max(worst["coupler"], check(f"four_bar coupler at crank {t:.4f}", cp, cf.four_bar_coupler_angle(t)))
        rows.append({"independent": {"crank": t}, "joints": {"coupler": cp, "rocker": rk}})
    rk_all = [r["joints"]["rocker"] for r in rows]
    print(
        f"four_bar: {len(cranks)} crank angles in [-pi, pi]; max |closure - closed form|: "
        + ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
        + f"; rocker range [{min(rk_all):.4f}, {max(rk_all):.4f}] rad"
    )
    samples["four_bar"] = rows


def rrpr(name, geo, others, samples):
    """Elbow sweep over [-1.8, 0] with the other independent joints at each setting in `others`."""
    lm = load(name)
    designed = {"elbow_rod_end": [geo.r0[0], 0.0, geo.r0[1]]}
    if name == "hybrid_arm":
        designed["torso_rod_end_left"] = [-0.04, 0.05, 0.0]
        designed["torso_rod_end_right"] = [-0.04, -0.05, 0.0]
    check_q0(name, lm, designed)
    ind = independent(lm)
    lo = lm.model.lowerPositionLimit[lm.model.joints[lm.jid["elbow"]].idx_q]
    hi = lm.model.upperPositionLimit[lm.model.joints[lm.jid["elbow"]].idx_q]
    elbows = list(np.linspace(lo, hi, 25))
    worst = {"length": 0.0, "elbow_act": 0.0, "elbow_act_base": 0.0, "lever": 0.0}
    rows = []
    for other in others:
        targets = [{**{n: 0.0 for n in ind}, **other, "elbow": t} for t in elbows]
        xs = lm.follow(ind, targets)
        for t, tgt, x in zip(elbows, targets, xs):
            s, b = x[lm.iv["elbow_act"]], x[lm.iv["elbow_act_base"]]
            lever = dependent_rates(lm, x, ind, "elbow")["elbow_act"]
            worst["length"] = max(worst["length"], check(f"{name} L at {tgt}", s + geo.l0, geo.length(t)))
            worst["elbow_act"] = max(worst["elbow_act"], check(f"{name} elbow_act at {tgt}", s, geo.slide(t)))
            worst["elbow_act_base"] = max(
                worst["elbow_act_base"], check(f"{name} elbow_act_base at {tgt}", b, geo.base_angle(t))
            )
            worst["lever"] = max(worst["lever"], check(f"{name} dL/d(elbow) at {tgt}", lever, geo.lever(t)))
            if not other:
                rows.append(
                    {
                        "independent": {"elbow": t},
                        "joints": {"elbow_act": s, "elbow_act_base": b},
                        "actuator_length": s + geo.l0,
                        "lever": lever,
                    }
                )
    levers = [r["lever"] for r in rows]
    lens = [r["actuator_length"] for r in rows]
    print(
        f"{name}: {len(elbows)} elbow angles in [{lo}, {hi}] x {len(others)} settings of the other "
        "independent joints; max |closure - closed form|: "
        + ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
        + f"; L in [{min(lens):.5f}, {max(lens):.5f}] m, lever in [{1e3 * min(levers):.2f}, {1e3 * max(levers):.2f}] mm"
    )
    samples[name] = rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", help="write the Pinocchio closure samples to this JSON file")
    args = ap.parse_args()
    samples = {}
    four_bar(samples)
    rrpr("rrpr_arm", cf.RRPR_ARM, [{}, {"shoulder_pitch": -0.7, "shoulder_roll": 0.4}], samples)
    rrpr(
        "hybrid_arm",
        cf.HYBRID_ARM_ELBOW,
        [{}, {"torso_pitch": 0.3, "torso_roll": -0.2, "shoulder_pitch": -1.2, "shoulder_roll": 0.3, "shoulder_yaw": 0.5}],
        samples,
    )
    if args.out:
        out = {
            "generator": {
                "script": "python_ref/check_closed_forms.py",
                "pinocchio": pin.__version__,
                "numpy": np.__version__,
                "method": "Newton on the loop residual, independent joints fixed, continuation from q = 0",
            },
            "models": samples,
        }
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")
        print(f"wrote {args.out}")
    if FAILURES:
        print(f"FAILED ({len(FAILURES)}):", file=sys.stderr)
        for msg in FAILURES[:50]:
            print("  " + msg, file=sys.stderr)
        return 1
    print("all closed forms agree with the Pinocchio closure to 1e-10")
    return 0


if __name__ == "__main__":
    sys.exit(main())
