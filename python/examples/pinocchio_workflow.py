#!/usr/bin/env python3
"""The Pinocchio-world workflow, notebook style: load RH5v2 with Pinocchio, plan the 15 kg lift
with hybrid_trajopt, check the plan with Pinocchio.

Run from the repository root (each "# %%" block is a notebook cell):
    python python/examples/pinocchio_workflow.py [--model-dir ../shared/models/rh5v2]
Exits 1 if a check fails.
"""

# %% 1. The robot in Pinocchio: RH5v2 with the head locked and 7.5 kg in each hand, as in
#       problems/rh5_lift_15kg.toml.
import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

import hybrid_trajopt as ht

ROOT = Path(__file__).resolve().parents[2]
ap = argparse.ArgumentParser()
ap.add_argument("--model-dir", type=Path, default=ROOT.parent / "shared" / "models" / "rh5v2")
args = ap.parse_args()
urdf = str(args.model_dir / "RH5v2.urdf")

full = pin.buildModelFromUrdf(urdf)
head = [full.getJointId(n) for n in full.names[1:] if n.startswith("Head")]
model = pin.buildReducedModel(full, head, pin.neutral(full))
HANDS = ("GLBase_Link", "GRBase_Link")
for hand in HANDS:  # a point mass 10 cm along the hand frame's z axis
    frame = model.frames[model.getFrameId(hand, pin.BODY)]
    mass = pin.Inertia(7.5, np.array([0.0, 0.0, 0.10]), np.zeros((3, 3)))
    model.inertias[frame.parentJoint] += frame.placement.act(mass)
data = model.createData()
assert model.nq == model.nv, "every RH5v2 joint has one coordinate"
print(f"Pinocchio: {model.nv} joints, {sum(i.mass for i in model.inertias):.2f} kg")

# %% 2. The plan with hybrid_trajopt: the same robot, every loop closed, actuator limits.
problem = ht.Problem.from_file(ROOT / "problems" / "rh5_lift_15kg.toml", model_dir=args.model_dir)
result = ht.solve(problem)
print(result)
# Pinocchio's coordinates of hybrid_trajopt's joints (matched by name).
iv = np.array([model.idx_vs[model.getJointId(n)] for n in result.joint_names])


def pin_vector(x):
    out = np.zeros(model.nv)
    out[iv] = x
    return out


# %% 3. Check the plan with Pinocchio.
# Final hand positions (Pinocchio forward kinematics) against the problem's targets.
pin.framesForwardKinematics(model, data, pin_vector(result.q[-1]))
errors = {h: np.linalg.norm(data.oMf[model.getFrameId(h, pin.BODY)].translation - problem.targets[h]) for h in HANDS}
print("final target errors (mm):", {h: round(1000 * float(e), 3) for h, e in errors.items()})

# Inverse dynamics: Pinocchio's RNEA equals what the actuators and the loop closures provide,
# tau = S^T u + J_c^T lambda, at every interval (J_c: hybrid_trajopt's loop Jacobian).
ours = problem.model
act = [result.joint_names.index(n) for n in result.actuator_names]
worst = 0.0
for k in range(problem.intervals):
    tau = pin.rnea(model, data, pin_vector(result.q[k]), pin_vector(result.v[k]), pin_vector(result.a[k]))[iv]
    supplied = ours.loop_jacobian(result.q[k]).T @ result.lam[k]
    supplied[act] += result.u[k]
    worst = max(worst, np.abs(tau - supplied).max() / max(1.0, np.abs(tau).max()))
print(f"max |RNEA - S^T u - J_c^T lambda| / max |tau|: {worst:.1e}")

# The full certification with Pinocchio only (loops from Pinocchio frame placements, dynamics,
# integration, every bound, tracking, objective): python_ref/certify.py on the saved result.
out = Path(tempfile.mkdtemp()) / "rh5_lift"
result.save(out)
certify = subprocess.run(
    [sys.executable, str(ROOT / "python_ref" / "certify.py"), str(out), "--problem",
     str(ROOT / "problems" / "rh5_lift_15kg.toml"), "--model-dir", str(args.model_dir)],
    capture_output=True, text=True,
)
print(certify.stdout.strip().splitlines()[-1] if certify.stdout.strip() else certify.stderr)

ok = result.success and max(errors.values()) < 1e-3 and worst < 1e-6 and certify.returncode == 0
print("all checks passed" if ok else "A CHECK FAILED")
sys.exit(0 if ok else 1)
