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
//! The steps of one iteration, in order: `OcpIpm::residuals` (KKT residuals of the current
//! `Iterate`), `Progress::stop` (termination), `OcpIpm::newton_direction` (predictor and
//! corrector, each a condensed Riccati solve with refinement), `OcpIpm::step_length`
//! (fraction to the boundary).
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

/// The bound an inequality row of [`Ineq`] stands for.
#[derive(Clone, Copy, Debug)]
enum RowOrigin {
    /// The bound of control `i`.
    Control(usize),
    /// The bounds of general row `g` (`lg ≤ C x + D u ≤ ug`).
    General(usize),
}

/// An inequality row's bound and side: `sign` +1 for an upper bound, −1 for a lower bound.
#[derive(Clone, Copy, Debug)]
struct RowSource {
    origin: RowOrigin,
    sign: f64,
}

/// Inequality rows of one stage: `Gx x + Gu u ≤ h`, with where each row came from.
///
/// A soft row (softness `σ > 0`, [`OcpStage::soft_u`]) is `G ξ ≤ h + t` with the cost `½ t²/σ`;
/// its `t = σ z` is eliminated, so the row reads `G ξ + s − σ z = h` and its barrier weight
/// becomes `1 / (s/z + σ)` (the hard row's `z/s` at `σ = 0`).
struct Ineq {
    h: DVector<f64>,
    /// Softness of each row (all 0 without soft rows).
    soft: DVector<f64>,
    /// Any soft row?
    any_soft: bool,
    /// The bound of each row.
    origin: Vec<RowSource>,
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

/// A primal-dual point of the QP, or a direction in that space: states `x_0..x_N`, controls
/// `u_0..u_{N−1}`, costates `π_0..π_{N−1}` (π_k of `x_{k+1}`), slacks `s_k` and multipliers
/// `z_k` of the inequality rows (k = 0..N).
#[derive(Clone)]
struct Iterate {
    x: Vec<DVector<f64>>,
    u: Vec<DVector<f64>>,
    pi: Vec<DVector<f64>>,
    s: Vec<DVector<f64>>,
    z: Vec<DVector<f64>>,
}

impl Iterate {
    /// `self += alpha d`, except `x_0` (fixed).
    fn step(&mut self, d: &Iterate, alpha: f64) {
        let n = self.u.len();
        for k in 0..=n {
            if k >= 1 {
                self.x[k] += &d.x[k] * alpha;
            }
            if k < n {
                self.u[k] += &d.u[k] * alpha;
                self.pi[k] += &d.pi[k] * alpha;
            }
            self.s[k] += &d.s[k] * alpha;
            self.z[k] += &d.z[k] * alpha;
        }
    }

    /// `self += d` (a refinement correction).
    fn add(&mut self, d: &Iterate) {
        let n = self.u.len();
        for k in 0..=n {
            self.x[k] += &d.x[k];
            if k < n {
                self.u[k] += &d.u[k];
                self.pi[k] += &d.pi[k];
            }
            self.s[k] += &d.s[k];
            self.z[k] += &d.z[k];
        }
    }
}

/// The KKT residuals of an [`Iterate`]: per stage, stationarity in x (`rx`, N + 1) and u (`ru`,
/// N), dynamics (`rd`, N), inequality rows `G w + s − h` (`rs`, N + 1); their largest entries,
/// and the complementarity `μ = sᵀz / m`.
struct Residuals {
    rx: Vec<DVector<f64>>,
    ru: Vec<DVector<f64>>,
    rd: Vec<DVector<f64>>,
    rs: Vec<DVector<f64>>,
    stat: f64,
    eq: f64,
    mu: f64,
}

/// The right-hand side of a condensed Newton solve ([`OcpIpm::condensed_direction`]): the
/// stationarity, dynamics and inequality residuals it solves for.
#[derive(Clone, Copy)]
struct NewtonRhs<'r> {
    rx: &'r [DVector<f64>],
    ru: &'r [DVector<f64>],
    rd: &'r [DVector<f64>],
    rs: &'r [DVector<f64>],
}

impl Residuals {
    fn rhs(&self) -> NewtonRhs<'_> {
        NewtonRhs { rx: &self.rx, ru: &self.ru, rd: &self.rd, rs: &self.rs }
    }
}

/// The best iterate so far (smallest KKT error) and when the error last halved.
struct Best {
    kkt: f64,
    iterate: Iterate,
}

/// Termination bookkeeping over the iterations: the best iterate and the iteration at which the
/// best KKT error last halved.
#[derive(Default)]
struct Progress {
    best: Option<Best>,
    best_it: usize,
}

