#!/usr/bin/env python3
"""Time Pinocchio's rnea, crba and computeRNEADerivatives on a URDF model (reference for the Rust
benchmarks, which run this script in the same run and report ratios).

The entry point here is `main()`. Each function is called `--iters` times in a row at one fixed
seeded random state (q uniform within the URDF limits, [-pi, pi] for continuous joints; v, a
uniform in [-2, 2]); the best of `--repeats` repeats gives the per-call time.

Python-call overhead: the same binding called on a one-joint model (one revolute joint about x
with a random body) costs the argument conversion, dispatch and return conversion of that call
with negligible arithmetic. It is measured per function; the corrected time is raw minus that
function's overhead (this slightly over-corrects, by the one-joint arithmetic, tens of ns).
"overhead_us" is the rnea one. For reference "trivial_call_us" is pin.computeTotalMass(model) on
the one-joint model (no vector arguments).

Usage: python python_ref/bench_pinocchio.py --urdf ../shared/models/rh5v2/RH5v2.urdf [--json]
"""

import argparse
import json
import math
import platform
import timeit

import numpy as np
import pinocchio as pin


def random_state(model, rng):
    q = pin.neutral(model)
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        if jm.nq == 1:
            lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
            if not (-1e10 < lo <= hi < 1e10):  # unbounded (Pinocchio stores +-max double)
                lo, hi = -math.pi, math.pi
            q[jm.idx_q] = rng.uniform(lo, hi)
        elif jm.nq == 2 and jm.nv == 1:
            t = rng.uniform(-math.pi, math.pi)
            q[jm.idx_q], q[jm.idx_q + 1] = math.cos(t), math.sin(t)
        else:
            raise SystemExit(f"joint '{model.names[jid]}': unsupported (nq={jm.nq}, nv={jm.nv})")
    return q, rng.uniform(-2.0, 2.0, model.nv), rng.uniform(-2.0, 2.0, model.nv)


def one_joint_model(rng):
    m = pin.Model()
    j = m.addJoint(0, pin.JointModelRX(), pin.SE3.Identity(), "j")
    m.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    return m


def per_call_us(stmt, env, iters, repeats):
    t = timeit.Timer(stmt, globals=env)
    return min(t.repeat(repeat=repeats, number=iters)) / iters * 1e6


def calls(model, data, q, v, a):
    return {
        "pin": pin,
        "model": model,
        "data": data,
        "q": q,
        "v": v,
        "a": a,
        "rnea": pin.rnea,
        "crba": pin.crba,
        "drnea": pin.computeRNEADerivatives,
        "total_mass": pin.computeTotalMass,
    }


STMTS = {
    "rnea": "rnea(model, data, q, v, a)",
    "crba": "crba(model, data, q)",
    "rnea_derivatives": "drnea(model, data, q, v, a)",
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--iters", type=int, default=500, help="calls per repeat (default 500)")
    ap.add_argument("--repeats", type=int, default=200, help="repeats, best is kept (default 200; many short repeats make the minimum robust on a shared machine)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    args = ap.parse_args()

    rng = np.random.default_rng(args.seed)
    model = pin.buildModelFromUrdf(args.urdf)
    env = calls(model, model.createData(), *random_state(model, rng))
    tiny = one_joint_model(rng)
    env1 = calls(tiny, tiny.createData(), *random_state(tiny, rng))

    out = {}
    for key, stmt in STMTS.items():
        raw = per_call_us(stmt, env, args.iters, args.repeats)
        over = per_call_us(stmt, env1, args.iters, args.repeats)
        out[f"{key}_us"] = raw - over
        out[f"{key}_us_raw"] = raw
        out[f"{key}_overhead_us"] = over
    out["overhead_us"] = out["rnea_overhead_us"]
    out["trivial_call_us"] = per_call_us("total_mass(model)", env1, args.iters, args.repeats)
    out.update(
        {
            "overhead_method": "same call on a one-joint model; corrected = raw - that call's overhead",
            "model": model.name,
            "urdf": args.urdf,
            "nq": model.nq,
            "nv": model.nv,
            "iters": args.iters,
            "repeats": args.repeats,
            "pinocchio": pin.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        }
    )
    if args.json:
        print(json.dumps(out))
        return
    print(f"Pinocchio {pin.__version__}, model '{model.name}' (nq = {model.nq}, nv = {model.nv}), "
          f"best of {args.repeats} x {args.iters} calls")
    print(f"{'function':28s} {'raw us':>10s} {'overhead us':>12s} {'corrected us':>13s}")
    for key, name in [("rnea", "rnea"), ("crba", "crba"), ("rnea_derivatives", "computeRNEADerivatives")]:
        print(f"{name:28s} {out[key + '_us_raw']:10.3f} {out[key + '_overhead_us']:12.3f} {out[key + '_us']:13.3f}")
    print(f"trivial bound call (computeTotalMass, 1 joint): {out['trivial_call_us']:.3f} us")


if __name__ == "__main__":
    main()
