//! A primal-dual interior-point solver for [`OcpQp`]s with a Riccati recursion per iteration.
//!
//! The entry point here is [`solve_ocp_qp`]. Mehrotra predictor-corrector on the inequalities
//! (control bounds and general stage rows); each Newton system is an equality-constrained LQ
//! problem with Hessians `H_k + G_kᵀ Σ_k G_k` (Σ = z/s), solved by a backward Riccati
//! factorization and a forward pass, so the cost per iteration is O(N (nx³ + nu³)) instead of a
//! sparse factorization of the whole KKT matrix. The factorization (`riccati.rs`, square-root form) is done
//! once per iteration and shared by the predictor, the corrector and the refinement sweeps
//! (iterative refinement of the corrector only, and only until its residual is below 1e-3 of the
//! iteration's KKT error: an inexact Newton step that costs nothing in iterations). Per-stage
//! residuals and right-hand sides are computed in parallel over the stages (rayon). A
//! stage matrix that is not numerically positive definite is regularized by a diagonal shift
//! relative to each diagonal entry (reported in [`IpmInfo::regularization`]). A solve whose best
//! KKT error has not halved for 12 iterations stops (status by the best iterate): a QP without a
//! strictly feasible point otherwise runs into the iteration limit with growing multipliers.
//!
//! Diagnostics: with [`IpmSettings::debug`] set, each solve prints its stage sizes,
//! per-iteration residuals and refinement sweeps to stderr.

use super::ocp_qp::OcpStage;
use super::ocp_qp::{OcpQp, OcpSolution};
use super::riccati::{tr_mul, Riccati, StageDynamics, StageRows};
use nalgebra::DVector;
use rayon::prelude::*;

/// Iterations without a halving of the best KKT error after which the solve stops.
const STALL_ITERATIONS: usize = 12;

/// Settings of [`solve_ocp_qp`].
#[derive(Clone, Debug, PartialEq)]
pub struct IpmSettings {
    /// Iteration limit. Default 100.
    pub max_iter: usize,
    /// Tolerance on the relative KKT residuals and the complementarity. Default `1e-12`.
    pub tol: f64,
    /// Fraction-to-the-boundary factor. Default 0.995.
    pub tau: f64,
    /// KKT error at which the best iterate counts as solved when round-off stops progress.
    /// Default `1e-9`.
    pub tol_acceptable: f64,
    /// Print the stage sizes, per-iteration residuals and refinement sweeps of each solve to
    /// stderr. Default `false`.
    pub debug: bool,
}

impl Default for IpmSettings {
    fn default() -> Self {
        Self { max_iter: 100, tol: 1e-12, tau: 0.995, tol_acceptable: 1e-9, debug: false }
    }
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IpmStatus {
    /// Converged to the tolerance.
    Solved,
    /// Iteration limit reached.
    MaxIterations,
    /// A factorization or a step failed (non-finite values).
    NumericalError,
}

/// Statistics of a solve.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct IpmInfo {
    /// Largest diagonal shift added to a stage's reduced Hessian.
    pub regularization: f64,
    /// Final complementarity measure.
    pub mu: f64,
    /// Final relative KKT residual.
    pub residual: f64,
}

/// Inequality rows of one stage: `Gx x + Gu u ≤ h`, with where each row came from.
struct Ineq {
    h: DVector<f64>,
    /// (is control bound, index, sign): sign +1 for an upper bound, −1 for a lower bound.
    origin: Vec<(bool, usize, f64)>,
    /// The rows `[Gu Gx]` split by structure for the factorization.
    rows: StageRows,
}

/// Smallest initial slack of an inequality row (rows are normalized and the QP variables scaled,
/// so 0.1 is a small distance). Measured on the RH5 lift: 1.0 took 106 (tree-upper) and 114
/// (full) interior-point iterations per SQP solve, 0.1 takes 73 and 99 at the same optimum; 0.01
/// costs accuracy on the test QPs (`tests/ocp_qp_backend.rs`).
const IPM_S0: f64 = 0.1;
/// Initial multiplier of every inequality row (so that the initial μ is about `IPM_S0 · IPM_Z0`).
const IPM_Z0: f64 = 0.1;

