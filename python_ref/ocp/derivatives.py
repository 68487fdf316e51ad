"""Structured exact derivatives of the transcription for IPOPT: the entry point here is `structured_derivatives`.

CasADi's automatic `hess_lag` of the SX-expanded NLP of RH5v2 (120 stages x 19k operations) takes
about 5 minutes to build. The NLP is a sum of stage terms, so we differentiate ONE stage instead:
stage k depends on z_k = [q_k, v_k, a_k, u_k, lambda_k, q_{k+1}, v_{k+1}], and we build once
  jac(z)          d g_stage / d z                               (sparse, ng x nz)
  grad(z)         d l_stage / d z
  hess(z, s, mu)  triu of d^2 (s l_stage + mu^T g_stage) / d z^2
(SX, exact), map them over the N stages and scatter-add their nonzeros into the global sparse
matrices with constant 0/1 matrices (q_k, v_k are shared by stages k-1 and k; for k = 0 they are
the fixed start, so their columns are dropped). The terminal cost adds its block at q_N, v_N.
The z -> NLP index map is increasing, so a triu stage block lands in the global triu.
The results equal CasADi's own derivatives of `Transcription.nlp` (python_ref/test_ipopt_derivatives.py).
"""

from __future__ import annotations

import casadi as ca

from .transcription import Transcription


def _scatter(targets: list[int], n_out: int) -> ca.DM:
    """0/1 matrix S (n_out x len(targets)) with S[targets[e], e] = 1 (entries with target < 0 dropped)."""
    cols = [e for e, t in enumerate(targets) if t >= 0]
    rows = [targets[e] for e in cols]
    return ca.DM.triplet(rows, cols, ca.DM.ones(len(cols)), n_out, len(targets))


def _nz_positions(sp: ca.Sparsity) -> dict:
    rows, cols = sp.get_triplet()
    return {(r, c): k for k, (r, c) in enumerate(zip(rows, cols))}


