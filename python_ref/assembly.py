"""Loop assembly by damped least-norm Newton with continuation: the entry point here is `assemble`.

Given values of some joints (normally the independent ones), find the remaining ("free") joints such
that every loop residual phi(q) (m, see hybrid/symbolic.py) vanishes. Independent joints are moved
from their start values to the targets in `steps` equal increments (continuation, which tracks the
assembly branch of q = 0); at each increment a Levenberg-Marquardt / least-norm Newton iteration
    dq_free = -J_f^T (J_f J_f^T + mu I)^-1 phi,   J_f = d phi / d q_free,
with a backtracking line search on |phi|, runs until max|phi| <= tol. Failure raises
`AssemblyError` naming the constraint row with the largest residual.

This is the independent Python reference for the Rust assembly.

CLI: python python_ref/assembly.py URDF LOOPS [--set JOINT=VALUE ...] [--steps N]
prints the assembled value of every joint that moved.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

import numpy as np

from hybrid import Dynamics, load_robot


class AssemblyError(RuntimeError):
    """The loops could not be closed (message names the worst constraint row and its residual)."""


@dataclass
class AssemblyResult:
    """Assembled configuration `q` (model order), final max |phi| (m), total Newton iterations."""

    q: np.ndarray
    residual: float
    iterations: int


def _newton(dyn: Dynamics, q: np.ndarray, free: np.ndarray, tol: float, max_iter: int, mu: float):
    phi, jac = (np.array(x) for x in dyn.phi_jac(q))
    phi = phi.ravel()
    it = 0
    while np.max(np.abs(phi)) > tol:
        if it >= max_iter:
            break
        jf = jac[:, free]
        lhs = jf @ jf.T + mu * np.eye(len(phi))
        step = -jf.T @ np.linalg.solve(lhs, phi)
        norm0 = np.linalg.norm(phi)
        t = 1.0
        while True:
            q_try = q.copy()
            q_try[free] += t * step
            phi_t, jac_t = (np.array(x) for x in dyn.phi_jac(q_try))
            phi_t = phi_t.ravel()
            if np.linalg.norm(phi_t) < norm0 or t < 1e-8:
                break
            t *= 0.5
        q, phi, jac = q_try, phi_t, jac_t
        it += 1
    return q, phi, it


def assemble(
    dyn: Dynamics,
    targets: dict[str, float],
    free: list[str] | None = None,
    q_start: np.ndarray | None = None,
    steps: int = 20,
    tol: float = 1e-12,
    max_iter: int = 50,
    mu: float = 1e-12,
) -> AssemblyResult:
    """Close the loops of `dyn` with the joints in `targets` (name -> rad or m) set to their values.

    `free`: joints Newton may move (default: every joint that is not independent in the loop file
    and not in `targets`). `q_start` (default zeros, the assembled URDF configuration) must be
    assembled; the targets are reached from it by continuation in `steps` increments.
    """
    model = dyn.model
    if dyn.loops is None:
        raise AssemblyError("assemble: the model has no loop description")
    if free is None:
        indep = set(dyn.loops.independent_joints(model))
        free = [n for n in model.joint_names if n not in indep and n not in targets]
    overlap = sorted(set(free) & set(targets))
    if overlap:
        raise AssemblyError(f"assemble: joints both free and given a target: {overlap}")
    free_idx = np.array([model.index(n) for n in free], dtype=int)
    tgt_idx = np.array([model.index(n) for n in targets], dtype=int)
    tgt_val = np.array([float(v) for v in targets.values()])
    q = np.zeros(model.nq) if q_start is None else np.array(q_start, dtype=float).reshape(model.nq)
    start_val = q[tgt_idx].copy() if len(tgt_idx) else np.zeros(0)
    total = 0
    phi = np.zeros(0)
    for k in range(1, steps + 1):
        if len(tgt_idx):
            q[tgt_idx] = start_val + (k / steps) * (tgt_val - start_val)
        q, phi, it = _newton(dyn, q, free_idx, tol, max_iter, mu)
        total += it
        if phi.size and np.max(np.abs(phi)) > tol:
            worst = int(np.argmax(np.abs(phi)))
            raise AssemblyError(
                f"assemble: loops do not close at continuation step {k}/{steps}: row"
                f" '{dyn.row_names[worst]}' residual {phi[worst]:.3e} m after {it} Newton iterations"
                f" (tol {tol:g})"
            )
    return AssemblyResult(q, float(np.max(np.abs(phi))) if phi.size else 0.0, total)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("urdf")
    ap.add_argument("loops")
    ap.add_argument("--set", action="append", default=[], metavar="JOINT=VALUE")
    ap.add_argument("--steps", type=int, default=20)
    args = ap.parse_args(argv)
    targets = {}
    for item in args.set:
        name, _, val = item.partition("=")
        targets[name] = float(val)
    dyn = load_robot(args.urdf, args.loops)
    res = assemble(dyn, targets, steps=args.steps)
    print(f"max |phi| = {res.residual:.3e} m after {res.iterations} Newton iterations")
    for name, val in dyn.model.as_dict(res.q).items():
        if abs(val) > 0.0:
            print(f"{name:24s} {val: .9f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
