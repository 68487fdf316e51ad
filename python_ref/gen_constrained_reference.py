#!/usr/bin/env python3
"""Pinocchio reference for the constrained forward dynamics of a closed-loop model
(src/algorithms/constrained_dynamics.rs, the plant simulator of src/sim/).

The entry point here is `main()`. It builds the model with Pinocchio only (certify.py's PinModel:
buildModelFromUrdf, locked joints through buildReducedModel, point-mass payloads; certify.py's own
reader of the loop file), draws seeded states on the loop manifold (independent joints uniform in
a box around the lift's start, the other joints by Newton continuation from q = 0, velocities
projected onto the null space of the loop Jacobian), random actuator efforts (passive joints 0), and
for every other case an external force at the origin of a frame. It records the accelerations of
`pin.constraintDynamics` (proximal algorithm) with one CONTACT_3D RigidConstraintModel per loop:
the loop's point on the point frame's joint, its q = 0 position on the reference frame's joint.
Loops with fewer than three axes (planar cuts) get all three: their remaining axis is implied by
the others (the script checks that the 3-axis Jacobian has the same rank as the loop file's), so
the constraint set, hence q̈, is the same; the proximal algorithm handles the redundant rows (its
residual on them does not vanish, so it runs its 200 iterations; q̈ agrees to about 1e-15
relative between proximal parameters 1e-4 and 1e-8 and 50 to 1000 iterations).
An external force F (world, N) at the frame origin p enters as the joint efforts J_p^T F.

Each case records q, v, tau (by joint name), the force (frame, F) if any, ddq = q̈, and
jt_lambda = M q̈ + b − τ − J_p^T F (the generalized loop force J_c^T λ, independent of how the
rows are chosen), with the residual |J_c q̈ + J̇_c v| of the loop file's rows as a self-check.

Example (from the repository root):
  python python_ref/gen_constrained_reference.py --urdf ../shared/models/rh5v2/RH5v2.urdf \
      --loops ../shared/models/rh5v2/submechanisms.yml --locked 'Head*=0' \
      --payload GLBase_Link:7.5:0,0,0.10 --payload GRBase_Link:7.5:0,0,0.10 \
      --start ALShoulder1=-0.5,ARShoulder1=-0.5,ALShoulder3=-1.5708,ARShoulder3=-1.5708,ALElbow=-0.35,ARElbow=-0.35 \
      --force-frame GLBase_Link --cases 12 --seed 3 --out tests/data/ref/rh5v2_constrained.json
"""

import argparse
import json
from pathlib import Path

import numpy as np
import pinocchio as pin

from certify import PinModel, read_loops
from gen_reference import parse_locked, parse_payload


def parse_start(spec):
    """'J=V,K=W' -> {joint: value}."""
    out = {}
    for item in filter(None, spec.split(",")):
        name, _, val = item.partition("=")
        if not _:
            raise SystemExit(f"--start: expected NAME=VALUE, found '{item}'")
        out[name.strip()] = float(val)
    return out


class Loops:
    """The loop rows of the loop file on a PinModel: residual, Jacobian, drift, constraint models."""

    def __init__(self, pm, loops, subs):
        self.pm, self.loops = pm, loops
        self.independent = [n for s in subs for n in s["independent"] if n in pm_names(pm)]
        self.active = [n for s in subs for n in s["active"] if n in pm_names(pm)]
        self.full3 = [dict(lp, axes=np.eye(3)) for lp in loops]

    def residual(self, x, jacobian=False):
        return self.pm.loop_residual(x, self.loops, jacobian)

    def drift(self, x, v, h=1e-6):
        """J̇_c v by central differences of J_c(x + t v) v (a self-check only)."""
        _, jp = self.residual(x + h * v, True)
        _, jm = self.residual(x - h * v, True)
        return (jp - jm) @ v / (2 * h)

    def constraint_models(self):
        """One CONTACT_3D constraint per loop, points coincident at q = 0."""
        pm = self.pm
        m, full, fd = pm.model, pm.full, pm.full_data
        models = []
        for lp in self.loops:
            fp, fr = m.frames[pm.frame_id(lp["point"])], m.frames[pm.frame_id(lp["ref"])]
            pz = fd.oMf[full.getFrameId(lp["point"], pin.BODY)]
            rz = fd.oMf[full.getFrameId(lp["ref"], pin.BODY)]
            r0 = rz.actInv(pz.act(lp["offset"]))
            p1 = fp.placement * pin.SE3(np.eye(3), np.asarray(lp["offset"], dtype=float))
            p2 = fr.placement * pin.SE3(np.eye(3), r0)
            models.append(pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, m, fp.parentJoint, p1,
                                                   fr.parentJoint, p2, pin.ReferenceFrame.LOCAL))
        return models


def pm_names(pm):
    return {pm.model.names[j] for j in range(1, pm.model.njoints)}


def assemble(lm, names, targets, steps=20):
    """Continuation from x = 0 to the independent-joint targets; Newton (least-norm) on the rest."""
    idx = {n: i for i, n in enumerate(names)}
    fixed = [idx[n] for n in targets]
    free = [i for i in range(len(names)) if i not in set(fixed)]
    x = np.zeros(len(names))
    for s in range(1, steps + 1):
        for n, val in targets.items():
            x[idx[n]] = val * s / steps
        for _ in range(30):
            phi, jac = lm.residual(x, True)
            if np.max(np.abs(phi)) < 1e-14:
                break
            x[free] -= np.linalg.lstsq(jac[:, free], phi, rcond=None)[0]
    phi, _ = lm.residual(x)
    if np.max(np.abs(phi)) > 1e-12:
        raise SystemExit(f"assembly failed: loop residual {np.max(np.abs(phi)):.3e}")
    return x


