#!/usr/bin/env python3
"""Write a Pinocchio reference file for the Rust dynamics tests (format: README.md and tests/data/ref/*.json).

The entry point here is `main()`. For a URDF spanning tree (fixed base), optionally with joints
locked (pin.buildReducedModel) and point-mass payloads rigidly attached to link frames, it draws
seeded random states and records, per case: q, v, a (by joint name), tau = pin.rnea, the mass
matrix (pin.crba, symmetrized), dtau_dq and dtau_dv (pin.computeRNEADerivatives) and the
placement of every link frame (Pinocchio BODY frames, pin.updateFramePlacements).

States: q uniform within the URDF limits (within [-pi, pi] for continuous joints, which
Pinocchio stores as (cos, sin); the file holds the angle), v and a uniform in [-2, 2].
Matrices are in the order of "joint_names" (Pinocchio's order); row i is tau_i. Derivatives with
respect to q are with respect to the joint coordinate (the angle for continuous joints).

Example (from the repository root):
  python python_ref/gen_reference.py --urdf models/four_bar.urdf --cases 10 --seed 1 \
      --out tests/data/ref/four_bar.json
  python python_ref/gen_reference.py --urdf ../shared/models/rh5v2/RH5v2.urdf \
      --locked 'Head*=0' --payload GLBase_Link:7.5:0,0,0.10 --payload GRBase_Link:7.5:0,0,0.10 \
      --cases 10 --seed 5 --out tests/data/ref/rh5v2_payload.json
"""

import argparse
import fnmatch
import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from pinutil import add_point_mass


def parse_locked(spec, names):
    """'J=V,K*=W' -> {joint: value}; patterns use shell wildcards and must match a joint."""
    out = {}
    if not spec:
        return out
    for item in spec.split(","):
        pat, _, val = item.partition("=")
        if not _:
            raise SystemExit(f"--locked: expected NAME=VALUE, found '{item}'")
        hits = [n for n in names if fnmatch.fnmatchcase(n, pat.strip())]
        if not hits:
            raise SystemExit(f"--locked: '{pat}' matches no joint of the model")
        for n in hits:
            out[n] = float(val)
    return out


def parse_payload(spec):
    """'FRAME:MASS:X,Y,Z' -> dict."""
    try:
        frame, mass, off = spec.split(":")
        offset = [float(c) for c in off.split(",")]
        if len(offset) != 3:
            raise ValueError
        return {"frame": frame, "mass": float(mass), "offset": offset}
    except ValueError:
        raise SystemExit(f"--payload: expected FRAME:MASS:X,Y,Z, found '{spec}'") from None


def build_model(urdf, locked, payloads):
    model = pin.buildModelFromUrdf(urdf)
    if locked:
        qref = pin.neutral(model)
        ids = []
        for name, val in locked.items():
            jid = model.getJointId(name)
            jm = model.joints[jid]
            if jm.nq != 1:
                raise SystemExit(f"--locked: joint '{name}' has nq = {jm.nq}; only 1-coordinate joints")
            qref[jm.idx_q] = val
            ids.append(jid)
        model = pin.buildReducedModel(model, sorted(ids), qref)
    for p in payloads:
        add_point_mass(model, p["frame"], p["mass"], p["offset"])
    return model


def sample_state(model, rng):
    """Random (q_pin, q_by_name, v, a) per README.md and tests/data/ref/*.json."""
    q = pin.neutral(model)
    qn, vn, an = {}, {}, {}
    v = rng.uniform(-2.0, 2.0, model.nv)
    a = rng.uniform(-2.0, 2.0, model.nv)
    for jid in range(1, model.njoints):
        jm, name = model.joints[jid], model.names[jid]
        if jm.nv != 1:
            raise SystemExit(f"joint '{name}' has nv = {jm.nv}; only 1-dof joints are supported")
        if jm.nq == 1:
            lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
            if not (-1e10 < lo <= hi < 1e10):  # unbounded (Pinocchio stores +-max double)
                lo, hi = -math.pi, math.pi
            val = rng.uniform(lo, hi)
            q[jm.idx_q] = val
        else:  # continuous (revolute unbounded): (cos, sin)
            val = rng.uniform(-math.pi, math.pi)
            q[jm.idx_q], q[jm.idx_q + 1] = math.cos(val), math.sin(val)
        qn[name] = val
        vn[name] = v[jm.idx_v]
        an[name] = a[jm.idx_v]
    return q, qn, v, a, vn, an


