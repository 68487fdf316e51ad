#!/usr/bin/env python3
"""Static actuator loads of our models holding a payload at the hand (sizing check for the
actuator limits proposed in models/README.md).

The entry point here is `main()`. For each posture (independent joint values; the others 0) the
loops are assembled with Pinocchio (Newton, continuation from q = 0, python_ref/pinutil.py) and
the efforts of the active joints are solved from g(q) = S^T f + K^T lambda (g = generalized
gravity of the spanning tree with the payload as a point mass at the `hand` frame origin,
S = active-joint selection, K = loop Jacobian). Prints forces (N) / torques (Nm), the actuator
lengths and whether a URDF limit (stroke or effort) is exceeded.

Usage: python python_ref/static_actuator_loads.py --model hybrid_arm --payload 3
"""

import argparse
from pathlib import Path

from pinutil import LoopModel, add_point_mass

ROOT = Path(__file__).resolve().parent.parent
HALF_PI = 1.5707963267948966
POSTURES = {
    "four_bar": [{"crank": c} for c in (-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0)],
    "rrpr_arm": [
        {},
        {"shoulder_pitch": -HALF_PI},
        {"elbow": -HALF_PI},
        {"shoulder_pitch": -HALF_PI, "elbow": -0.5},
        {"shoulder_pitch": -0.8, "elbow": -0.8},
    ],
    "hybrid_arm": [
        {},
        {"shoulder_pitch": -HALF_PI},
        {"elbow": -HALF_PI},
        {"shoulder_pitch": -HALF_PI, "elbow": -0.5},
        {"torso_pitch": 0.3, "shoulder_pitch": -HALF_PI},
        {"torso_pitch": 0.52, "shoulder_pitch": -HALF_PI},
        {"torso_pitch": 0.3, "torso_roll": 0.3, "shoulder_pitch": -HALF_PI},
        {"torso_pitch": 0.3, "torso_roll": -0.3, "shoulder_pitch": -HALF_PI},
        {"torso_pitch": 0.3, "shoulder_pitch": -1.0, "elbow": -0.6},
    ],
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", choices=sorted(POSTURES), default="hybrid_arm")
    ap.add_argument("--payload", type=float, default=0.0, help="point mass at the hand frame (kg)")
    args = ap.parse_args()
    lm = LoopModel(ROOT / "models" / f"{args.model}.urdf", ROOT / "models" / f"{args.model}.loops.toml")
    if args.payload > 0.0:
        add_point_mass(lm.model, "hand", args.payload, [0.0, 0.0, 0.0])
        lm.data = lm.model.createData()
    m = lm.model
    active = [j for sm in lm.submechanisms for j in sm["active"]]
    ind = [j for sm in lm.submechanisms for j in sm["independent"]]
    prismatic = [j for j in active if m.joints[lm.jid[j]].shortname().startswith("JointModelP")]
    offsets = {j: m.jointPlacements[lm.jid[j]].translation[2] for j in prismatic}
    print(f"{args.model}, payload {args.payload} kg at `hand`; efforts in N (slides) / Nm (motors)")
    for post in POSTURES[args.model]:
        x = lm.follow(ind, [{n: post.get(n, 0.0) for n in ind}])[0]
        f, res = lm.static_loads(x, active)
        flags = []
        for j in active:
            iq = m.joints[lm.jid[j]].idx_q
            if abs(f[j]) > m.effortLimit[m.joints[lm.jid[j]].idx_v]:
                flags.append(f"{j} force")
            if j in prismatic and not m.lowerPositionLimit[iq] <= x[lm.iv[j]] <= m.upperPositionLimit[iq]:
                flags.append(f"{j} stroke")
        efforts = " ".join(f"{j}={f[j]:.1f}" for j in active)
        lengths = " ".join(f"L({j})={1e3 * (x[lm.iv[j]] + offsets[j]):.1f}mm" for j in prismatic)
        over = ("  EXCEEDS: " + ", ".join(flags)) if flags else ""
        print(f"  {post or 'q = 0'}: {efforts}  {lengths}  (solve res {res:.0e}){over}")


if __name__ == "__main__":
    main()