def structured_derivatives(tr: Transcription, parallel: str = "serial", jit: bool = False,
                           hessian: str = "exact") -> dict:
    """Functions grad_f (x, p) -> (f, grad), jac_g (x, p) -> (g, jac), hess_lag (x, p, lam_f,
    lam_g) -> triu Hessian, in the form nlpsol's options `grad_f`, `jac_g`, `hess_lag` expect.

    hessian = "exact": the Hessian of the Lagrangian; "gauss-newton": lam_f * sum J_r^T J_r of
    the least-squares cost residuals only (positive semidefinite; constraint curvature and the
    tracking residual curvature left out)."""
    nv, nw, ng, N = tr.nv, tr.nw, tr.ng, tr.N
    nx = nw * N
    sizes = [("q", nv), ("v", nv), ("a", nv), ("u", tr.na), ("lam", tr.nc), ("qn", nv), ("vn", nv)]
    nz = sum(n for _, n in sizes)
    z = ca.SX.sym("z", nz)
    parts, o = {}, 0
    for key, n in sizes:
        parts[key] = z[o:o + n]
        o += n
    g, l = tr.stage(parts["q"], parts["v"], parts["a"], parts["u"], parts["lam"], parts["qn"], parts["vn"])
    sig = ca.SX.sym("sigma")
    mu = ca.SX.sym("mu", ng)
    jac = ca.jacobian(g, z)
    grad = ca.gradient(l, z)
    if hessian == "exact":
        hess = ca.triu(ca.hessian(sig * l + ca.dot(mu, g), z)[0])
    elif hessian == "gauss-newton":
        jr = ca.jacobian(tr.stage_residual(parts["q"], parts["v"], parts["u"]), z)
        hess = ca.triu(sig * ca.mtimes(jr.T, jr))
    else:
        raise ValueError(f"unknown Hessian '{hessian}' (exact or gauss-newton)")
    fopts = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O1"]}} if jit else {}
    f_jac = ca.Function("stage_jac", [z], [g, l, jac.nz[:]], fopts)
    f_grad = ca.Function("stage_grad", [z], [l, grad], fopts)
    f_hess = ca.Function("stage_hess", [z, sig, mu], [hess.nz[:]], fopts)
    qT, vT = ca.SX.sym("qT", nv), ca.SX.sym("vT", nv)
    zT = ca.vertcat(qT, vT)
    lT = tr.terminal(qT, vT)
    if hessian == "exact":
        hT = ca.triu(ca.hessian(sig * lT, zT)[0])
    else:
        jrT = ca.jacobian(tr.terminal_residual(qT, vT), zT)
        hT = ca.triu(sig * ca.mtimes(jrT.T, jrT))
    f_gT = ca.Function("term_grad", [zT], [lT, ca.gradient(lT, zT)])
    f_hT = ca.Function("term_hess", [zT, sig], [hT.nz[:]])

    # global index of each z entry, per stage
    off = tr.off

    def zmap(k: int) -> list[int]:
        idx = []
        for key, n in sizes:
            if key in ("q", "v"):
                base = (k - 1) * nw + off[key][0] if k > 0 else None
                idx += [base + i if base is not None else -1 for i in range(n)]
            else:
                src = {"qn": "q", "vn": "v"}.get(key, key)
                idx += [k * nw + off[src][0] + i for i in range(n)]
        return idx

    zmaps = [zmap(k) for k in range(N)]
    zmapT = [(N - 1) * nw + off["q"][0] + i for i in range(nv)] + [(N - 1) * nw + off["v"][0] + i for i in range(nv)]

    # Jacobian: stage rows are disjoint
    jr, jc = jac.sparsity().get_triplet()
    trip = [], []
    for k in range(N):
        for r, c in zip(jr, jc):
            gc = zmaps[k][c]
            if gc >= 0:
                trip[0].append(k * ng + r)
                trip[1].append(gc)
    sp_jac = ca.Sparsity.triplet(ng * N, nx, trip[0], trip[1])
    pos = _nz_positions(sp_jac)
    tgt = []
    for k in range(N):
        for r, c in zip(jr, jc):
            gc = zmaps[k][c]
            tgt.append(pos[(k * ng + r, gc)] if gc >= 0 else -1)
    s_jac = _scatter(tgt, sp_jac.nnz())
    # gradient
    s_grad = _scatter([i for k in range(N) for i in zmaps[k]], nx)
    s_gradT = _scatter(zmapT, nx)
    # Hessian
    hr, hc = hess.sparsity().get_triplet()
    htr, htc = hT.sparsity().get_triplet()
    pairs = set()
    for k in range(N):
        for r, c in zip(hr, hc):
            a, b = zmaps[k][r], zmaps[k][c]
            if a >= 0 and b >= 0:
                pairs.add((a, b))
    for r, c in zip(htr, htc):
        pairs.add((zmapT[r], zmapT[c]))
    pr = [p[0] for p in pairs]
    pc = [p[1] for p in pairs]
    sp_hess = ca.Sparsity.triplet(nx, nx, pr, pc)
    assert sp_hess.is_triu()
    pos = _nz_positions(sp_hess)
    tgt = []
    for k in range(N):
        for r, c in zip(hr, hc):
            a, b = zmaps[k][r], zmaps[k][c]
            tgt.append(pos[(a, b)] if a >= 0 and b >= 0 else -1)
    s_hess = _scatter(tgt, sp_hess.nnz())
    s_hessT = _scatter([pos[(zmapT[r], zmapT[c])] for r, c in zip(htr, htc)], sp_hess.nnz())

    # MX assembly
    x = ca.MX.sym("x", nx)
    p = ca.MX.sym("p", 0, 1)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ng * N)
    s = tr.split(x)
    q0, v0 = ca.DM(tr.ocp.q0), ca.DM(tr.ocp.v0)
    Z = ca.vertcat(ca.horzcat(q0, s["q"][:, : N - 1]), ca.horzcat(v0, s["v"][:, : N - 1]),
                   s["a"], s["u"], s["lam"], s["q"], s["v"])
    ZT = ca.vertcat(s["q"][:, N - 1], s["v"][:, N - 1])
    gmat, lrow, jnz = f_jac.map(N, parallel)(Z)
    lT_val, gT_val = f_gT(ZT)
    lval, gr = f_grad.map(N, parallel)(Z)
    f_val = ca.sum2(lval) + lT_val
    grad_f = ca.Function("nlp_grad_f", [x, p], [f_val, ca.mtimes(s_grad, ca.vec(gr)) + ca.mtimes(s_gradT, gT_val)],
                         ["x", "p"], ["f", "grad_f_x"])
    jac_g = ca.Function("nlp_jac_g", [x, p], [ca.vec(gmat), ca.MX(sp_jac, ca.mtimes(s_jac, ca.vec(jnz)))],
                        ["x", "p"], ["g", "jac_g_x"])
    MU = ca.reshape(lam_g, ng, N)
    hnz = f_hess.map(N, parallel)(Z, ca.repmat(lam_f, 1, N), MU)
    hval = ca.mtimes(s_hess, ca.vec(hnz)) + ca.mtimes(s_hessT, f_hT(ZT, lam_f))
    hess_lag = ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [ca.MX(sp_hess, hval)],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return {"grad_f": grad_f, "jac_g": jac_g, "hess_lag": hess_lag}
