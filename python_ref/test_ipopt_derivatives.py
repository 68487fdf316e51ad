#!/usr/bin/env python3
"""Test of the structured NLP derivatives of python_ref/ocp/derivatives.py: the entry point is `main`.

For problems/hybrid_arm_lift.toml (full and tree) and a 4-interval RH5v2 version of
problems/rh5_lift_15kg.toml (full), at a seeded random point near the initial guess with random
multipliers, compares grad_f, jac_g and the triu Hessian of the Lagrangian that solve_ipopt.py
gives IPOPT with CasADi's own automatic derivatives of the same NLP (SX-expanded), and the scaled
versions (solve_ipopt._scaled) with the chain rule applied by hand. Tolerance 1e-10 relative to
max(1, max |reference|). Exits 1 on failure.

Run from the repository root: python python_ref/test_ipopt_derivatives.py [--skip-rh5]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import casadi as ca
import numpy as np

from ocp.derivatives import structured_derivatives
from ocp.problem import read_problem
from ocp.setup import build_ocp
from ocp.transcription import Transcription
from solve_ipopt import _scaled, variable_scale

ROOT = Path(__file__).resolve().parent.parent
TOL = 1e-10


def rel(a, b) -> float:
    a, b = np.array(ca.densify(a)), np.array(ca.densify(b))
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b))))) if b.size else 0.0


def check(label: str, problem, results: list) -> None:
    tr = Transcription(build_ocp(problem))
    rng = np.random.default_rng(7)
    nx, ng = tr.nw * tr.N, tr.ng * tr.N
    x = tr.pack(tr.initial_guess()) + 0.05 * rng.standard_normal(nx)
    lam_g = rng.standard_normal(ng)
    lam_f = 0.7
    der = structured_derivatives(tr)
    nlp = tr.nlp()
    auto = ca.nlpsol("auto", "ipopt", nlp, {"expand": True})
    ref = {"grad_f": auto.get_function("nlp_grad_f")(x, []), "jac_g": auto.get_function("nlp_jac_g")(x, []),
           "hess_lag": auto.get_function("nlp_hess_l")(x, [], lam_f, lam_g)}
    got = {"grad_f": der["grad_f"](x, []), "jac_g": der["jac_g"](x, []),
           "hess_lag": der["hess_lag"](x, [], lam_f, lam_g)}
    for name in ("grad_f", "jac_g"):
        for i, what in enumerate(("value", "derivative")):
            results.append((f"{label}: {name} {what}", rel(got[name][i], ref[name][i])))
    results.append((f"{label}: hess_lag (triu)", rel(got["hess_lag"], ca.triu(ref["hess_lag"]))))
    # scaled NLP: w = D w_s
    D = variable_scale(tr, "limits", "limits", 2.0)  # per-actuator effort bounds: a non-uniform D
    _, sc = _scaled(der, nlp, D)
    xs = x / D
    Dm = np.diag(D)
    H = np.array(ca.densify(ref["hess_lag"]))
    H = np.triu(H) + np.triu(H, 1).T
    results.append((f"{label}: scaled grad_f", rel(sc["grad_f"](xs, [])[1], D * np.array(ref["grad_f"][1]).ravel())))
    results.append((f"{label}: scaled jac_g", rel(sc["jac_g"](xs, [])[1], np.array(ca.densify(ref["jac_g"][1])) @ Dm)))
    results.append((f"{label}: scaled hess_lag", rel(sc["hess_lag"](xs, [], lam_f, lam_g), np.triu(Dm @ H @ Dm))))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-rh5", action="store_true")
    ap.add_argument("--model-dir", default=str(ROOT.parent / "shared" / "models" / "rh5v2"))
    args = ap.parse_args(argv)
    results: list = []
    arm = ROOT / "problems" / "hybrid_arm_lift.toml"
    for variant in ("full", "tree"):
        p = read_problem(arm, variant=variant)
        check(f"hybrid_arm_lift {variant} N=8", dataclasses.replace(p, intervals=8), results)
    if not args.skip_rh5:
        p = read_problem(ROOT / "problems" / "rh5_lift_15kg.toml", args.model_dir)
        check("rh5_lift_15kg full N=3", dataclasses.replace(p, intervals=3), results)
    bad = 0
    for label, err in results:
        ok = err <= TOL
        bad += not ok
        print(f"{'PASS' if ok else 'FAIL'}  {label:45s} {err:.2e}")
    print(f"{len(results) - bad} passed, {bad} failed (tolerance {TOL:g})")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
