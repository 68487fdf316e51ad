"""hybrid_trajopt.Model against Pinocchio on RH5v2, with the loops, locks and payloads of the
RH5 lift problem (the Pinocchio model is built by python_ref/certify.py's PinModel, which uses
Pinocchio only)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import hybrid_trajopt as ht
from certify import PinModel, read_loops
from conftest import ARM, RH5, RH5V2_DIR

TOL = 1e-9


def rel(a, b) -> float:
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / max(1.0, np.abs(b).max()))


@pytest.fixture(scope="module")
def rh5():
    problem = ht.Problem.from_file(RH5, model_dir=RH5V2_DIR)
    model = problem.model
    spec = {
        "urdf": str(RH5V2_DIR / "RH5v2.urdf"),
        "locked_joints": model.locked_joints,
        "payloads": problem.payloads,
        "gravity": list(model.gravity),
    }
    return problem, model, PinModel(spec, model.joint_names)


def states(problem, model, n=5, seed=1):
    """The assembled start plus random perturbations, with random velocities and accelerations."""
    rng = np.random.default_rng(seed)
    for k in range(n):
        q = problem.q0 + (0.0 if k == 0 else 0.2) * rng.standard_normal(model.nv)
        yield q, rng.standard_normal(model.nv), rng.standard_normal(model.nv)


def test_the_problem_model_is_rh5_with_locks_and_payloads(rh5):
    problem, model, pm = rh5
    assert model.nv == 55 and len(model.constraint_names) == 30
    assert all(name.startswith("Head") for name in model.locked_joints)
    assert sum(p["mass"] for p in problem.payloads) == 15.0
    assert pm.model.nv == model.nv  # Pinocchio's reduced model has the same joints


def test_rnea_and_crba_agree_with_pinocchio(rh5):
    problem, model, pm = rh5
    for q, v, a in states(problem, model):
        assert rel(model.rnea(q, v, a), pm.rnea(q, v, a)) <= TOL
        m_pin = pin.crba(pm.model, pm.data, pm.q(q))
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        assert rel(model.crba(q), m_pin[np.ix_(pm.iv, pm.iv)]) <= TOL


def test_rnea_derivatives_agree_with_pinocchio(rh5):
    problem, model, pm = rh5
    for q, v, a in states(problem, model, n=3):
        dq, dv = model.rnea_derivatives(q, v, a)
        dq_pin, dv_pin, _ = pin.computeRNEADerivatives(pm.model, pm.data, pm.q(q), pm.tangent(v), pm.tangent(a))
        assert rel(dq, dq_pin[np.ix_(pm.iv, pm.iv)]) <= TOL
        assert rel(dv, dv_pin[np.ix_(pm.iv, pm.iv)]) <= TOL


def test_frame_placements_agree_with_pinocchio(rh5):
    problem, model, pm = rh5
    frames = ["GLBase_Link", "GRBase_Link", "ALElbow_Link", "BodyPitch_Link", "LLAnkleRoll_Link"]
    frames = [f for f in frames if f in model.frame_names] + model.frame_names[::7]
    for q, _, _ in states(problem, model, n=3):
        pin.framesForwardKinematics(pm.model, pm.data, pm.q(q))
        for f in frames:
            ours = model.frame_placement(q, f)
            theirs = pm.data.oMf[pm.frame_id(f)].homogeneous
            assert np.abs(ours - theirs).max() <= TOL, f


def test_loop_residual_and_jacobian_agree_with_pinocchio(rh5):
    problem, model, pm = rh5
    loops, _ = read_loops(str(RH5V2_DIR / "submechanisms.yml"))
    rows = [r for lp in loops for r in lp["rows"]]
    order = [rows.index(n) for n in model.constraint_names]
    for q, _, _ in states(problem, model, n=3):
        phi, jac = pm.loop_residual(q, loops, jacobian=True)
        assert np.abs(model.loop_residual(q) - phi[order]).max() <= TOL
        assert rel(model.loop_jacobian(q), jac[order]) <= TOL
    # The assembled start closes every loop.
    assert np.abs(model.loop_residual(problem.q0)).max() <= 1e-12


def test_assembly_and_actuation_map():
    problem = ht.Problem.from_file(ARM)
    model = problem.model
    start = {"shoulder_pitch": -0.4, "elbow": -0.5}
    q = model.assemble(start)
    assert np.abs(model.loop_residual(q)).max() <= 1e-12
    assert np.abs(q - problem.q0).max() <= 1e-12  # the problem's start is this assembly
    m = model.actuator_map(q)
    ni, na = len(model.independent_names), len(model.actuator_names)
    assert m.g.shape == (model.nv, ni) and m.g_act.shape == (na, ni)
    # Loop closure to first order: J_c G = 0; G_A is the actuator rows of G.
    assert np.abs(model.loop_jacobian(q) @ m.g).max() <= 1e-10
    act = [model.joint_names.index(n) for n in model.actuator_names]
    assert np.array_equal(m.g_act, m.g[act])
    # Inverse statics inverts virtual work.
    tau_i = np.linspace(-3.0, 5.0, ni)
    u = m.actuator_efforts(tau_i)
    assert np.abs(m.independent_efforts(u) - tau_i).max() <= 1e-9
    # Finite differences of the assembly along an independent joint give G's column.
    h = 1e-6
    dq = (model.assemble({**start, "elbow": -0.5 + h}) - model.assemble({**start, "elbow": -0.5 - h})) / (2 * h)
    col = model.independent_names.index("elbow")
    assert np.abs(dq - m.g[:, col]).max() <= 1e-6
    assert model.as_dict(q)["elbow"] == -0.5 and model.vector({"elbow": -0.5})[model.joint_names.index("elbow")] == -0.5