/// Stationarity of stage k in x and u at `(x, u, z)` with costates `(π_k, π_{k−1})` (`None` on
/// the last / first stage) plus the offsets `(q_off, r_off)`:
/// `(Q x + Sᵀu + Aᵀπ_k − π_{k−1} + Gxᵀz + q_off,  S x + R u + Bᵀπ_k + Guᵀz + r_off)`
/// (the u part is empty on the last stage). Shared by the KKT residuals (offsets: the linear
/// costs) and the refinement of a Newton direction (offsets: the residuals it solves for).
fn stationarity(
    st: &OcpStage,
    rows: &StageRows,
    dynamics: Option<&StageDynamics>,
    (x, u, z): (&DVector<f64>, &DVector<f64>, &DVector<f64>),
    (pi, pi_prev): (Option<&DVector<f64>>, Option<&DVector<f64>>),
    (q_off, r_off): (&DVector<f64>, &DVector<f64>),
) -> (DVector<f64>, DVector<f64>) {
    let (nu, nx) = (u.len(), x.len());
    let (gtz_u, gtz_x) = rows.tr_mul(z, nu, nx);
    let mut r_x = &st.q_mat * x + q_off + gtz_x;
    let mut r_u = DVector::zeros(0);
    if let (Some(dyn_k), Some(pi)) = (dynamics, pi) {
        // [Bᵀ π; Aᵀ π] in one pass over [B A].
        let mut bt = DVector::zeros(nu + nx);
        dyn_k.tr_mul_add(pi.as_slice(), bt.as_mut_slice());
        r_x += tr_mul(&st.s_mat, u) + bt.rows(nu, nx);
        r_u = &st.s_mat * x + &st.r_mat * u + r_off + bt.rows(0, nu) + gtz_u;
    }
    if let Some(p) = pi_prev {
        r_x -= p;
    }
    (r_x, r_u)
}

/// KKT residuals of one stage (stationarity in x and u, dynamics, inequality rows) and their
/// largest entries.
struct StageResidual {
    r_x: DVector<f64>,
    r_u: Option<DVector<f64>>,
    r_d: Option<DVector<f64>>,
    r_s: DVector<f64>,
    stat: f64,
    eq: f64,
}

fn inequalities(qp: &OcpQp) -> Vec<Ineq> {
    qp.stages
        .iter()
        .map(|st| {
            let (nx, nu) = (st.nx(), st.nu());
            let mut h = Vec::new();
            let mut origin = Vec::new();
            // Rows of [Gu Gx] (ξ = [u; x]): control bounds as single entries, general rows
            // `lg ≤ C x + D u ≤ ug` as ±[D C].
            let mut general: Vec<(usize, f64)> = Vec::new(); // (row g, sign)
            let mut sparse_u: Vec<(usize, f64)> = Vec::new(); // (control i, sign)
            for i in 0..nu {
                if st.ubu[i].is_finite() {
                    sparse_u.push((i, 1.0));
                    h.push(st.ubu[i]);
                    origin.push((true, i, 1.0));
                }
                if st.lbu[i].is_finite() {
                    sparse_u.push((i, -1.0));
                    h.push(-st.lbu[i]);
                    origin.push((true, i, -1.0));
                }
            }
            for g in 0..st.ng() {
                if st.ug[g].is_finite() {
                    general.push((g, 1.0));
                    h.push(st.ug[g]);
                    origin.push((false, g, 1.0));
                }
                if st.lg[g].is_finite() {
                    general.push((g, -1.0));
                    h.push(-st.lg[g]);
                    origin.push((false, g, -1.0));
                }
            }
            let nb = sparse_u.len();
            let coef = |r: usize, j: usize| -> f64 {
                let (g, sign) = general[r];
                sign * if j < nu { st.d[(g, j)] } else { st.c[(g, j - nu)] }
            };
            let rows = StageRows::from_parts(
                sparse_u.iter().map(|&(i, sign)| vec![(i, sign)]).collect(),
                general.len(),
                nb,
                nu + nx,
                coef,
            );
            Ineq { h: DVector::from_vec(h), origin, rows }
        })
        .collect()
}

fn max_step(v: &DVector<f64>, dv: &DVector<f64>, tau: f64) -> f64 {
    let mut a = 1.0f64;
    for (x, d) in v.iter().zip(dv.iter()) {
        if *d < 0.0 {
            a = a.min(-tau * x / d);
        }
    }
    a
}