impl Progress {
    /// Records iterate `it` with KKT error `kkt` (iteration 0, the start, is not a candidate).
    fn record(&mut self, it: usize, kkt: f64, iterate: &Iterate) {
        if it == 0 || self.best.as_ref().is_some_and(|b| kkt >= b.kkt) {
            return;
        }
        if self.best.as_ref().is_none_or(|b| kkt < 0.5 * b.kkt) {
            self.best_it = it;
        }
        self.best = Some(Best { kkt, iterate: iterate.clone() });
    }

    /// Why the solve stops at iterate `it` (residual, μ and KKT error `kkt`), if it does:
    /// `Some(Solved)` at the tolerance; `Some(MaxIterations)` at the iteration limit, when
    /// stalled (no halving of the best KKT error for [`STALL_ITERATIONS`]) or when round-off
    /// ends the progress past an acceptable best (the best is returned then, and solved if
    /// acceptable).
    fn stop(
        &self,
        it: usize,
        (residual, mu, kkt): (f64, f64, f64),
        scale_g: f64,
        settings: &IpmSettings,
    ) -> Option<IpmStatus> {
        if it > 0 && residual <= settings.tol && mu <= settings.tol * scale_g {
            return Some(IpmStatus::Solved);
        }
        // Round-off ends the useful progress: stop when the KKT error has grown well past the
        // best one seen (and return the best).
        let best = self.best.as_ref().map_or(f64::INFINITY, |b| b.kkt);
        if it > 0
            && best <= settings.tol_acceptable
            && (kkt > 1e3 * best || mu < 1e-3 * settings.tol * scale_g)
        {
            return Some(IpmStatus::MaxIterations);
        }
        // Stalled: no halving of the best KKT error for `STALL_ITERATIONS` iterations (a QP
        // without a strictly feasible point, or one the directions cannot resolve).
        if it == settings.max_iter || it >= self.best_it + STALL_ITERATIONS {
            return Some(IpmStatus::MaxIterations);
        }
        None
    }
}