def case(pm, lm, names, rng, start, force_frame, with_force):
    targets = {n: start.get(n, 0.0) + rng.uniform(-0.3, 0.3) for n in lm.independent}
    x = assemble(lm, names, targets)
    _, jac = lm.residual(x, True)
    v = rng.uniform(-1.0, 1.0, len(names))
    v -= np.linalg.pinv(jac) @ (jac @ v)
    tau = np.zeros(len(names))
    for k, n in enumerate(names):
        if n in lm.active:  # actuator forces (N) and motor torques (N m); passive joints 0
            tau[k] = rng.uniform(-300.0, 300.0) if pm.kind[n] == "P" else rng.uniform(-20.0, 20.0)
    m, d = pm.model, pm.data
    q = pm.q(x)
    tau_pin = pm.tangent(tau)
    force = None
    if with_force:
        f = rng.uniform(-30.0, 30.0, 3)
        fid = pm.frame_id(force_frame)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        jf = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
        tau_pin = tau_pin + jf[:3].T @ f
        force = {"frame": force_frame, "force": f.tolist()}
    cms = lm.constraint_models()
    cds = [cm.createData() for cm in cms]
    pin.initConstraintDynamics(m, d, cms, cds)
    prox = pin.ProximalSettings(1e-14, 1e-6, 200)
    ddq_pin = np.array(pin.constraintDynamics(m, d, q, pm.tangent(v), tau_pin, cms, cds, prox), copy=True)
    ddq = ddq_pin[pm.iv]
    # Self-checks: the loop file's rows at acceleration level, and the generalized loop force.
    acc = jac @ ddq + lm.drift(x, v)
    if np.max(np.abs(acc)) > 1e-6:
        raise SystemExit(f"self-check failed: |J q̈ + J̇ v| = {np.max(np.abs(acc)):.3e}")
    jt_lambda = (pin.rnea(m, d, q, pm.tangent(v), ddq_pin) - tau_pin)[pm.iv]
    ls = np.linalg.lstsq(jac.T, jt_lambda, rcond=None)
    if np.max(np.abs(jac.T @ ls[0] - jt_lambda)) > 1e-8 * (1.0 + np.max(np.abs(jt_lambda))):
        raise SystemExit("self-check failed: the generalized loop force is not in the range of J_c^T")
    out = {
        "q": dict(zip(names, x.tolist())),
        "v": dict(zip(names, v.tolist())),
        "tau": dict(zip(names, tau.tolist())),
        "ddq": dict(zip(names, ddq.tolist())),
        "jt_lambda": dict(zip(names, jt_lambda.tolist())),
    }
    if force:
        out["external_force"] = force
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--loops", required=True, help="submechanisms.yml or our .loops.toml")
    ap.add_argument("--locked", default="", help="joints to lock, 'NAME=VALUE,...' (wildcards allowed)")
    ap.add_argument("--payload", action="append", default=[], help="point mass FRAME:MASS:X,Y,Z (repeatable)")
    ap.add_argument("--start", default="", help="centre of the independent joints' box, 'NAME=VALUE,...'")
    ap.add_argument("--force-frame", required=True, help="frame of the external forces (every other case)")
    ap.add_argument("--cases", type=int, default=12)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    full = pin.buildModelFromUrdf(args.urdf)
    locked = parse_locked(args.locked, [full.names[j] for j in range(1, full.njoints)])
    payloads = [parse_payload(p) for p in args.payload]
    spec = {"urdf": args.urdf, "locked_joints": locked, "payloads": payloads}
    names = [n for n in (full.names[j] for j in range(1, full.njoints)) if n not in locked]
    pm = PinModel(spec, names)
    loops, subs = read_loops(args.loops)
    lm = Loops(pm, loops, subs)
    start = parse_start(args.start)
    rng = np.random.default_rng(args.seed)
    # The 3-axis contacts must imply no more than the loop file's rows.
    x0 = assemble(lm, names, {n: start.get(n, 0.0) for n in lm.independent})
    _, j_file = lm.residual(x0, True)
    _, j_full = pm.loop_residual(x0, lm.full3, True)
    r_file, r_full = np.linalg.matrix_rank(j_file, 1e-10), np.linalg.matrix_rank(j_full, 1e-10)
    if r_file != r_full:
        raise SystemExit(f"3-axis contacts constrain more than the loop file ({r_full} > {r_file} rows)")
    cases = [case(pm, lm, names, rng, start, args.force_frame, k % 2 == 1) for k in range(args.cases)]
    gen = {"script": "python_ref/gen_constrained_reference.py", "pinocchio": pin.__version__,
           "numpy": np.__version__, "seed": args.seed, "urdf": args.urdf, "loops": args.loops,
           "algorithm": "pin.constraintDynamics, ProximalSettings(1e-14, 1e-6, 200), CONTACT_3D per loop"}
    if locked:
        gen["locked"] = locked
    if payloads:
        gen["payloads"] = payloads
    doc = {"generator": gen, "gravity": pm.model.gravity.linear.tolist(), "joint_names": names,
           "loop_rows": int(r_file), "cases": cases}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=None) + "\n")
    print(f"wrote {out}: {len(cases)} cases, {len(names)} joints, {r_file} independent loop rows")


if __name__ == "__main__":
    main()