def self_check(model, q, v, a, tau, mass, dq, dv, da):
    """Guard the extraction: M = dtau/da, tau = M a + nle, central differences of rnea."""
    d2 = model.createData()
    scale = 1.0 + np.max(np.abs(mass))
    checks = [("M vs dtau_da", np.max(np.abs(mass - da)) / scale, 1e-12)]
    nle = pin.nonLinearEffects(model, d2, q, v)
    checks.append(("tau vs M a + nle", np.max(np.abs(mass @ a + nle - tau)) / (1.0 + np.max(np.abs(tau))), 1e-11))
    h = 1e-6
    fq, fv = np.zeros_like(dq), np.zeros_like(dv)
    for k in range(model.nv):
        e = np.zeros(model.nv)
        e[k] = h
        fq[:, k] = (pin.rnea(model, d2, pin.integrate(model, q, e), v, a) - pin.rnea(model, d2, pin.integrate(model, q, -e), v, a)) / (2 * h)
        fv[:, k] = (pin.rnea(model, d2, q, v + e, a) - pin.rnea(model, d2, q, v - e, a)) / (2 * h)
    checks.append(("dtau_dq vs central differences", np.max(np.abs(fq - dq)) / (1.0 + np.max(np.abs(dq))), 1e-6))
    checks.append(("dtau_dv vs central differences", np.max(np.abs(fv - dv)) / (1.0 + np.max(np.abs(dv))), 1e-6))
    for what, err, tol in checks:
        if not err < tol:
            raise SystemExit(f"self-check failed: {what}: relative error {err:.3e} > {tol:.0e}")


def case(model, data, rng, frame_ids):
    q, qn, v, a, vn, an = sample_state(model, rng)
    tau = pin.rnea(model, data, q, v, a).copy()
    mass = np.array(pin.crba(model, data, q), copy=True)
    mass = np.triu(mass) + np.triu(mass, 1).T
    dq, dv, da = pin.computeRNEADerivatives(model, data, q, v, a)
    dq, dv, da = np.array(dq, copy=True), np.array(dv, copy=True), np.array(da, copy=True)
    self_check(model, q, v, a, tau, mass, dq, dv, np.triu(da) + np.triu(da, 1).T)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    frames = {}
    for name, fid in frame_ids:
        m = data.oMf[fid]
        frames[name] = {"translation": m.translation.tolist(), "rotation": m.rotation.tolist()}
    names = [model.names[j] for j in range(1, model.njoints)]
    iv = [model.joints[j].idx_v for j in range(1, model.njoints)]

    def mat(x):
        return x[np.ix_(iv, iv)].tolist()

    return {
        "q": qn,
        "v": vn,
        "a": an,
        "tau": {n: float(tau[i]) for n, i in zip(names, iv)},
        "mass_matrix": mat(mass),
        "dtau_dq": mat(dq),
        "dtau_dv": mat(dv),
        "frames": frames,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--locked", default="", help="joints to lock, 'NAME=VALUE,...' (wildcards allowed)")
    ap.add_argument("--payload", action="append", default=[], help="point mass FRAME:MASS:X,Y,Z (repeatable)")
    ap.add_argument("--cases", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    if args.cases < 1:
        raise SystemExit("--cases must be >= 1")

    full = pin.buildModelFromUrdf(args.urdf)
    locked = parse_locked(args.locked, [full.names[j] for j in range(1, full.njoints)])
    payloads = [parse_payload(p) for p in args.payload]
    model = build_model(args.urdf, locked, payloads)
    data = model.createData()
    rng = np.random.default_rng(args.seed)
    frame_ids = [(f.name, i) for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY]

    gen = {
        "script": "python_ref/gen_reference.py",
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "seed": args.seed,
        "urdf": args.urdf,
    }
    if locked:
        gen["locked"] = locked
    if payloads:
        gen["payloads"] = payloads
    doc = {
        "generator": gen,
        "gravity": model.gravity.linear.tolist(),
        "joint_names": [model.names[j] for j in range(1, model.njoints)],
        "frame_names": [n for n, _ in frame_ids],
        "cases": [case(model, data, rng, frame_ids) for _ in range(args.cases)],
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    # One line per top-level key and per case: compact, still diffable.
    with open(out, "w") as f:
        f.write("{\n")
        keys = ["generator", "gravity", "joint_names", "frame_names"]
        for k in keys:
            f.write(f"{json.dumps(k)}: {json.dumps(doc[k], separators=(',', ':'))},\n")
        f.write('"cases": [\n')
        f.write(",\n".join(json.dumps(c, separators=(",", ":")) for c in doc["cases"]))
        f.write("\n]\n}\n")
    print(
        f"wrote {out}: {len(doc['joint_names'])} joints, {len(frame_ids)} frames, {args.cases} cases, "
        f"{out.stat().st_size / 1e3:.0f} kB"
    )


if __name__ == "__main__":
    main()
