#!/usr/bin/env python3
"""Solve a lift-OCP problem file with IPOPT (CasADi): the reference for `sqp-solve solve`.

The entry point here is `main`. It reads the same TOML problem file as `sqp-solve`
(README.md, "The OCP"), builds the same transcription (python_ref/ocp/: variables
[a_k, u_k, lambda_k, q_{k+1}, v_{k+1}] stage-wise, semi-implicit Euler, inverse-dynamics form with
our CasADi RNEA, loop closure at knots 1..N, the bounds and costs of section 3, the same initial
guess), solves it with IPOPT (exact Hessian by default, from per-stage SX derivatives; MUMPS;
limited-memory fallback if the exact-Hessian solve fails) and writes DIR/trajectory.json and
DIR/summary.json in the format of section 4. IPOPT works on u and lambda divided by the effort
bounds (as sqp-solve scales its QPs; the NLP is the same) and stops at tol = 1e-8 with the unscaled
complementarity also below tol (see --tol).

Usage (from the repository root, so that ${RH5V2_DIR} defaults to ../shared/models/rh5v2):
  python python_ref/solve_ipopt.py problems/hybrid_arm_lift.toml --out out/ipopt_arm
  python python_ref/solve_ipopt.py problems/rh5_lift_15kg.toml --variant tree --tree-limits lower --out out/t
Options: --hessian exact|limited-memory|gauss-newton|gn-exact, --guess-only, --intervals N,
--scale-u/--scale-lambda limits|NUMBER, --max-iter, --tol, --warm-start trajectory.json,
--model-dir DIR, --derivatives structured|casadi, --jit,
--ipopt KEY=VALUE (any IPOPT option). Exit status 0 if solved (or acceptable), 1 otherwise, 2 on
bad input.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import casadi as ca
import numpy as np

from ocp.derivatives import structured_derivatives
from ocp.evaluate import TrajectoryError, evaluate, load_trajectory
from ocp.output import write_outputs
from ocp.problem import ProblemError, read_problem
from ocp.setup import build_ocp
from ocp.transcription import Transcription
from ocp.warmstart import warm_start

IPOPT_STATUS = {
    "Solve_Succeeded": "solved", "Solved_To_Acceptable_Level": "acceptable",
    "Maximum_Iterations_Exceeded": "max_iterations", "Infeasible_Problem_Detected": "infeasible",
    "Maximum_CpuTime_Exceeded": "time_limit", "Maximum_WallTime_Exceeded": "time_limit",
    "Restoration_Failed": "restoration_failed", "Search_Direction_Becomes_Too_Small": "small_step",
    "Diverging_Iterates": "diverging", "Invalid_Number_Detected": "nan_detected",
    "Error_In_Step_Computation": "step_failed", "User_Requested_Stop": "stopped",
    "Not_Enough_Degrees_Of_Freedom": "too_few_degrees_of_freedom",
}


def _ipopt_value(text: str):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def limit_scales(tr: Transcription) -> tuple[np.ndarray, float]:
    """Per-actuator scales of u and one scale of lambda, as sqp-solve scales its QPs
    (src/ocp/transcription.rs, `variable_scales`): max(|lo|, |hi|) of each effort bound (the largest
    |u| of the initial guess where unbounded), at least 1; lambda by the largest of those."""
    ocp = tr.ocp
    guess = np.abs(np.asarray(tr.initial_guess()["u"], dtype=float)).max(axis=0) if tr.na else np.zeros(0)
    su = np.ones(tr.na)
    for i, n in enumerate(ocp.active):
        lo, hi = ocp.limits["effort"].get(n, (-np.inf, np.inf))
        m = max(abs(lo), abs(hi))
        su[i] = max(m if np.isfinite(m) else guess[i], 1.0)
    return su, float(max(su.max(initial=1.0), 1.0))


def variable_scale(tr: Transcription, scale_u="limits", scale_lambda="limits", scale_a: float = 1.0) -> np.ndarray:
    """Diagonal D of the change of variables w = D w_s that IPOPT works on (the same NLP; only
    IPOPT's regularization, barrier and scaling see the difference): u by `scale_u`, lambda by
    `scale_lambda`, a by `scale_a` (positive numbers; "limits" for u and lambda: `limit_scales`);
    q and v unscaled."""
    d = np.ones((tr.N, tr.nw))
    su, sl = limit_scales(tr)
    for key, val, auto in (("u", scale_u, su), ("lam", scale_lambda, sl), ("a", scale_a, None)):
        o0, o1 = tr.off[key]
        if val == "limits" and auto is not None:
            d[:, o0:o1] = auto
            continue
        val = float(val)
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"scale of {key} must be positive or 'limits', found {val}")
        d[:, o0:o1] = val
    return d.ravel()


def _scaled(fns: dict, nlp: dict, D: np.ndarray) -> tuple[dict, dict]:
    """NLP and derivative functions in the scaled variables w_s (w = D w_s)."""
    ws = ca.MX.sym("w_s", D.size)
    Dm = ca.DM(D)
    w = Dm * ws
    f = ca.Function("f", [nlp["x"]], [nlp["f"]])
    g = ca.Function("g", [nlp["x"]], [nlp["g"]])
    out = {"x": ws, "f": f(w), "g": g(w)}
    p = ca.MX.sym("p", 0, 1)
    scaled = {}
    if "grad_f" in fns:
        fv, gr = fns["grad_f"](w, p)
        scaled["grad_f"] = ca.Function("nlp_grad_f", [ws, p], [fv, Dm * gr], ["x", "p"], ["f", "grad_f_x"])
    if "jac_g" in fns:
        gv, jg = fns["jac_g"](w, p)
        scaled["jac_g"] = ca.Function("nlp_jac_g", [ws, p], [gv, ca.mtimes(jg, ca.diag(Dm))], ["x", "p"],
                                      ["g", "jac_g_x"])
    if "hess_lag" in fns:
        lf, lg = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp["g"].numel())
        h = fns["hess_lag"](w, p, lf, lg)
        scaled["hess_lag"] = ca.Function("nlp_hess_l", [ws, p, lf, lg], [ca.mtimes(ca.diag(Dm), ca.mtimes(h, ca.diag(Dm)))],
                                         ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return out, scaled


def solve_nlp(tr: Transcription, guess: dict, hessian: str = "exact", max_iter: int = 3000, tol: float = 1e-8,
              derivatives: str = "structured", jit: bool = False, extra: dict | None = None,
              print_level: int = 5, scaling: tuple = ("limits", "limits", 1.0),
              multipliers: dict | None = None) -> dict:
    """Solve the NLP of `tr` from `guess` (and, if given, `multipliers` lam_g, lam_x: IPOPT warm
    start). `hessian`: exact | limited-memory | gauss-newton. Returns w, lam_g, lam_x, status, raw
    status, iterations, times, statistics."""
    t0 = time.perf_counter()
    lbx, ubx, lbg, ubg = tr.bounds()
    x0 = tr.pack(guess)
    nlp = tr.nlp()
    D = variable_scale(tr, *scaling)
    scaled = bool(np.any(D != 1.0))
    opts = {"ipopt.linear_solver": "mumps", "ipopt.max_iter": max_iter, "ipopt.tol": tol,
            "ipopt.constr_viol_tol": 1e-10, "ipopt.compl_inf_tol": tol, "ipopt.print_level": print_level, "print_time": False,
            "ipopt.hessian_approximation": "limited-memory" if hessian == "limited-memory" else "exact",
            "ipopt.sb": "yes"}
    if derivatives == "structured":
        der = structured_derivatives(tr, jit=jit, hessian="gauss-newton" if hessian == "gauss-newton" else "exact")
        if hessian == "limited-memory":
            der.pop("hess_lag")
        if scaled:
            nlp, der = _scaled(der, nlp, D)
        opts.update(der)
    else:
        if scaled or hessian == "gauss-newton":
            raise ValueError("--scale-* and the Gauss-Newton Hessian need --derivatives structured")
        opts["expand"] = True
    args = {"x0": x0 / D, "lbx": lbx / D, "ubx": ubx / D, "lbg": lbg, "ubg": ubg}
    if multipliers is not None:
        opts.update({"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-8,
                     "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
                     "ipopt.warm_start_slack_bound_push": 1e-9})
        args["lam_g0"] = multipliers["lam_g"]
        args["lam_x0"] = multipliers["lam_x"] * D
    for k, v in (extra or {}).items():
        opts[f"ipopt.{k}"] = v
    solver = ca.nlpsol("ipopt_ocp", "ipopt", nlp, opts)
    build = time.perf_counter() - t0
    t1 = time.perf_counter()
    res = solver(**args)
    wall = time.perf_counter() - t1
    st = solver.stats()
    raw = str(st.get("return_status"))
    timing = {k: float(v) for k, v in st.items() if k.startswith("t_wall_") or k.startswith("t_proc_")}
    counts = {k: int(v) for k, v in st.items() if k.startswith("n_call_")}
    return {"w": D * np.array(res["x"]).ravel(), "lam_g": np.array(res["lam_g"]).ravel(),
            "lam_x": np.array(res["lam_x"]).ravel() / D, "scaling": list(scaling),
            "status": IPOPT_STATUS.get(raw, raw.lower()), "solver_status": raw,
            "iterations": int(st.get("iter_count", -1)), "wall_time_s": wall, "build_time_s": build,
            "objective_ipopt": float(res["f"]), "timing": timing, "counts": counts, "hessian": hessian,
            "solver": "ipopt", "options": {k: (v if isinstance(v, (int, float, str)) else str(type(v).__name__))
                                           for k, v in opts.items()}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problem")
    ap.add_argument("--out", required=True, help="output directory (trajectory.json, summary.json)")
    ap.add_argument("--variant", choices=["full", "tree"])
    ap.add_argument("--tree-limits", choices=["lower", "middle", "upper"])
    ap.add_argument("--intervals", type=int, help="number of intervals instead of the file's (same duration), "
                                                   "as `sqp-solve solve --intervals`")
    ap.add_argument("--model-dir", help="value of ${RH5V2_DIR} (default: $RH5V2_DIR, else ../shared/models/rh5v2)")
    ap.add_argument("--hessian", choices=["exact", "limited-memory", "gauss-newton", "gn-exact"], default="exact",
                    help="exact; limited-memory (IPOPT's L-BFGS); gauss-newton (cost residuals only); gn-exact: "
                         "a Gauss-Newton phase (--gn-tol, --gn-max-iter) then exact Newton warm-started with its "
                         "primal and dual solution")
    ap.add_argument("--gn-tol", type=float, default=1e-6)
    ap.add_argument("--gn-max-iter", type=int, default=500)
    ap.add_argument("--no-fallback", action="store_true",
                    help="do not retry with a limited-memory Hessian when the exact-Hessian solve fails")
    ap.add_argument("--max-iter", type=int, default=3000)
    ap.add_argument("--tol", type=float, default=1e-8,
                    help="IPOPT tol (scaled NLP error) and compl_inf_tol (unscaled complementarity): IPOPT's "
                         "gradient-based scaling divides the objective by ~165 on hybrid_arm_lift, so tol alone "
                         "leaves a barrier error of ~1e-6 relative in the objective")
    ap.add_argument("--warm-start", metavar="TRAJECTORY_JSON")
    ap.add_argument("--guess-only", action="store_true",
                    help="write the initial guess (status initial_guess) without solving: compare it with "
                         "`sqp-solve solve --max-iter 0` to check both start from the same point")
    ap.add_argument("--derivatives", choices=["structured", "casadi"], default="structured",
                    help="per-stage SX derivatives scattered into the NLP (fast build) or CasADi's own on the "
                         "SX-expanded NLP (minutes to build for RH5v2)")
    ap.add_argument("--jit", action="store_true", help="compile the stage derivative functions with gcc (slow build)")
    ap.add_argument("--ipopt", action="append", default=[], metavar="KEY=VALUE", help="extra IPOPT option")
    ap.add_argument("--print-level", type=int, default=5)
    def scale(text):
        return text if text == "limits" else float(text)

    ap.add_argument("--scale-u", type=scale, default="limits",
                    help="IPOPT works on u / SCALE_U: a number, or 'limits' (default): each actuator by its "
                         "effort bound, as sqp-solve scales its QPs")
    ap.add_argument("--scale-lambda", type=scale, default="limits",
                    help="IPOPT works on lambda / SCALE_LAMBDA: a number, or 'limits' (default): the largest "
                         "effort bound")
    ap.add_argument("--scale-a", type=float, default=1.0, help="IPOPT works on a / SCALE_A")
    args = ap.parse_args(argv)
    extra = {}
    for item in args.ipopt:
        k, sep, v = item.partition("=")
        if not sep:
            print(f"error: --ipopt expects KEY=VALUE, found '{item}'", file=sys.stderr)
            return 2
        extra[k] = _ipopt_value(v)
    t0 = time.perf_counter()
    try:
        problem = read_problem(args.problem, args.model_dir, args.variant, args.tree_limits)
        if args.intervals is not None:
            if args.intervals < 1:
                raise ValueError(f"--intervals: expected a positive integer, found {args.intervals}")
            problem = dataclasses.replace(problem, intervals=args.intervals)
        ocp = build_ocp(problem)
        tr = Transcription(ocp)
        if args.warm_start:
            guess, matched = warm_start(tr, load_trajectory(args.warm_start))
            print(f"warm start from {args.warm_start}: matched {matched}")
        else:
            guess = tr.initial_guess()
    except (ProblemError, TrajectoryError, ValueError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    setup_time = time.perf_counter() - t0
    print(f"{problem.name} [{ocp.variant}{' ' + problem.tree_limits if ocp.variant == 'tree' else ''}]: "
          f"nv = {ocp.nv}, n_A = {ocp.na}, n_c = {ocp.nc}, N = {tr.N}, {tr.nw * tr.N} variables, "
          f"{tr.ng * tr.N} constraints; start assembled to {ocp.assembly_residual:.1e} m; setup {setup_time:.2f} s")
    attempts = []
    scaling = (args.scale_u, args.scale_lambda, args.scale_a)
    keys = ("solver", "hessian", "status", "solver_status", "iterations", "wall_time_s", "objective_ipopt")

    # IPOPT's max_wall_time bounds each phase; it is the budget of all phases together here
    # (gn-exact and the limited-memory fallback run up to three), so a bench cap bounds the run.
    budget = extra.get("max_wall_time")

    def phase(hessian, start, multipliers=None, max_iter=args.max_iter, tol=args.tol):
        options = dict(extra)
        if budget is not None:
            options["max_wall_time"] = max(1.0, float(budget) - sum(a["wall_time_s"] for a in attempts))
        r = solve_nlp(tr, start, hessian, max_iter, tol, args.derivatives, args.jit, options, args.print_level,
                      scaling, multipliers)
        attempts.append({k: r[k] for k in keys})
        return r

    if args.guess_only:
        res = {"w": tr.pack(guess), "solver": "none", "status": "initial_guess", "solver_status": "not solved",
               "build_time_s": 0.0, "objective_ipopt": float("nan"), "timing": {}, "counts": {}, "options": {}}
    elif args.hessian == "gn-exact":
        res = phase("gauss-newton", guess, max_iter=args.gn_max_iter, tol=args.gn_tol)
        print(f"Gauss-Newton phase: {res['status']} after {res['iterations']} iterations, objective "
              f"{res['objective_ipopt']:.10g}; exact-Hessian phase from there")
        if res["status"] != "time_limit":
            res = phase("exact", tr.unpack(res["w"]), {"lam_g": res["lam_g"], "lam_x": res["lam_x"]})
    else:
        res = phase(args.hessian, guess)
    if res["status"] not in ("solved", "acceptable", "time_limit") and args.hessian in ("exact", "gn-exact") \
            and not args.no_fallback and not args.guess_only:
        print(f"exact-Hessian solve ended with '{res['status']}': retrying with a limited-memory Hessian "
              f"from its last iterate")
        res = phase("limited-memory", tr.unpack(res["w"]))
    res["iterations"] = sum(a["iterations"] for a in attempts)
    res["wall_time_s"] = sum(a["wall_time_s"] for a in attempts)
    traj = tr.unpack(res["w"])
    report = evaluate(tr, traj)
    summary = {"problem": problem.name, "problem_file": problem.path, "variant": ocp.variant,
               "tree_limits": problem.tree_limits if ocp.variant == "tree" else None,
               "solver": res["solver"], "status": res["status"], "iterations": res["iterations"],
               "wall_time_s": res["wall_time_s"], "build_time_s": res["build_time_s"] + setup_time,
               "initial_guess": args.warm_start or "default",
               "solver_statistics": {"solver_status": res["solver_status"], "hessian": args.hessian,
                                     "derivatives": args.derivatives, "scaling": {"u": scaling[0], "lambda": scaling[1], "a": scaling[2]}, "objective_solver": res["objective_ipopt"],
                                     "attempts": attempts, "n_variables": tr.nw * tr.N,
                                     "n_constraints": tr.ng * tr.N, "timing": res["timing"],
                                     "counts": res["counts"], "options": res["options"],
                                     "casadi": ca.__version__}}
    tp, sp = write_outputs(args.out, tr, traj, report, summary)
    cv = report["constraint_violation"]
    print(f"status {res['status']} ({res['solver_status']}), {res['iterations']} iterations, "
          f"{res['wall_time_s']:.2f} s solve, objective {report['objective']:.10g}")
    print(f"violations: dynamics {cv['dynamics']:.2e} ({cv['dynamics_relative']:.1e} rel), integration "
          f"{cv['integration']:.2e}, loop {cv['loop']:.2e} m, bounds {cv['bounds_relative']:.1e} rel")
    print("tracking error: " + ", ".join(f"{k} {1e3 * v:.3f} mm" for k, v in report["tracking_error"].items()))
    print(f"wrote {tp} and {sp}")
    return 0 if res["status"] in ("solved", "acceptable") or args.guess_only else 1


if __name__ == "__main__":
    sys.exit(main())
