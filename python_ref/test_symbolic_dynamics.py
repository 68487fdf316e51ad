"""Validate our CasADi (SX) dynamics (python_ref/hybrid) against Pinocchio: the entry point is `main`.

For each model, at `--cases` seeded random states (q uniform in the URDF limits, [-pi, pi] if
unbounded; v, a uniform in [-2, 2]) it compares, as max |ours - pinocchio| / max(1, max |pinocchio|):
tau = RNEA(q, v, a) with gravity (evaluated through `rnea.map(N)`), the mass matrix, dtau/dq and
dtau/dv (casadi.jacobian vs computeRNEADerivatives), tau with external wrenches on two frames, the
world placement of every link frame, and for models with loops the residual phi(q) and its Jacobian,
computed on the Pinocchio side from frame placements and frame Jacobians (pin_reference.py).
Tolerance 1e-10. Then it assembles the own models and compares with the closed forms of
python_ref/closed_forms.py (1e-9), and it assembles RH5v2 (python_ref/assembly.py) at every row of the actuator-length
table of ../shared/models/rh5v2/NOTES.md and checks the lengths to 0.05 mm, and the assembled
configurations with Pinocchio's loop residual.

Run from anywhere: python python_ref/test_symbolic_dynamics.py [--shared PATH] [--models DIR] [--cases N]
Exits 1 on any failure and prints a table of the errors.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from assembly import assemble
from hybrid import Dynamics, Payload, build_model, load_loops, parse_urdf
from pin_reference import PinReference

ROOT = Path(__file__).resolve().parent.parent
TOL = 1e-10
ASSEMBLY_TOL_MM = 0.05

# NOTES.md, "Actuator lengths": URDF origin offset of each prismatic actuator (m) and the table
# (independent joint values -> actuator lengths in mm).
ACTUATOR_OFFSET = {"ALElbowAct": 0.29542, "BodyActL": 0.23999, "BodyActR": 0.23999,
                   "ALWristActL": 0.13346, "ALWristActR": 0.13346}
NOTES_TABLE = [
    ({"ALElbow": 0.0}, {"ALElbowAct": 295.42}),
    ({"ALElbow": -1.0}, {"ALElbowAct": 244.28}),
    ({"ALElbow": -1.8}, {"ALElbowAct": 178.00}),
    ({"ALElbow": -1.8326}, {"ALElbowAct": 175.27}),
    ({"BodyPitch": 0.5236}, {"BodyActL": 282.80, "BodyActR": 282.80}),
    ({"BodyPitch": -0.349}, {"BodyActL": 208.19, "BodyActR": 208.19}),
    ({"BodyRoll": 0.445}, {"BodyActL": 267.12, "BodyActR": 206.29}),
    ({"ALWristPitch": 0.741}, {"ALWristActL": 113.18, "ALWristActR": 113.18}),
    ({"ALWristYaw": 0.593}, {"ALWristActL": 118.16, "ALWristActR": 148.99}),
]


def rel_err(ours, ref) -> float:
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    if ours.shape != ref.shape and ours.size == ref.size and min(ours.ndim, ref.ndim) <= 1:
        ours, ref = ours.ravel(), ref.ravel()  # DM column vs numpy vector
    if ours.shape != ref.shape:
        raise ValueError(f"shape mismatch: ours {ours.shape}, reference {ref.shape}")
    if ref.size == 0:
        return 0.0
    return float(np.max(np.abs(ours - ref)) / max(1.0, float(np.max(np.abs(ref)))))


def sample(model, rng, n):
    lo, hi = model.lower_limits(), model.upper_limits()
    lo = np.where(np.isfinite(lo), lo, -np.pi)
    hi = np.where(np.isfinite(hi), hi, np.pi)
    return [(rng.uniform(lo, hi), rng.uniform(-2, 2, model.nq), rng.uniform(-2, 2, model.nq)) for _ in range(n)]


def check_model(label, urdf, loops_path=None, file_path=None, locked=None, payloads=None,
                wrench_frames=None, cases=10, seed=1):
    """Returns (row of errors, build times, Dynamics)."""
    t0 = time.perf_counter()
    model = build_model(urdf, locked=locked,
                        payloads=[Payload(f, m, o, i) for f, m, o, i in payloads or []])
    loops = None if loops_path is None else load_loops(loops_path, file_path)
    dyn = Dynamics(model, loops)
    t_model = time.perf_counter() - t0
    ref = PinReference(str(urdf), locked, payloads)
    ref.bind(model.joint_names)
    frames = list(model.frames)
    if wrench_frames is None:
        moving = [f for f in frames if model.frames[f].body >= 0]
        wrench_frames = [moving[0], moving[-1]]
    states = sample(model, np.random.default_rng(seed), cases)
    err = {k: 0.0 for k in ("tau", "M", "dtau_dq", "dtau_dv", "fext", "frames", "phi", "J_phi", "id_res")}
    active = loops.active_joints(model) if loops is not None else model.joint_names
    id_res = dyn.id_residual(active)
    sel = dyn.selection(active)

    qs = np.stack([s[0] for s in states], axis=1)
    vs = np.stack([s[1] for s in states], axis=1)
    acc = np.stack([s[2] for s in states], axis=1)
    taus = np.array(dyn.rnea.map(cases)(qs, vs, acc))
    fk, deriv, mass = dyn.fk(frames), dyn.rnea_derivatives, dyn.mass_matrix
    fext_fn = dyn.rnea_fext(wrench_frames)
    rng = np.random.default_rng(seed + 1000)
    for k, (q, v, a) in enumerate(states):
        err["tau"] = max(err["tau"], rel_err(taus[:, k], ref.rnea(q, v, a)))
        err["M"] = max(err["M"], rel_err(mass(q), ref.mass_matrix(q)))
        _, dq, dv = deriv(q, v, a)
        rq, rv = ref.rnea_derivatives(q, v, a)
        err["dtau_dq"] = max(err["dtau_dq"], rel_err(dq, rq))
        err["dtau_dv"] = max(err["dtau_dv"], rel_err(dv, rv))
        w = rng.uniform(-10, 10, (6, len(wrench_frames)))
        fref = ref.rnea(q, v, a, {f: w[:, i] for i, f in enumerate(wrench_frames)})
        err["fext"] = max(err["fext"], rel_err(fext_fn(q, v, a, w), fref))
        p, r = fk(q)
        pp, rp = ref.frames(q, frames)
        err["frames"] = max(err["frames"], rel_err(p, pp), rel_err(r, rp))
        if loops is not None and loops.n_rows:
            phi, jac = dyn.phi_jac(q)
            rphi, rjac = ref.loop_residual(q, loops)
            err["phi"] = max(err["phi"], rel_err(np.array(phi).ravel(), rphi))
            err["J_phi"] = max(err["J_phi"], rel_err(jac, rjac))
        else:
            rjac = np.zeros((0, model.nq))
        u = rng.uniform(-50, 50, len(active))
        lam = rng.uniform(-500, 500, rjac.shape[0])
        r_ref = ref.rnea(q, v, a) - sel.T @ u - rjac.T @ lam
        err["id_res"] = max(err["id_res"], rel_err(id_res(q, v, a, u, lam), r_ref))
    if loops is None or not loops.n_rows:
        err["phi"] = err["J_phi"] = None
    elif not any(locked.values() if locked else []):
        # the URDF is assembled at q = 0 (not so once a joint is locked at a non-zero value: r0 stays
        # that of the original URDF, so e.g. locking ALElbowB11 at 0.1 opens the elbow loop)
        err["phi(0)"] = float(np.max(np.abs(np.array(dyn.phi(np.zeros(model.nq))))))
    times = {"model": t_model, **dyn.build_times}
    return label, model, err, times, dyn, ref


def check_assembly(dyn, ref, origin_lengths):
    """NOTES.md actuator-length table. Returns (rows, ok)."""
    ok = True
    rows = []
    for name, off in ACTUATOR_OFFSET.items():
        urdf_off = origin_lengths[name]
        if abs(urdf_off - off) > 1e-5:
            ok = False
            rows.append((f"offset {name}", f"URDF {urdf_off:.5f} m vs NOTES {off:.5f} m", "FAIL"))
    for targets, lengths in NOTES_TABLE:
        try:
            res = assemble(dyn, targets)
        except RuntimeError as exc:
            rows.append((str(targets), str(exc), "FAIL"))
            ok = False
            continue
        rphi, _ = ref.loop_residual(res.q, dyn.loops)
        pin_res = float(np.max(np.abs(rphi)))
        for act, want in lengths.items():
            got = 1000.0 * (res.q[dyn.model.index(act)] + ACTUATOR_OFFSET[act])
            good = abs(got - want) <= ASSEMBLY_TOL_MM and pin_res < 1e-9
            ok &= good
            rows.append((", ".join(f"{k}={v}" for k, v in targets.items()),
                         f"{act} {got:8.3f} mm (NOTES {want:.2f}, diff {got - want:+.3f}; "
                         f"pin |phi| {pin_res:.1e} m, {res.iterations} it)", "ok" if good else "FAIL"))
    return rows, ok


# a project-native loop file on the RH5v2 torso, with point offsets, vector axes and a frame on the
# fixed base, to exercise what submechanisms.yml does not use
TORSO_TOML = """
[[submechanism]]
name = "torso"
type = "2SPU+1U"
joints = ["BodyPitch", "BodyRoll", "BodyBL1", "BodyBL2", "BodyActL", "BodyBR1", "BodyBR2", "BodyActR"]
active = ["BodyActL", "BodyActR"]
independent = ["BodyPitch", "BodyRoll"]
[[submechanism.loop]]
name = "left_rod"
point_frame = "BodyActL_Link"
point_offset = [0.01, -0.02, 0.03]
reference_frame = "BodyRoll_Link"
axes = ["x", [0.6, 0.8, 0.0], "z"]
[[submechanism.loop]]
name = "base_point"
point_frame = "BodyRoot_Link"
point_offset = [0.1, 0.0, -0.05]
reference_frame = "BodyBR2_Link"
axes = [[0.0, 0.0, -1.0], "y"]
"""


def synthetic_urdf(seed: int = 7) -> str:
    """A seeded branching tree with what RH5v2 lacks: continuous joints, negative and non-coordinate
    axes, prismatic joints off the z axis, chained fixed joints with rotations, a massive root."""
    rng = np.random.default_rng(seed)

    def vec(x):
        return " ".join(repr(float(c)) for c in x)

    def inertial():
        a = rng.uniform(-0.1, 0.1, (3, 3))
        i = a @ a.T + 0.01 * np.eye(3)
        return (f'<inertial><origin xyz="{vec(rng.uniform(-0.1, 0.1, 3))}" rpy="{vec(rng.uniform(-3, 3, 3))}"/>'
                f'<mass value="{float(rng.uniform(0.5, 3.0))!r}"/><inertia ixx="{float(i[0, 0])!r}" '
                f'ixy="{float(i[0, 1])!r}" ixz="{float(i[0, 2])!r}" iyy="{float(i[1, 1])!r}" '
                f'iyz="{float(i[1, 2])!r}" izz="{float(i[2, 2])!r}"/></inertial>')

    unaligned = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    tree = [  # name, type, parent, child, axis
        ("j1", "revolute", "base", "l1", [0.0, 0.0, -1.0]),
        ("j2", "continuous", "l1", "l2", unaligned),
        ("f1", "fixed", "l2", "l2f", None),
        ("f2", "fixed", "l2f", "l2g", None),
        ("j3", "prismatic", "l2g", "l3", unaligned[::-1]),
        ("j4", "revolute", "l1", "l4", [0.0, -1.0, 0.0]),
        ("j5", "prismatic", "l4", "l5", [-1.0, 0.0, 0.0]),
        ("f3", "fixed", "base", "bf", None),
        ("j6", "continuous", "bf", "l6", [1.0, 0.0, 0.0]),
        ("j7", "revolute", "l6", "l7", [0.0, 1.0, 0.0]),
    ]
    links = ["base"] + [t[3] for t in tree]
    out = ["<robot name='synthetic'>"] + [f'<link name="{n}">{inertial()}</link>' for n in links]
    for name, jt, par, chi, axis in tree:
        body = (f'<joint name="{name}" type="{jt}"><parent link="{par}"/><child link="{chi}"/>'
                f'<origin xyz="{vec(rng.uniform(-0.3, 0.3, 3))}" rpy="{vec(rng.uniform(-3, 3, 3))}"/>')
        if axis is not None:
            body += f'<axis xyz="{vec(axis)}"/>'
        if jt in ("revolute", "prismatic"):
            body += '<limit lower="-1.2" upper="0.9" effort="10" velocity="2"/>'
        out.append(body + "</joint>")
    return "".join(out) + "</robot>"


SYNTHETIC_TOML = """
[[submechanism]]
name = "closed"
type = "synthetic"
joints = ["j1", "j2", "j3", "j6", "j7"]
active = ["j3"]
independent = ["j1"]
[[submechanism.loop]]
name = "tip"
point_frame = "l3"
point_offset = [0.05, 0.02, -0.04]
reference_frame = "l7"
axes = ["x", "y", [0.0, 0.6, 0.8]]
"""


def check_closed_forms(folder: Path):
    """Our assembly on the project's own models vs the closed forms of python_ref/closed_forms.py
    (geometry derivations of the models branch). Returns rows (label, text, status)."""
    try:
        import closed_forms as cf
    except ImportError:
        return []
    cases = [  # model, targets, {joint: closed-form value}
        *[("four_bar", {"crank": t}, {"rocker": cf.four_bar_rocker_angle(t), "coupler": cf.four_bar_coupler_angle(t)})
          for t in (-3.0, -1.5, 0.7, 2.0, 3.1)],
        *[("rrpr_arm", {"elbow": t}, {"elbow_act": cf.RRPR_ARM.slide(t), "elbow_act_base": cf.RRPR_ARM.base_angle(t)})
          for t in (-1.8, -1.0, -0.3)],
        *[("hybrid_arm", {"elbow": t}, {"elbow_act": cf.HYBRID_ARM_ELBOW.slide(t),
                                        "elbow_act_base": cf.HYBRID_ARM_ELBOW.base_angle(t)})
          for t in (-1.6, -0.5)],
    ]
    rows, dyns = [], {}
    for name, targets, want in cases:
        urdf = folder / f"{name}.urdf"
        if not urdf.exists():
            continue
        if name not in dyns:
            dyns[name] = Dynamics(build_model(urdf), load_loops(folder / f"{name}.loops.toml"))
        dyn = dyns[name]
        res = assemble(dyn, targets)
        errs = {j: abs(res.q[dyn.model.index(j)] - v) for j, v in want.items()}
        good = max(errs.values()) <= 1e-9
        text = ", ".join(f"{j} {res.q[dyn.model.index(j)]: .6f} (|diff| {e:.1e})" for j, e in errs.items())
        rows.append((f"{name} " + ", ".join(f"{k}={v}" for k, v in targets.items()), text, "ok" if good else "FAIL"))
    return rows


def own_models(folder: Path):
    out = []
    for urdf in sorted(folder.glob("*.urdf")):
        loops = urdf.with_name(urdf.stem + ".loops.toml")
        out.append((f"models/{urdf.name}", urdf, loops if loops.exists() else None))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="CasADi dynamics vs Pinocchio")
    ap.add_argument("--shared", default=str(ROOT.parent / "shared"), help="path of the shared/ folder")
    ap.add_argument("--models", default=str(ROOT / "models"), help="folder of the project's own models")
    ap.add_argument("--cases", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    rh5 = Path(args.shared) / "models" / "rh5v2"
    sub = rh5 / "submechanisms"
    yml = rh5 / "submechanisms.yml"
    full_urdf = rh5 / "RH5v2.urdf"

    robot = parse_urdf(full_urdf)
    head = {j.name: 0.0 for j in robot.joints if j.name.startswith("Head") and j.type != "fixed"}
    payloads = [("GLBase_Link", 7.5, [0.0, 0.0, 0.10], None), ("GRBase_Link", 7.5, [0.0, 0.0, 0.10], None)]
    specs = [
        dict(label="RH5v2 full", urdf=full_urdf, loops_path=yml, wrench_frames=["GLBase_Link", "GRBase_Link"]),
        dict(label="RH5v2 head locked + 2x7.5 kg", urdf=full_urdf, loops_path=yml, locked=head, payloads=payloads,
             wrench_frames=["GLBase_Link", "GRBase_Link"]),
        dict(label="RH5v2 locked non-zero", urdf=full_urdf, loops_path=yml,
             locked={"HeadYaw": 0.4, "ALWristRoll": -0.7, "BodyYaw": 0.3, "ALElbowB11": 0.1},
             payloads=[("ALWristFT_Link", 1.3, [0.01, -0.02, 0.05], np.diag([0.002, 0.003, 0.004]))]),
    ]
    for name in ("ALElbow", "ARElbow", "Body", "left_wrist_mechanism", "right_wrist_mechanism", "Head"):
        specs.append(dict(label=f"submechanisms/{name}.urdf", urdf=sub / f"{name}.urdf", loops_path=yml,
                          file_path=f"{name}.urdf"))
    specs.append(dict(label="submechanisms_reduced.urdf", urdf=sub / "submechanisms_reduced.urdf",
                      loops_path=sub / "submechanisms_reduced.yml"))
    tmpdir = tempfile.TemporaryDirectory(prefix="hybrid_loops_")
    torso_toml = Path(tmpdir.name) / "torso.loops.toml"
    torso_toml.write_text(TORSO_TOML)
    specs.append(dict(label="Body.urdf + TOML loops w/ offsets", urdf=sub / "Body.urdf", loops_path=torso_toml))
    syn_urdf = Path(tmpdir.name) / "synthetic.urdf"
    syn_urdf.write_text(synthetic_urdf())
    syn_toml = Path(tmpdir.name) / "synthetic.loops.toml"
    syn_toml.write_text(SYNTHETIC_TOML)
    specs.append(dict(label="synthetic tree (cont., unaligned)", urdf=syn_urdf, loops_path=syn_toml))
    specs.append(dict(label="synthetic, j2 locked + payload", urdf=syn_urdf, loops_path=syn_toml,
                      locked={"j2": 0.8}, payloads=[("l2g", 2.0, [0.1, 0.2, -0.1], np.diag([0.01, 0.02, 0.03]))]))
    own = own_models(Path(args.models))
    for label, urdf, loops in own:
        specs.append(dict(label=label, urdf=urdf, loops_path=loops))

    t_start = time.perf_counter()
    cols = ["tau", "M", "dtau_dq", "dtau_dv", "fext", "frames", "phi", "J_phi", "phi(0)", "id_res"]
    print(f"relative errors vs Pinocchio {__import__('pinocchio').__version__}, {args.cases} random states, "
          f"tol {TOL:g}")
    print(f"{'model':40s} {'nq':>3s} {'rows':>4s} " + " ".join(f"{c:>8s}" for c in cols) + "  build[s]")
    failed = []
    passed = 0
    full = None
    for spec in specs:
        try:
            label, model, err, times, dyn, ref = check_model(cases=args.cases, seed=args.seed, **spec)
        except Exception as exc:  # noqa: BLE001 - report and go on with the other models
            failed.append(f"{spec['label']}: {type(exc).__name__}: {exc}")
            print(f"{spec['label']:40s} ERROR {type(exc).__name__}: {exc}")
            continue
        if spec["label"] == "RH5v2 full":
            full = (dyn, ref)
        cells = []
        for c in cols:
            e = err.get(c)
            cells.append(f"{'-':>8s}" if e is None else f"{e:8.1e}")
            if e is not None and not e <= TOL:
                failed.append(f"{label}: {c} error {e:.3e} > {TOL:g}")
            elif e is not None:
                passed += 1
        nrows = dyn.loops.n_rows if dyn.loops else 0
        build = sum(v for k, v in times.items())
        print(f"{label:40s} {model.nq:3d} {nrows:4d} " + " ".join(cells) + f"  {build:6.2f}")
    if not own:
        print(f"{args.models}: no own models (*.urdf) -- not checked")
    if full is None:
        print("RH5v2 full model failed to load: no assembly check")
        print(f"symbolic_dynamics: {passed} passed, {len(failed) + 1} failed")
        return 1
    dyn, ref = full
    print("\nRH5v2 graph build times [s]: " + ", ".join(f"{k} {v:.3f}" for k, v in dyn.build_times.items()))
    print(f"RH5v2 SX instructions: rnea {dyn.rnea.n_instructions()}, phi_jac {dyn.phi_jac.n_instructions()}, "
          f"mass_matrix {dyn.mass_matrix.n_instructions()}")

    print("\nassembly (python_ref/assembly.py) vs NOTES.md actuator-length table, tol 0.05 mm:")
    rows, _ = check_assembly(dyn, ref, {j.name: j.origin_length for j in dyn.model.joints})
    for targets, text, status in rows:
        print(f"  {status:4s} {targets:22s} {text}")
        if status == "ok":
            passed += 1
        else:
            failed.append(f"assembly {targets}: {text}")
    cf_rows = check_closed_forms(Path(args.models))
    if cf_rows:
        print("\nassembly of own models vs python_ref/closed_forms.py, tol 1e-9:")
    for targets, text, status in cf_rows:
        print(f"  {status:4s} {targets:26s} {text}")
        if status == "ok":
            passed += 1
        else:
            failed.append(f"closed form {targets}: {text}")
    print(f"\ntotal time {time.perf_counter() - t_start:.1f} s")
    if failed:
        print("FAILED:\n  " + "\n  ".join(failed))
    print(f"symbolic_dynamics: {passed} passed, {len(failed)} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