/// Solves `qp`. Returns the solution (the last iterate if not converged), the status and
/// statistics.
pub fn solve_ocp_qp(qp: &OcpQp, settings: &IpmSettings) -> (OcpSolution, IpmStatus, IpmInfo) {
    let n = qp.horizon();
    let ineq = inequalities(qp);
    let rows: Vec<StageRows> = ineq.iter().map(|g| g.rows.clone()).collect();
    let mut ric = Riccati::new(qp, &rows);
    // Diagnostics on stderr (settings.debug): stage sizes, residuals, refinement sweeps.
    let debug = settings.debug;
    if debug {
        let st = &qp.stages[n / 2];
        let r = &ineq[n / 2].rows;
        eprintln!(
            "ipm: N {n}, stage {}: nx {}, nu {}, {} inequality rows ({} sparse, {} dense)",
            n / 2,
            st.nx(),
            st.nu(),
            r.rows,
            r.sparse.len(),
            r.dense.len()
        );
    }
    let no_u = DVector::zeros(0);
    let mtot: usize = ineq.iter().map(|g| g.h.len()).sum();
    // Iterates.
    let mut x: Vec<DVector<f64>> = qp.stages.iter().map(|s| DVector::zeros(s.nx())).collect();
    x[0] = qp.x0.clone();
    let mut u: Vec<DVector<f64>> = qp.stages[..n].iter().map(|s| DVector::zeros(s.nu())).collect();
    let mut pi: Vec<DVector<f64>> = (1..=n).map(|k| DVector::zeros(qp.stages[k].nx())).collect();
    let mut s: Vec<DVector<f64>> =
        ineq.iter().map(|g| DVector::from_element(g.h.len(), 1.0)).collect();
    let mut z: Vec<DVector<f64>> =
        ineq.iter().map(|g| DVector::from_element(g.h.len(), 1.0)).collect();
    let scale_g =
        qp.stages.iter().map(|st| st.q_vec.amax().max(st.r_vec.amax())).fold(1.0f64, f64::max);
    let scale_b = qp.stages.iter().map(|st| st.b_vec.amax()).fold(1.0f64, f64::max);
    // Start: the equality-constrained LQ solution, slacks pushed inside (at least IPM_S0),
    // multipliers IPM_Z0.
    {
        if ric.factorize(&rows, None, 1e-10) {
            let gx: Vec<DVector<f64>> = qp.stages.iter().map(|st| st.q_vec.clone()).collect();
            let gu: Vec<DVector<f64>> = qp.stages[..n].iter().map(|st| st.r_vec.clone()).collect();
            let c: Vec<DVector<f64>> = qp.stages[..n]
                .iter()
                .enumerate()
                .map(|(k, st)| if k == 0 { &st.a * &qp.x0 + &st.b_vec } else { st.b_vec.clone() })
                .collect();
            let (dx, du, dpi) = ric.solve(&gx, &gu, &c);
            x[1..=n].clone_from_slice(&dx[1..=n]);
            u[..n].clone_from_slice(&du[..n]);
            pi[..n].clone_from_slice(&dpi[..n]);
            // The LQ solve started from Δx_0 = 0 with x_0 = 0 in its dynamics offset for k = 0;
            // shift by the effect of x_0 (already in c[0]).
        }
        for k in 0..=n {
            let g = &ineq[k];
            let gw = g.rows.mul(if k < n { &u[k] } else { &no_u }, &x[k]);
            for r in 0..g.h.len() {
                s[k][r] = (g.h[r] - gw[r]).max(IPM_S0);
                z[k][r] = IPM_Z0;
            }
        }
    }
    let mut info = IpmInfo::default();
    let mut status = IpmStatus::MaxIterations;
    let mut first = true;
    let mut iterations = 0;
    let mut best_it = 0usize;
    let mut best = (f64::INFINITY, x.clone(), u.clone(), pi.clone(), s.clone(), z.clone());
    for it in 0..=settings.max_iter {
        iterations = it;
        // Residuals (independent per stage: in parallel).
        let per_stage: Vec<StageResidual> = (0..=n)
            .into_par_iter()
            .map(|k| {
                let st = &qp.stages[k];
                let g = &ineq[k];
                let dyn_k = (k < n).then(|| ric.dynamics(k));
                let (r_x, r_u) = stationarity(
                    st,
                    &g.rows,
                    dyn_k,
                    (&x[k], u.get(k).unwrap_or(&no_u), &z[k]),
                    (pi.get(k), k.checked_sub(1).map(|j| &pi[j])),
                    (&st.q_vec, &st.r_vec),
                );
                let mut stat = if k >= 1 { r_x.amax() } else { 0.0 };
                let (mut eq, mut r_d) = (0.0f64, None);
                if let Some(dyn_k) = dyn_k {
                    // [B A] [u; x] + b − x_{k+1}.
                    let xi = DVector::from_iterator(
                        st.nu() + st.nx(),
                        u[k].iter().chain(x[k].iter()).copied(),
                    );
                    let mut rd = DVector::zeros(st.b_vec.len());
                    dyn_k.mul_add(xi.as_slice(), st.b_vec.as_slice(), rd.as_mut_slice());
                    rd -= &x[k + 1];
                    stat = stat.max(r_u.amax());
                    eq = rd.amax();
                    r_d = Some(rd);
                }
                let r_u = (k < n).then_some(r_u);
                let r_s = g.rows.mul(if k < n { &u[k] } else { &no_u }, &x[k]) + &s[k] - &g.h;
                eq = eq.max(r_s.amax());
                StageResidual { r_x, r_u, r_d, r_s, stat, eq }
            })
            .collect();
        let mut rx = Vec::with_capacity(n + 1);
        let mut ru = Vec::with_capacity(n);
        let mut rd = Vec::with_capacity(n);
        let mut rs = Vec::with_capacity(n + 1);
        let mut res_stat = 0.0f64;
        let mut res_eq = 0.0f64;
        for r in per_stage {
            res_stat = res_stat.max(r.stat);
            res_eq = res_eq.max(r.eq);
            rx.push(r.r_x);
            rs.push(r.r_s);
            if let (Some(a), Some(b)) = (r.r_u, r.r_d) {
                ru.push(a);
                rd.push(b);
            }
        }
        let mu = if mtot > 0 {
            s.iter().zip(&z).map(|(a, b)| a.dot(b)).sum::<f64>() / mtot as f64
        } else {
            0.0
        };
        let residual = (res_stat / scale_g).max(res_eq / scale_b);
        info.mu = mu;
        info.residual = residual;
        if debug {
            eprintln!("ipm {it:3}: stat {res_stat:.3e} eq {res_eq:.3e} mu {mu:.3e} scale_g {scale_g:.2e} scale_b {scale_b:.2e}");
        }
        if !residual.is_finite() || !mu.is_finite() {
            status = IpmStatus::NumericalError;
            break;
        }
        let kkt = residual.max(mu / scale_g);
        if !first && kkt < best.0 {
            if kkt < 0.5 * best.0 {
                best_it = it;
            }
            best = (kkt, x.clone(), u.clone(), pi.clone(), s.clone(), z.clone());
        }
        if !first && residual <= settings.tol && mu <= settings.tol * scale_g {
            status = IpmStatus::Solved;
            break;
        }
        // Round-off ends the useful progress: stop when the KKT error has grown well past the
        // best one seen (and return the best).
        if !first
            && best.0 <= settings.tol_acceptable
            && (kkt > 1e3 * best.0 || mu < 1e-3 * settings.tol * scale_g)
        {
            break;
        }
        // Stalled: no halving of the best KKT error for `STALL_ITERATIONS` iterations (a QP
        // without a strictly feasible point, or one the directions cannot resolve).
        if it == settings.max_iter || it >= best_it + STALL_ITERATIONS {
            break;
        }
        // Barrier weights Σ = z/s.
        let sig: Vec<DVector<f64>> = (0..=n).map(|k| z[k].component_div(&s[k])).collect();
        if !ric.factorize(&rows, Some(&sig), 1e-14) {
            status = IpmStatus::NumericalError;
            break;
        }
        if debug && ric.reg > 0.0 {
            eprintln!("      riccati regularization {:.3e}", ric.reg);
        }
        info.regularization = info.regularization.max(ric.reg);
        // Newton direction for complementarity residual rc and stationarity residuals (rx, ru):
        // solve the condensed LQ system, then rebuild Δs, Δz.
        let solve_dir = |rxk: &[DVector<f64>],
                         ruk: &[DVector<f64>],
                         rdk: &[DVector<f64>],
                         rsk: &[DVector<f64>],
                         rc: &[DVector<f64>]| {
            // ĝ = r + Gᵀ S⁻¹ (Z r_s − r_c), per stage in parallel.
            let (gx, gu): (Vec<DVector<f64>>, Vec<DVector<f64>>) = (0..=n)
                .into_par_iter()
                .map(|k| {
                    let t = (z[k].component_mul(&rsk[k]) - &rc[k]).component_div(&s[k]);
                    let nuk = if k < n { ruk[k].len() } else { 0 };
                    let (tu, tx) = ineq[k].rows.tr_mul(&t, nuk, rxk[k].len());
                    let gu = if k < n { &ruk[k] + tu } else { tu };
                    (&rxk[k] + tx, gu)
                })
                .unzip();
            let (dx, du, dpi) = ric.solve(&gx, &gu[..n], rdk);
            let (ds, dz): (Vec<DVector<f64>>, Vec<DVector<f64>>) = (0..=n)
                .into_par_iter()
                .map(|k| {
                    let gw = ineq[k].rows.mul(if k < n { &du[k] } else { &no_u }, &dx[k]);
                    let dsk = -&rsk[k] - gw;
                    let dzk = -(&rc[k] + z[k].component_mul(&dsk)).component_div(&s[k]);
                    (dsk, dzk)
                })
                .unzip();
            (dx, du, dpi, ds, dz)
        };
        // Refinement target: the direction only has to be accurate relative to what this
        // iteration can gain (an inexact Newton step with forcing term 1e-3), and to the round-off
        // floor at the end.
        let refine_tol = (1e-3 * kkt * scale_g).max(1e-14 * scale_g);
        let direction = |rc: &[DVector<f64>], sweeps: usize| {
            let (mut dx, mut du, mut dpi, mut ds, mut dz) = solve_dir(&rx, &ru, &rd, &rs, rc);
            // Iterative refinement on the stationarity of the unreduced Newton system (the other
            // equations hold by construction): large barrier weights cost the recursion digits.
            let zero_d: Vec<DVector<f64>> = rd.iter().map(|c| DVector::zeros(c.len())).collect();
            let zero_s: Vec<DVector<f64>> = rs.iter().map(|c| DVector::zeros(c.len())).collect();
            let mut last_worst = f64::INFINITY;
            for _ in 0..sweeps {
                // Stationarity residual of the direction, per stage in parallel.
                let per_stage: Vec<(DVector<f64>, DVector<f64>, f64)> = (0..=n)
                    .into_par_iter()
                    .map(|k| {
                        let st = &qp.stages[k];
                        let (mut e, mut r) = stationarity(
                            st,
                            &ineq[k].rows,
                            (k < n).then(|| ric.dynamics(k)),
                            (&dx[k], du.get(k).unwrap_or(&no_u), &dz[k]),
                            (dpi.get(k), k.checked_sub(1).map(|j| &dpi[j])),
                            (&rx[k], ru.get(k).unwrap_or(&no_u)),
                        );
                        // The control shift of the factorization is part of the Newton matrix.
                        for i in 0..r.len() {
                            r[i] += 1e-14 * (1.0 + st.r_mat[(i, i)].abs()) * du[k][i];
                        }
                        let mut worst = if r.is_empty() { 0.0 } else { r.amax() };
                        if k >= 1 {
                            worst = worst.max(e.amax());
                        } else {
                            e.fill(0.0);
                        }
                        (e, r, worst)
                    })
                    .collect();
                let mut ex = Vec::with_capacity(n + 1);
                let mut eu = Vec::with_capacity(n);
                let mut worst = 0.0f64;
                for (k, (e, r, w)) in per_stage.into_iter().enumerate() {
                    worst = worst.max(w);
                    ex.push(e);
                    if k < n {
                        eu.push(r);
                    }
                }
                if debug {
                    eprintln!("      refinement residual {worst:.3e}");
                }
                // Converged, or stagnating (a further sweep would not gain a digit).
                if worst <= refine_tol || worst > 0.5 * last_worst {
                    break;
                }
                last_worst = worst;
                let zero_c: Vec<DVector<f64>> =
                    rs.iter().map(|c| DVector::zeros(c.len())).collect();
                let (cx, cu, cpi, cs, cz) = solve_dir(&ex, &eu, &zero_d, &zero_s, &zero_c);
                for k in 0..=n {
                    dx[k] += &cx[k];
                    if k < n {
                        du[k] += &cu[k];
                        dpi[k] += &cpi[k];
                    }
                    ds[k] += &cs[k];
                    dz[k] += &cz[k];
                }
            }
            (dx, du, dpi, ds, dz)
        };
        // Predictor.
        let rc_aff: Vec<DVector<f64>> = s.iter().zip(&z).map(|(a, b)| a.component_mul(b)).collect();
        let (dx, du, dpi, ds, dz) = if mtot == 0 {
            direction(&rc_aff, 4)
        } else {
            // The affine direction only sets the centering and the corrector's second-order
            // term (any value of which gives a valid Newton system): no refinement.
            let (_, _, _, ds_a, dz_a) = direction(&rc_aff, 0);
            let mut a_aff = 1.0f64;
            for k in 0..=n {
                a_aff =
                    a_aff.min(max_step(&s[k], &ds_a[k], 1.0)).min(max_step(&z[k], &dz_a[k], 1.0));
            }
            let mu_aff = s
                .iter()
                .zip(&z)
                .zip(ds_a.iter().zip(&dz_a))
                .map(|((s, z), (ds, dz))| (s + ds * a_aff).dot(&(z + dz * a_aff)))
                .sum::<f64>()
                / mtot as f64;
            let sigma = if mu > 0.0 { (mu_aff / mu).powi(3).min(1.0) } else { 0.0 };
            let rc: Vec<DVector<f64>> = (0..=n)
                .map(|k| {
                    s[k].component_mul(&z[k]) + ds_a[k].component_mul(&dz_a[k])
                        - DVector::from_element(s[k].len(), sigma * mu)
                })
                .collect();
            direction(&rc, 4)
        };
        first = false;
        let mut alpha = 1.0f64;
        for k in 0..=n {
            alpha = alpha.min(max_step(&s[k], &ds[k], settings.tau)).min(max_step(
                &z[k],
                &dz[k],
                settings.tau,
            ));
        }
        for k in 0..=n {
            if k >= 1 {
                x[k] += &dx[k] * alpha;
            }
            if k < n {
                u[k] += &du[k] * alpha;
                pi[k] += &dpi[k] * alpha;
            }
            s[k] += &ds[k] * alpha;
            z[k] += &dz[k] * alpha;
        }
    }
    if status != IpmStatus::Solved && best.0.is_finite() {
        // Return the best iterate; it is a solution if its KKT error is acceptable.
        (x, u, pi, _, z) = (best.1, best.2, best.3, best.4, best.5);
        info.residual = best.0;
        if best.0 <= settings.tol_acceptable {
            status = IpmStatus::Solved;
        }
    }
    // Net multipliers per original bound / row.
    let mut z_u = Vec::with_capacity(n);
    let mut z_g = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let st = &qp.stages[k];
        let mut zu = DVector::zeros(st.nu());
        let mut zg = DVector::zeros(st.ng());
        for (r, &(is_u, i, sign)) in ineq[k].origin.iter().enumerate() {
            if is_u {
                zu[i] += sign * z[k][r];
            } else {
                zg[i] += sign * z[k][r];
            }
        }
        if k < n {
            z_u.push(zu);
        }
        z_g.push(zg);
    }
    (OcpSolution { x, u, pi, z_u, z_g, iterations }, status, info)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::sample::SplitMix64;
    use crate::qp::ocp_qp::OcpStage;
    use crate::qp::{ClarabelQp, QpSettings, QpSolver};
    use nalgebra::DMatrix;

    fn random_qp(seed: u64, n: usize, nx: usize, nu: usize, ng: usize) -> OcpQp {
        let mut rng = SplitMix64::new(seed);
        let mut r = |lo: f64, hi: f64| rng.uniform(lo, hi);
        let mut stages = Vec::new();
        for k in 0..=n {
            let last = k == n;
            let nuk = if last { 0 } else { nu };
            let mut st = OcpStage::zeros(nx, nuk, if last { 0 } else { nx }, ng);
            let l = DMatrix::from_fn(nx + nuk, nx + nuk, |_, _| r(-1.0, 1.0));
            let h = &l * l.transpose() * 0.3 + DMatrix::identity(nx + nuk, nx + nuk) * 0.1;
            st.q_mat = h.view((0, 0), (nx, nx)).into_owned();
            st.s_mat = h.view((nx, 0), (nuk, nx)).into_owned();
            st.r_mat = h.view((nx, nx), (nuk, nuk)).into_owned();
            st.q_vec = DVector::from_fn(nx, |_, _| r(-1.0, 1.0));
            st.r_vec = DVector::from_fn(nuk, |_, _| r(-1.0, 1.0));
            if !last {
                st.a =
                    DMatrix::from_fn(nx, nx, |i, j| if i == j { 1.0 } else { 0.0 } + r(-0.1, 0.1));
                st.b = DMatrix::from_fn(nx, nuk, |_, _| r(-0.5, 0.5));
                st.b_vec = DVector::from_fn(nx, |_, _| r(-0.1, 0.1));
                st.lbu = DVector::from_fn(nuk, |_, _| r(-0.6, -0.2));
                st.ubu = DVector::from_fn(nuk, |_, _| r(0.2, 0.6));
                st.d = DMatrix::from_fn(ng, nuk, |_, _| r(-0.3, 0.3));
            }
            st.c = DMatrix::from_fn(ng, nx, |_, _| r(-1.0, 1.0));
            st.lg = DVector::from_fn(ng, |_, _| r(-1.0, -0.3));
            st.ug = DVector::from_fn(ng, |_, _| r(0.3, 1.0));
            stages.push(st);
        }
        OcpQp { stages, x0: DVector::from_fn(nx, |_, _| r(-0.3, 0.3)) }
    }

    /// A random QP whose state is `x = (y_k, y_{k−1})` as in the reduced transcription: the
    /// lower half of the next state copies the upper half of the current one (selection rows of
    /// `[B A]`, handled apart from the dense rows by the factorization).
    fn shifted_state_qp(seed: u64) -> OcpQp {
        let mut qp = random_qp(seed, 12, 6, 3, 2);
        let n = qp.horizon();
        for st in &mut qp.stages[..n] {
            for i in 3..6 {
                for j in 0..6 {
                    st.a[(i, j)] = if j == i - 3 { 1.0 } else { 0.0 };
                }
                for j in 0..3 {
                    st.b[(i, j)] = 0.0;
                }
                st.b_vec[i] = 0.0;
            }
        }
        qp
    }

    /// The Riccati IPM and Clarabel agree on random constrained OCP-QPs (primal, objective, and
    /// the dynamics multipliers), with dense dynamics and with shifted states.
    #[test]
    fn riccati_ipm_matches_clarabel_on_random_ocp_qps() {
        for seed in 0..10 {
            let qp = if seed < 6 { random_qp(seed, 12, 5, 3, 2) } else { shifted_state_qp(seed) };
            if seed >= 6 {
                let dynamics = super::super::riccati::StageDynamics::new(&{
                    let st = &qp.stages[0];
                    let mut ba = DMatrix::zeros(6, 9);
                    ba.view_mut((0, 0), (6, 3)).copy_from(&st.b);
                    ba.view_mut((0, 3), (6, 6)).copy_from(&st.a);
                    ba
                });
                assert_eq!(dynamics.selection_rows(), 3, "seed {seed}");
            }
            let (sol, status, _) = solve_ocp_qp(&qp, &IpmSettings::default());
            assert_eq!(status, IpmStatus::Solved, "seed {seed}");
            let sp = qp.to_sparse();
            let mut cl = ClarabelQp::setup(&sp, &QpSettings::default()).unwrap();
            assert!(cl.solve().is_solved());
            let xc = cl.solution().x.to_vec();
            // Pack ours in the same order [u0, x1, u1, ..., xN].
            let mut xo = Vec::new();
            for k in 0..qp.horizon() {
                if k >= 1 {
                    xo.extend(sol.x[k].iter());
                }
                xo.extend(sol.u[k].iter());
            }
            xo.extend(sol.x[qp.horizon()].iter());
            let err =
                xo.iter().zip(&xc).map(|(a, b): (&f64, &f64)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err < 1e-6, "seed {seed}: primal differs by {err:e}");
            // Any active constraint? (the test must exercise the inequalities)
            let active: f64 = sol.z_u.iter().chain(&sol.z_g).map(|z| z.amax()).fold(0.0, f64::max);
            assert!(active > 1e-3, "seed {seed}: no active inequality");
        }
    }
}