fn inequalities(qp: &OcpQp) -> Vec<Ineq> {
    qp.stages
        .iter()
        .map(|st| {
            let (nx, nu) = (st.nx(), st.nu());
            let mut h = Vec::new();
            let mut soft = Vec::new();
            let mut origin = Vec::new();
            // Rows of [Gu Gx] (ξ = [u; x]): control bounds as single entries, general rows
            // `lg ≤ C x + D u ≤ ug` as ±[D C].
            let mut general: Vec<(usize, f64)> = Vec::new(); // (row g, sign)
            let mut sparse_u: Vec<(usize, f64)> = Vec::new(); // (control i, sign)
            for i in 0..nu {
                if st.ubu[i].is_finite() {
                    sparse_u.push((i, 1.0));
                    h.push(st.ubu[i]);
                    soft.push(st.soft_u.get(i).copied().unwrap_or(0.0));
                    origin.push(RowSource { origin: RowOrigin::Control(i), sign: 1.0 });
                }
                if st.lbu[i].is_finite() {
                    sparse_u.push((i, -1.0));
                    h.push(-st.lbu[i]);
                    soft.push(st.soft_u.get(i).copied().unwrap_or(0.0));
                    origin.push(RowSource { origin: RowOrigin::Control(i), sign: -1.0 });
                }
            }
            for g in 0..st.ng() {
                if st.ug[g].is_finite() {
                    general.push((g, 1.0));
                    h.push(st.ug[g]);
                    soft.push(st.soft_g.get(g).copied().unwrap_or(0.0));
                    origin.push(RowSource { origin: RowOrigin::General(g), sign: 1.0 });
                }
                if st.lg[g].is_finite() {
                    general.push((g, -1.0));
                    h.push(-st.lg[g]);
                    soft.push(st.soft_g.get(g).copied().unwrap_or(0.0));
                    origin.push(RowSource { origin: RowOrigin::General(g), sign: -1.0 });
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
            let any_soft = soft.iter().any(|&v| v > 0.0);
            Ineq { h: DVector::from_vec(h), soft: DVector::from_vec(soft), any_soft, origin, rows }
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

/// One QP's interior-point work space: its inequality rows, the Riccati factorization, and the
/// scales of its KKT error.
struct OcpIpm<'a> {
    qp: &'a OcpQp,
    settings: &'a IpmSettings,
    /// Horizon N.
    n: usize,
    ineq: Vec<Ineq>,
    /// The inequality rows of `ineq`, as the factorization takes them.
    rows: Vec<StageRows>,
    ric: Riccati,
    /// Inequality rows over all stages.
    mtot: usize,
    /// Scale of the stationarity residuals: the largest linear cost (at least 1).
    scale_g: f64,
    /// Scale of the dynamics residuals: the largest dynamics offset (at least 1).
    scale_b: f64,
    /// The empty control of the last stage.
    no_u: DVector<f64>,
}

impl<'a> OcpIpm<'a> {
    fn new(qp: &'a OcpQp, settings: &'a IpmSettings) -> Self {
        let n = qp.horizon();
        let ineq = inequalities(qp);
        let rows: Vec<StageRows> = ineq.iter().map(|g| g.rows.clone()).collect();
        let ric = Riccati::new(qp, &rows);
        let mtot = ineq.iter().map(|g| g.h.len()).sum();
        let scale_g =
            qp.stages.iter().map(|st| st.q_vec.amax().max(st.r_vec.amax())).fold(1.0f64, f64::max);
        let scale_b = qp.stages.iter().map(|st| st.b_vec.amax()).fold(1.0f64, f64::max);
        Self { qp, settings, n, ineq, rows, ric, mtot, scale_g, scale_b, no_u: DVector::zeros(0) }
    }

    /// Stage sizes of the middle stage on stderr.
    fn print_sizes(&self) {
        let n = self.n;
        let st = &self.qp.stages[n / 2];
        let r = &self.ineq[n / 2].rows;
        eprintln!(
            "ipm: N {n}, stage {}: nx {}, nu {}, {} inequality rows ({} sparse, {} dense in {} \
             groups)",
            n / 2,
            st.nx(),
            st.nu(),
            r.rows,
            r.sparse.len(),
            r.dense.len(),
            r.dense_groups.len()
        );
    }

    /// The control of stage `k` of `u` (empty on the last stage).
    fn control<'u>(&'u self, u: &'u [DVector<f64>], k: usize) -> &'u DVector<f64> {
        u.get(k).unwrap_or(&self.no_u)
    }

    /// The start: the equality-constrained LQ solution, slacks pushed inside (at least
    /// `IPM_S0`), multipliers `IPM_Z0` (a violated soft row's the one that meets it).
    fn start(&mut self) -> Iterate {
        let (qp, n) = (self.qp, self.n);
        let mut x: Vec<DVector<f64>> = qp.stages.iter().map(|s| DVector::zeros(s.nx())).collect();
        x[0] = qp.x0.clone();
        let mut u: Vec<DVector<f64>> =
            qp.stages[..n].iter().map(|s| DVector::zeros(s.nu())).collect();
        let mut pi: Vec<DVector<f64>> =
            (1..=n).map(|k| DVector::zeros(qp.stages[k].nx())).collect();
        let mut s: Vec<DVector<f64>> =
            self.ineq.iter().map(|g| DVector::from_element(g.h.len(), 1.0)).collect();
        let mut z: Vec<DVector<f64>> =
            self.ineq.iter().map(|g| DVector::from_element(g.h.len(), 1.0)).collect();
        if self.ric.factorize(&self.rows, None, 1e-10) {
            let gx: Vec<DVector<f64>> = qp.stages.iter().map(|st| st.q_vec.clone()).collect();
            let gu: Vec<DVector<f64>> = qp.stages[..n].iter().map(|st| st.r_vec.clone()).collect();
            let c: Vec<DVector<f64>> = qp.stages[..n]
                .iter()
                .enumerate()
                .map(|(k, st)| if k == 0 { &st.a * &qp.x0 + &st.b_vec } else { st.b_vec.clone() })
                .collect();
            let (dx, du, dpi) = self.ric.solve(&gx, &gu, &c);
            x[1..=n].clone_from_slice(&dx[1..=n]);
            u[..n].clone_from_slice(&du[..n]);
            pi[..n].clone_from_slice(&dpi[..n]);
            // The LQ solve started from Δx_0 = 0 with x_0 = 0 in its dynamics offset for k = 0;
            // shift by the effect of x_0 (already in c[0]).
        }
        for k in 0..=n {
            let g = &self.ineq[k];
            let gw = g.rows.mul(self.control(&u, k), &x[k]);
            for r in 0..g.h.len() {
                s[k][r] = (g.h[r] - gw[r]).max(IPM_S0);
                z[k][r] = IPM_Z0;
                if g.soft[r] > 0.0 {
                    // A violated soft row starts with its slack t = σ z at the violation.
                    z[k][r] = ((gw[r] + s[k][r] - g.h[r]) / g.soft[r]).max(IPM_Z0);
                }
            }
        }
        Iterate { x, u, pi, s, z }
    }

    /// The KKT residuals of `p` (independent per stage: in parallel) and its complementarity.
    fn residuals(&self, p: &Iterate) -> Residuals {
        let (qp, n) = (self.qp, self.n);
        let per_stage: Vec<StageResidual> = (0..=n)
            .into_par_iter()
            .map(|k| {
                let st = &qp.stages[k];
                let g = &self.ineq[k];
                let dyn_k = (k < n).then(|| self.ric.dynamics(k));
                let (r_x, r_u) = stationarity(
                    st,
                    &g.rows,
                    dyn_k,
                    (&p.x[k], self.control(&p.u, k), &p.z[k]),
                    (p.pi.get(k), k.checked_sub(1).map(|j| &p.pi[j])),
                    (&st.q_vec, &st.r_vec),
                );
                let mut stat = if k >= 1 { r_x.amax() } else { 0.0 };
                let (mut eq, mut r_d) = (0.0f64, None);
                if let Some(dyn_k) = dyn_k {
                    // [B A] [u; x] + b − x_{k+1}.
                    let xi = DVector::from_iterator(
                        st.nu() + st.nx(),
                        p.u[k].iter().chain(p.x[k].iter()).copied(),
                    );
                    let mut rd = DVector::zeros(st.b_vec.len());
                    dyn_k.mul_add(xi.as_slice(), st.b_vec.as_slice(), rd.as_mut_slice());
                    rd -= &p.x[k + 1];
                    stat = stat.max(r_u.amax());
                    eq = rd.amax();
                    r_d = Some(rd);
                }
                let r_u = (k < n).then_some(r_u);
                let mut r_s = g.rows.mul(self.control(&p.u, k), &p.x[k]) + &p.s[k] - &g.h;
                if g.any_soft {
                    r_s -= g.soft.component_mul(&p.z[k]);
                }
                eq = eq.max(r_s.amax());
                StageResidual { r_x, r_u, r_d, r_s, stat, eq }
            })
            .collect();
        let mut r = Residuals {
            rx: Vec::with_capacity(n + 1),
            ru: Vec::with_capacity(n),
            rd: Vec::with_capacity(n),
            rs: Vec::with_capacity(n + 1),
            stat: 0.0,
            eq: 0.0,
            mu: self.complementarity(&p.s, &p.z),
        };
        for s in per_stage {
            r.stat = r.stat.max(s.stat);
            r.eq = r.eq.max(s.eq);
            r.rx.push(s.r_x);
            r.rs.push(s.r_s);
            if let (Some(a), Some(b)) = (s.r_u, s.r_d) {
                r.ru.push(a);
                r.rd.push(b);
            }
        }
        r
    }

    /// `μ = sᵀz / m` (0 without inequality rows).
    fn complementarity(&self, s: &[DVector<f64>], z: &[DVector<f64>]) -> f64 {
        if self.mtot > 0 {
            s.iter().zip(z).map(|(a, b)| a.dot(b)).sum::<f64>() / self.mtot as f64
        } else {
            0.0
        }
    }

    /// The Newton direction at `p` for the complementarity residual `rc` and the residuals
    /// `r`: the condensed LQ system `ĝ = r + Gᵀ S⁻¹ (Z r_s − r_c)` solved by the last Riccati
    /// factorization, then Δs and Δz rebuilt.
    fn condensed_direction(&self, p: &Iterate, r: NewtonRhs<'_>, rc: &[DVector<f64>]) -> Iterate {
        let n = self.n;
        // ĝ = r + Gᵀ S⁻¹ (Z r_s − r_c), per stage in parallel.
        let (gx, gu): (Vec<DVector<f64>>, Vec<DVector<f64>>) = (0..=n)
            .into_par_iter()
            .map(|k| {
                let t = if self.ineq[k].any_soft {
                    self.barrier_weights(p, k)
                        .component_mul(&(&r.rs[k] - rc[k].component_div(&p.z[k])))
                } else {
                    (p.z[k].component_mul(&r.rs[k]) - &rc[k]).component_div(&p.s[k])
                };
                let nuk = if k < n { r.ru[k].len() } else { 0 };
                let (tu, tx) = self.ineq[k].rows.tr_mul(&t, nuk, r.rx[k].len());
                let gu = if k < n { &r.ru[k] + tu } else { tu };
                (&r.rx[k] + tx, gu)
            })
            .unzip();
        let (dx, du, dpi) = self.ric.solve(&gx, &gu[..n], r.rd);
        let (ds, dz): (Vec<DVector<f64>>, Vec<DVector<f64>>) = (0..=n)
            .into_par_iter()
            .map(|k| {
                let gw = self.ineq[k].rows.mul(self.control(&du, k), &dx[k]);
                if self.ineq[k].any_soft {
                    // Δz = Σ (G Δξ + r_s − r_c/z), Δs = −r_s − G Δξ + σ Δz.
                    let dzk = self
                        .barrier_weights(p, k)
                        .component_mul(&(&gw + &r.rs[k] - rc[k].component_div(&p.z[k])));
                    let dsk = -&r.rs[k] - gw + self.ineq[k].soft.component_mul(&dzk);
                    return (dsk, dzk);
                }
                let dsk = -&r.rs[k] - gw;
                let dzk = -(&rc[k] + p.z[k].component_mul(&dsk)).component_div(&p.s[k]);
                (dsk, dzk)
            })
            .unzip();
        Iterate { x: dx, u: du, pi: dpi, s: ds, z: dz }
    }

    /// The barrier weights of stage `k`'s rows at `p`: `z/s` for a hard row, `1/(s/z + σ)`
    /// for a soft one.
    fn barrier_weights(&self, p: &Iterate, k: usize) -> DVector<f64> {
        let g = &self.ineq[k];
        if !g.any_soft {
            return p.z[k].component_div(&p.s[k]);
        }
        DVector::from_fn(g.h.len(), |r, _| 1.0 / (p.s[k][r] / p.z[k][r] + g.soft[r]))
    }

    /// The stationarity residual of direction `d` in the unreduced Newton system with
    /// right-hand side `r` (per stage, in parallel): `(e_x, e_u)` and its largest entry.
    fn refinement_residual(
        &self,
        d: &Iterate,
        r: &Residuals,
    ) -> (Vec<DVector<f64>>, Vec<DVector<f64>>, f64) {
        let (qp, n) = (self.qp, self.n);
        let per_stage: Vec<(DVector<f64>, DVector<f64>, f64)> = (0..=n)
            .into_par_iter()
            .map(|k| {
                let st = &qp.stages[k];
                let (mut e, mut ru) = stationarity(
                    st,
                    &self.ineq[k].rows,
                    (k < n).then(|| self.ric.dynamics(k)),
                    (&d.x[k], self.control(&d.u, k), &d.z[k]),
                    (d.pi.get(k), k.checked_sub(1).map(|j| &d.pi[j])),
                    (&r.rx[k], self.control(&r.ru, k)),
                );
                // The control shift of the factorization is part of the Newton matrix.
                for i in 0..ru.len() {
                    ru[i] += 1e-14 * (1.0 + st.r_mat[(i, i)].abs()) * d.u[k][i];
                }
                let mut worst = if ru.is_empty() { 0.0 } else { ru.amax() };
                if k >= 1 {
                    worst = worst.max(e.amax());
                } else {
                    e.fill(0.0);
                }
                (e, ru, worst)
            })
            .collect();
        let mut ex = Vec::with_capacity(n + 1);
        let mut eu = Vec::with_capacity(n);
        let mut worst = 0.0f64;
        for (k, (e, ru, w)) in per_stage.into_iter().enumerate() {
            worst = worst.max(w);
            ex.push(e);
            if k < n {
                eu.push(ru);
            }
        }
        (ex, eu, worst)
    }

    /// The Newton direction at `p` for complementarity residual `rc`, refined by up to `sweeps`
    /// sweeps of iterative refinement on the stationarity of the unreduced Newton system (the
    /// other equations hold by construction; large barrier weights cost the recursion digits)
    /// until its residual is below `refine_tol` or stagnates.
    fn refined_direction(
        &self,
        p: &Iterate,
        r: &Residuals,
        rc: &[DVector<f64>],
        sweeps: usize,
        refine_tol: f64,
    ) -> Iterate {
        let mut d = self.condensed_direction(p, r.rhs(), rc);
        let zero_d: Vec<DVector<f64>> = r.rd.iter().map(|c| DVector::zeros(c.len())).collect();
        let zero_s: Vec<DVector<f64>> = r.rs.iter().map(|c| DVector::zeros(c.len())).collect();
        let mut last_worst = f64::INFINITY;
        for _ in 0..sweeps {
            let (ex, eu, worst) = self.refinement_residual(&d, r);
            if self.settings.debug {
                eprintln!("      refinement residual {worst:.3e}");
            }
            // Converged, or stagnating (a further sweep would not gain a digit).
            if worst <= refine_tol || worst > 0.5 * last_worst {
                break;
            }
            last_worst = worst;
            let rhs = NewtonRhs { rx: &ex, ru: &eu, rd: &zero_d, rs: &zero_s };
            d.add(&self.condensed_direction(p, rhs, &zero_s));
        }
        d
    }

    /// The step at `p` with residuals `r` and KKT error `kkt`: Mehrotra's predictor (the affine
    /// direction, unrefined: it only sets the centering and the corrector's second-order term)
    /// and corrector (refined to an inexact Newton step with forcing term 1e-3, and to the
    /// round-off floor at the end). Without inequality rows, the refined Newton step.
    fn newton_direction(&self, p: &Iterate, r: &Residuals, kkt: f64) -> Iterate {
        let (n, mu) = (self.n, r.mu);
        let refine_tol = (1e-3 * kkt * self.scale_g).max(1e-14 * self.scale_g);
        let rc_aff: Vec<DVector<f64>> =
            p.s.iter().zip(&p.z).map(|(a, b)| a.component_mul(b)).collect();
        if self.mtot == 0 {
            return self.refined_direction(p, r, &rc_aff, 4, refine_tol);
        }
        let aff = self.refined_direction(p, r, &rc_aff, 0, refine_tol);
        let a_aff = self.step_length(p, &aff, 1.0);
        let mu_aff =
            p.s.iter()
                .zip(&p.z)
                .zip(aff.s.iter().zip(&aff.z))
                .map(|((s, z), (ds, dz))| (s + ds * a_aff).dot(&(z + dz * a_aff)))
                .sum::<f64>()
                / self.mtot as f64;
        let sigma = if mu > 0.0 { (mu_aff / mu).powi(3).min(1.0) } else { 0.0 };
        let rc: Vec<DVector<f64>> = (0..=n)
            .map(|k| {
                p.s[k].component_mul(&p.z[k]) + aff.s[k].component_mul(&aff.z[k])
                    - DVector::from_element(p.s[k].len(), sigma * mu)
            })
            .collect();
        self.refined_direction(p, r, &rc, 4, refine_tol)
    }

    /// The largest step along `d` that keeps every slack and multiplier at least a fraction
    /// `1 − tau` of its value (at most 1).
    fn step_length(&self, p: &Iterate, d: &Iterate, tau: f64) -> f64 {
        let mut alpha = 1.0f64;
        for k in 0..=self.n {
            alpha = alpha.min(max_step(&p.s[k], &d.s[k], tau)).min(max_step(&p.z[k], &d.z[k], tau));
        }
        alpha
    }

    /// The solution of iterate `p`: net multipliers per original bound and row.
    fn solution(&self, p: Iterate, iterations: usize) -> OcpSolution {
        let n = self.n;
        let mut z_u = Vec::with_capacity(n);
        let mut z_g = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let st = &self.qp.stages[k];
            let mut zu = DVector::zeros(st.nu());
            let mut zg = DVector::zeros(st.ng());
            for (r, src) in self.ineq[k].origin.iter().enumerate() {
                match src.origin {
                    RowOrigin::Control(i) => zu[i] += src.sign * p.z[k][r],
                    RowOrigin::General(g) => zg[g] += src.sign * p.z[k][r],
                }
            }
            if k < n {
                z_u.push(zu);
            }
            z_g.push(zg);
        }
        OcpSolution { x: p.x, u: p.u, pi: p.pi, z_u, z_g, iterations }
    }
}

/// Solves `qp`. Returns the solution (the best iterate if not converged), the status and
/// statistics.
pub fn solve_ocp_qp(qp: &OcpQp, settings: &IpmSettings) -> (OcpSolution, IpmStatus, IpmInfo) {
    let mut ipm = OcpIpm::new(qp, settings);
    let debug = settings.debug;
    if debug {
        ipm.print_sizes();
    }
    let mut p = ipm.start();
    let mut info = IpmInfo::default();
    let mut status = IpmStatus::MaxIterations;
    let mut iterations = 0;
    let mut progress = Progress::default();
    for it in 0..=settings.max_iter {
        iterations = it;
        let r = ipm.residuals(&p);
        let (scale_g, scale_b) = (ipm.scale_g, ipm.scale_b);
        let residual = (r.stat / scale_g).max(r.eq / scale_b);
        info.mu = r.mu;
        info.residual = residual;
        if debug {
            eprintln!(
                "ipm {it:3}: stat {:.3e} eq {:.3e} mu {:.3e} scale_g {scale_g:.2e} scale_b \
                 {scale_b:.2e}",
                r.stat, r.eq, r.mu
            );
        }
        if !residual.is_finite() || !r.mu.is_finite() {
            status = IpmStatus::NumericalError;
            break;
        }
        let kkt = residual.max(r.mu / scale_g);
        progress.record(it, kkt, &p);
        if let Some(stop) = progress.stop(it, (residual, r.mu, kkt), scale_g, settings) {
            status = stop;
            break;
        }
        // Barrier weights Σ = z/s.
        let sig: Vec<DVector<f64>> = (0..=ipm.n).map(|k| ipm.barrier_weights(&p, k)).collect();
        if !ipm.ric.factorize(&ipm.rows, Some(&sig), 1e-14) {
            status = IpmStatus::NumericalError;
            break;
        }
        if debug && ipm.ric.reg > 0.0 {
            eprintln!("      riccati regularization {:.3e}", ipm.ric.reg);
        }
        info.regularization = info.regularization.max(ipm.ric.reg);
        let d = ipm.newton_direction(&p, &r, kkt);
        let alpha = ipm.step_length(&p, &d, settings.tau);
        p.step(&d, alpha);
    }
    if status != IpmStatus::Solved {
        if let Some(best) = progress.best {
            // Return the best iterate; it is a solution if its KKT error is acceptable.
            p = best.iterate;
            info.residual = best.kkt;
            if best.kkt <= settings.tol_acceptable {
                status = IpmStatus::Solved;
            }
        }
    }
    (ipm.solution(p, iterations), status, info)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::sample::SplitMix64;
    use crate::qp::ocp_qp::OcpStage;
    use crate::qp::{ClarabelQp, CscMatrix, QpSettings, QpSolver, SparseQp};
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

    /// `qp` with soft rows written out for a general QP solver: one free slack `t` per soft
    /// control bound and general row (`row − t ∈ [l, u]`, cost `½ t² / σ`), the soft control
    /// bounds as rows. Returns the QP (variables: `to_sparse`'s, then the slacks).
    fn explicit_slacks(qp: &OcpQp) -> SparseQp {
        let sp = qp.to_sparse();
        let n_stages = qp.horizon();
        let (n, m) = (sp.n(), sp.m());
        let (mut uoff, mut goff) = (vec![0; n_stages], vec![0; n_stages + 1]);
        let (mut col, mut row) = (0, 0);
        for k in 0..=n_stages {
            let st = &qp.stages[k];
            if k >= 1 {
                col += st.nx();
            }
            if k < n_stages {
                uoff[k] = col;
                col += st.nu();
            }
            goff[k] = row;
            row += st.ng() + if k < n_stages { st.a.nrows() } else { 0 };
        }
        let triplets = |a: &CscMatrix| {
            let mut t = Vec::new();
            for c in 0..a.ncols {
                for p in a.colptr[c]..a.colptr[c + 1] {
                    t.push((a.rowval[p], c, a.nzval[p]));
                }
            }
            t
        };
        let (mut pt, mut at) = (triplets(&sp.P), triplets(&sp.A));
        let (mut l, mut u, mut lb, mut ub, mut q) =
            (sp.l.clone(), sp.u.clone(), sp.lb.clone(), sp.ub.clone(), sp.q.clone());
        let mut nt = 0;
        let mut slack = |sigma: f64, pt: &mut Vec<(usize, usize, f64)>| {
            let c = n + nt;
            nt += 1;
            pt.push((c, c, 1.0 / sigma));
            c
        };
        let mut extra_rows = 0;
        for k in 0..=n_stages {
            let st = &qp.stages[k];
            for g in 0..st.ng() {
                if st.soft_g[g] > 0.0 {
                    let c = slack(st.soft_g[g], &mut pt);
                    at.push((goff[k] + g, c, -1.0));
                }
            }
            for i in 0..st.nu() {
                if st.soft_u[i] > 0.0 {
                    let c = slack(st.soft_u[i], &mut pt);
                    let r = m + extra_rows;
                    extra_rows += 1;
                    at.push((r, uoff[k] + i, 1.0));
                    at.push((r, c, -1.0));
                    l.push(st.lbu[i]);
                    u.push(st.ubu[i]);
                    lb[uoff[k] + i] = f64::NEG_INFINITY;
                    ub[uoff[k] + i] = f64::INFINITY;
                }
            }
        }
        let nn = n + nt;
        lb.resize(nn, f64::NEG_INFINITY);
        ub.resize(nn, f64::INFINITY);
        q.resize(nn, 0.0);
        let build = |nr: usize, tr: &[(usize, usize, f64)]| {
            let rows: Vec<usize> = tr.iter().map(|t| t.0).collect();
            let cols: Vec<usize> = tr.iter().map(|t| t.1).collect();
            let (mut a, map) = CscMatrix::from_triplets(nr, nn, &rows, &cols).unwrap();
            a.nzval.fill(0.0);
            for (t, &slot) in tr.iter().zip(&map) {
                a.nzval[slot] += t.2;
            }
            a
        };
        let mut out = SparseQp::new(build(nn, &pt), build(m + extra_rows, &at));
        (out.q, out.l, out.u, out.lb, out.ub) = (q, l, u, lb, ub);
        out
    }

    /// Soft rows (control bounds and general rows with softness σ > 0) give the solution of the
    /// same QP with explicit slacks (Clarabel), on QPs whose hard form is infeasible: bounds
    /// that exclude the origin on every row, control boxes narrower than the dynamics need.
    #[test]
    fn soft_rows_match_explicit_slacks_in_clarabel() {
        for seed in 20..26 {
            let mut qp = random_qp(seed, 10, 4, 2, 3);
            let mut hard = qp.clone();
            for (k, st) in qp.stages.iter_mut().enumerate() {
                st.lg.fill(1.0);
                st.ug.fill(1.5);
                st.soft_g = DVector::from_fn(st.ng(), |g, _| 0.1 + 0.2 * g as f64);
                st.lbu.fill(-0.02);
                st.ubu.fill(0.02);
                // Every other stage keeps hard control bounds.
                st.soft_u = DVector::from_element(st.nu(), if k % 2 == 0 { 0.5 } else { 0.0 });
                hard.stages[k].lg.fill(1.0);
                hard.stages[k].ug.fill(1.5);
            }
            let (sol, status, _) = solve_ocp_qp(&qp, &IpmSettings::default());
            assert_eq!(status, IpmStatus::Solved, "seed {seed}");
            let sp = explicit_slacks(&qp);
            let mut cl = ClarabelQp::setup(&sp, &QpSettings::default()).unwrap();
            assert!(cl.solve().is_solved(), "seed {seed}");
            let xc = cl.solution().x.to_vec();
            let err = primal_difference(&sol, qp.horizon(), &xc);
            assert!(err < 1e-6, "seed {seed}: primal differs by {err:e}");
            // The rows are violated (the soft rows are active) and the hard controls hold.
            let mut worst = 0.0f64;
            for (k, st) in qp.stages.iter().enumerate() {
                let u = if k < qp.horizon() { sol.u[k].clone() } else { DVector::zeros(0) };
                let g = &st.c * &sol.x[k] + &st.d * &u;
                for r in 0..st.ng() {
                    worst = worst.max(st.lg[r] - g[r]).max(g[r] - st.ug[r]);
                }
                if k % 2 == 1 && k < qp.horizon() {
                    assert!(u.iter().all(|v| v.abs() <= 0.02 + 1e-8), "seed {seed}: {u}");
                }
            }
            assert!(worst > 1e-3, "seed {seed}: no row violated ({worst:e})");
            // Hard rows with the same bounds: the solver reports no solution.
            let (_, hard_status, _) = solve_ocp_qp(&hard, &IpmSettings::default());
            assert_ne!(hard_status, IpmStatus::Solved, "seed {seed}: hard form solved");
        }
    }

    /// Largest |difference| between our primal, packed in the sparse QP's order
    /// `[u0, x1, u1, ..., xN]`, and Clarabel's `xc`.
    fn primal_difference(sol: &OcpSolution, horizon: usize, xc: &[f64]) -> f64 {
        let mut xo = Vec::new();
        for k in 0..horizon {
            if k >= 1 {
                xo.extend(sol.x[k].iter());
            }
            xo.extend(sol.u[k].iter());
        }
        xo.extend(sol.x[horizon].iter());
        xo.iter().zip(xc).map(|(a, b): (&f64, &f64)| (a - b).abs()).fold(0.0, f64::max)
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
            let err = primal_difference(&sol, qp.horizon(), &xc);
            assert!(err < 1e-6, "seed {seed}: primal differs by {err:e}");
            // Any active constraint? (the test must exercise the inequalities)
            let active: f64 = sol.z_u.iter().chain(&sol.z_g).map(|z| z.amax()).fold(0.0, f64::max);
            assert!(active > 1e-3, "seed {seed}: no active inequality");
        }
    }
}
