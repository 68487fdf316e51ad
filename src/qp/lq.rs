//! Equality-constrained LQ problems with possibly indefinite stage costs, solved by the classic
//! Riccati recursion, which is also the inertia test of their KKT matrix.
//!
//! The entry point here is [`LqFactor::new`]. Stages k = 0..N with state `x_k` (`x_0 = 0`) and
//! control `u_k` (k < N):
//!
//! ```text
//!   min  Σ_k ½ ξ_kᵀ H_k ξ_k + g_kᵀ ξ_k,     ξ_k = [x_k; u_k]   (ξ_N = x_N)
//!   s.t. x_{k+1} = [F_k x_k + G_k u_k + c_k;  x_k[0..ns]]
//! ```
//!
//! i.e. the first `nd` entries of the next state are dense rows and the other `ns` copy the
//! first `ns` entries of the current state (the shifted states `(y_{k+1}, y_k)` of the reduced
//! transcription). The recursion
//!
//! ```text
//!   R̂ = R + Bᵀ P B,  Ŝ = S + Bᵀ P A,  Q̂ = Q + Aᵀ P A,  K = −R̂⁻¹ Ŝ,  P_k = Q̂ + Ŝᵀ K
//! ```
//!
//! needs a Cholesky factorization of every `R̂_k`. With `x_0` fixed, all `R̂_k` are positive
//! definite if and only if the Hessian is positive definite on the null space of the dynamics
//! (the KKT matrix has the inertia of a strictly convex problem); `P_k` itself may be
//! indefinite. A failed factorization is reported with its stage ([`LqInertia`]), so an
//! interior-point method can shift the Hessian and retry. Cost per stage: products with the
//! dense rows only, O(nd nx² + nx nu²).

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

/// One stage's data (references into the caller's matrices).
#[derive(Clone, Copy, Debug)]
pub struct LqStage<'a> {
    /// `H_k`, (nx + nu) × (nx + nu), symmetric, in `[x; u]` order (terminal: nx × nx).
    pub h: &'a DMatrix<f64>,
    /// `F_k` (nd × nx); `None` for the terminal stage.
    pub f: Option<&'a DMatrix<f64>>,
    /// `G_k` (nd × nu); `None` for the terminal stage.
    pub g: Option<&'a DMatrix<f64>>,
}

/// The stage whose `R̂_k` is not positive definite.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LqInertia {
    /// Stage index.
    pub stage: usize,
}

/// Per-stage factors.
#[derive(Clone, Debug)]
struct StageFactor {
    /// Cholesky factor of `R̂_k`.
    chol: Cholesky<f64, Dyn>,
    /// Gain `K_k` (nu × nx).
    gain: DMatrix<f64>,
    f: DMatrix<f64>,
    g: DMatrix<f64>,
}

/// The factorization of one LQ problem.
#[derive(Clone, Debug)]
pub struct LqFactor {
    /// `P_k` for k = 0..N (cost-to-go Hessians).
    p: Vec<DMatrix<f64>>,
    stages: Vec<StageFactor>,
    nx: Vec<usize>,
}

/// `A = [F; E]` with `E = [I_ns 0]`: writes `P A` for the next stage's `P` (nxn × nxn).
fn p_times_a(p: &DMatrix<f64>, f: &DMatrix<f64>, nx: usize) -> DMatrix<f64> {
    let nd = f.nrows();
    let nxn = p.nrows();
    let ns = nxn - nd;
    let mut pa = p.columns(0, nd) * f;
    if ns > 0 {
        let mut v = pa.columns_mut(0, ns);
        v += p.columns(nd, ns);
    }
    debug_assert_eq!(pa.ncols(), nx);
    pa
}

/// `Aᵀ M` for `M` with nxn rows.
fn a_transpose_times(f: &DMatrix<f64>, m: &DMatrix<f64>, nx: usize) -> DMatrix<f64> {
    let nd = f.nrows();
    let ns = m.nrows() - nd;
    let mut out = f.tr_mul(&m.rows(0, nd).into_owned());
    if ns > 0 {
        let mut v = out.rows_mut(0, ns);
        v += m.rows(nd, ns);
    }
    debug_assert_eq!(out.nrows(), nx);
    out
}

impl LqFactor {
    /// Factors the problem; the error names the first stage (from the end) whose `R̂_k` is not
    /// positive definite.
    pub fn new(stages: &[LqStage<'_>]) -> Result<Self, LqInertia> {
        let n = stages.len() - 1;
        let nx: Vec<usize> = stages
            .iter()
            .enumerate()
            .map(|(k, s)| match s.f {
                Some(f) => f.ncols(),
                None => {
                    debug_assert_eq!(k, n);
                    s.h.nrows()
                }
            })
            .collect();
        let mut p = vec![DMatrix::zeros(0, 0); n + 1];
        p[n] = sym(&stages[n].h.clone());
        let mut factors = Vec::with_capacity(n);
        for k in (0..n).rev() {
            let st = &stages[k];
            let (f, g) = match (st.f, st.g) {
                (Some(f), Some(g)) => (f, g),
                _ => return Err(LqInertia { stage: k }),
            };
            let (nxk, nu) = (nx[k], g.ncols());
            let nd = f.nrows();
            let pn = &p[k + 1];
            let pa = p_times_a(pn, f, nxk);
            let pb = pn.columns(0, nd) * g;
            let h = st.h;
            let mut r_hat = h.view((nxk, nxk), (nu, nu)) + g.tr_mul(&pb.rows(0, nd).into_owned());
            r_hat = sym(&r_hat);
            let s_hat = h.view((nxk, 0), (nu, nxk)) + g.tr_mul(&pa.rows(0, nd).into_owned());
            let q_hat = h.view((0, 0), (nxk, nxk)) + a_transpose_times(f, &pa, nxk);
            let chol = r_hat.cholesky().ok_or(LqInertia { stage: k })?;
            if (0..nu).any(|i| !chol.l_dirty()[(i, i)].is_finite()) {
                return Err(LqInertia { stage: k });
            }
            let gain = -chol.solve(&s_hat);
            p[k] = sym(&(q_hat + s_hat.tr_mul(&gain)));
            factors.push(StageFactor { chol, gain, f: f.clone(), g: g.clone() });
        }
        factors.reverse();
        Ok(Self { p, stages: factors, nx })
    }

    /// Solves with gradients `gx[k]` (nx_k, k = 0..N), `gu[k]` (nu_k, k < N) and dynamics
    /// constants `c[k]` (nd_k): returns `(x, u, π)`, `π_k` the costate of `x_{k+1}` (Lagrangian
    /// `+ π_kᵀ (A x_k + B u_k + c_k − x_{k+1})`).
    #[allow(clippy::type_complexity)]
    pub fn solve(
        &self,
        gx: &[DVector<f64>],
        gu: &[DVector<f64>],
        c: &[DVector<f64>],
    ) -> (Vec<DVector<f64>>, Vec<DVector<f64>>, Vec<DVector<f64>>) {
        let n = self.stages.len();
        let mut pv = vec![DVector::zeros(0); n + 1];
        pv[n] = gx[n].clone();
        let mut kff = vec![DVector::zeros(0); n];
        for k in (0..n).rev() {
            let st = &self.stages[k];
            let nd = st.f.nrows();
            let w = self.cost_to_go_gradient(k + 1, &c[k], &pv[k + 1]);
            let r_hat = &gu[k] + st.g.tr_mul(&w.rows(0, nd).into_owned());
            let q_hat = &gx[k] + a_transpose_vec(&st.f, &w);
            kff[k] = -st.chol.solve(&r_hat);
            pv[k] = q_hat + st.gain.tr_mul(&r_hat);
        }
        let mut x = Vec::with_capacity(n + 1);
        x.push(DVector::zeros(self.nx[0]));
        let mut u = Vec::with_capacity(n);
        let mut pi = Vec::with_capacity(n);
        for k in 0..n {
            let st = &self.stages[k];
            let uk = &st.gain * &x[k] + &kff[k];
            let nd = st.f.nrows();
            let nxn = self.nx[k + 1];
            let mut xn = DVector::zeros(nxn);
            xn.rows_mut(0, nd).copy_from(&(&st.f * &x[k] + &st.g * &uk + &c[k]));
            let ns = nxn - nd;
            xn.rows_mut(nd, ns).copy_from(&x[k].rows(0, ns));
            pi.push(&self.p[k + 1] * &xn + &pv[k + 1]);
            u.push(uk);
            x.push(xn);
        }
        (x, u, pi)
    }

    /// `P_k [c; 0] + p_k` (the gradient of the cost-to-go at the state `[c; 0]`).
    fn cost_to_go_gradient(&self, k: usize, c: &DVector<f64>, p: &DVector<f64>) -> DVector<f64> {
        let nd = c.len();
        self.p[k].columns(0, nd) * c + p
    }
}

/// `Aᵀ w`.
fn a_transpose_vec(f: &DMatrix<f64>, w: &DVector<f64>) -> DVector<f64> {
    let nd = f.nrows();
    let ns = w.len() - nd;
    let mut out = f.tr_mul(&w.rows(0, nd).into_owned());
    if ns > 0 {
        let mut v = out.rows_mut(0, ns);
        v += w.rows(nd, ns);
    }
    out
}

/// `(M + Mᵀ) / 2`.
fn sym(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::sample::SplitMix64;

    /// A random problem with `nx = 2 nd` shifted states; `shift` is added to every diagonal
    /// entry of the stage Hessians (negative values make them indefinite).
    #[allow(clippy::type_complexity)]
    fn random(
        seed: u64,
        n: usize,
        nd: usize,
        nu: usize,
        shift: f64,
    ) -> (Vec<DMatrix<f64>>, Vec<DMatrix<f64>>, Vec<DMatrix<f64>>) {
        let mut rng = SplitMix64::new(seed);
        let nx = 2 * nd;
        let mut h = Vec::new();
        let mut f = Vec::new();
        let mut g = Vec::new();
        for k in 0..=n {
            let d = if k < n { nx + nu } else { nx };
            let l = DMatrix::from_fn(d, d, |_, _| rng.uniform(-1.0, 1.0));
            h.push(&l * l.transpose() * 0.2 + DMatrix::identity(d, d) * shift);
            if k < n {
                f.push(DMatrix::from_fn(nd, nx, |i, j| {
                    (if i == j { 1.0 } else { 0.0 }) + rng.uniform(-0.3, 0.3)
                }));
                g.push(DMatrix::from_fn(nd, nu, |_, _| rng.uniform(-1.0, 1.0)));
            }
        }
        (h, f, g)
    }

    /// The KKT matrix of the problem in `[u_0, x_1, u_1, ..., x_N]` and the dynamics rows, and
    /// the number of its positive eigenvalues.
    fn dense_kkt(
        h: &[DMatrix<f64>],
        f: &[DMatrix<f64>],
        g: &[DMatrix<f64>],
    ) -> (DMatrix<f64>, usize, Vec<usize>, Vec<usize>) {
        let n = f.len();
        let (nd, nx, nu) = (f[0].nrows(), f[0].ncols(), g[0].ncols());
        let mut xoff = vec![0; n + 1];
        let mut uoff = vec![0; n];
        let mut nvar = 0;
        for k in 0..=n {
            if k >= 1 {
                xoff[k] = nvar;
                nvar += nx;
            }
            if k < n {
                uoff[k] = nvar;
                nvar += nu;
            }
        }
        let m = n * nx;
        let mut kkt = DMatrix::zeros(nvar + m, nvar + m);
        for k in 0..=n {
            let idx: Vec<usize> = if k == 0 {
                (0..nu).map(|i| uoff[0] + i).collect()
            } else if k < n {
                (0..nx).map(|i| xoff[k] + i).chain((0..nu).map(|i| uoff[k] + i)).collect()
            } else {
                (0..nx).map(|i| xoff[k] + i).collect()
            };
            let off = if k == 0 { nx } else { 0 };
            for (a, &ia) in idx.iter().enumerate() {
                for (b, &ib) in idx.iter().enumerate() {
                    kkt[(ia, ib)] += h[k][(a + off, b + off)];
                }
            }
            if k < n {
                // Rows: x_{k+1} − [F x + G u; x[..nd]] = c.
                for i in 0..nx {
                    let r = nvar + k * nx + i;
                    kkt[(r, xoff[k + 1] + i)] = 1.0;
                    kkt[(xoff[k + 1] + i, r)] = 1.0;
                    if i < nd {
                        for j in 0..nu {
                            kkt[(r, uoff[k] + j)] = -g[k][(i, j)];
                            kkt[(uoff[k] + j, r)] = -g[k][(i, j)];
                        }
                        if k >= 1 {
                            for j in 0..nx {
                                kkt[(r, xoff[k] + j)] = -f[k][(i, j)];
                                kkt[(xoff[k] + j, r)] = -f[k][(i, j)];
                            }
                        }
                    } else if k >= 1 {
                        kkt[(r, xoff[k] + i - nd)] = -1.0;
                        kkt[(xoff[k] + i - nd, r)] = -1.0;
                    }
                }
            }
        }
        let eig = kkt.clone().symmetric_eigen();
        let pos = eig.eigenvalues.iter().filter(|&&v| v > 0.0).count();
        let _ = nvar;
        (kkt, pos, xoff, uoff)
    }

    /// The recursion reports a failure exactly when the KKT matrix has the wrong inertia, and
    /// otherwise solves it (against a dense LU solve), with indefinite stage Hessians.
    #[test]
    fn riccati_inertia_and_solution_match_the_dense_kkt_system() {
        let (n, nd, nu) = (6, 3, 2);
        let mut tested_wrong = 0;
        let mut tested_right = 0;
        for seed in 0..40 {
            let shift = -0.4 + 0.02 * seed as f64;
            let (h, f, g) = random(seed, n, nd, nu, shift);
            let stages: Vec<LqStage<'_>> =
                (0..=n).map(|k| LqStage { h: &h[k], f: f.get(k), g: g.get(k) }).collect();
            let (kkt, pos, xoff, uoff) = dense_kkt(&h, &f, &g);
            let nvar = n * (2 * nd + nu);
            let factor = LqFactor::new(&stages);
            assert_eq!(factor.is_ok(), pos == nvar, "seed {seed}: positive eigenvalues {pos}");
            let Ok(factor) = factor else {
                tested_wrong += 1;
                continue;
            };
            tested_right += 1;
            let mut rng = SplitMix64::new(100 + seed);
            let gx: Vec<DVector<f64>> =
                (0..=n).map(|_| DVector::from_fn(2 * nd, |_, _| rng.uniform(-1.0, 1.0))).collect();
            let gu: Vec<DVector<f64>> =
                (0..n).map(|_| DVector::from_fn(nu, |_, _| rng.uniform(-1.0, 1.0))).collect();
            let c: Vec<DVector<f64>> =
                (0..n).map(|_| DVector::from_fn(nd, |_, _| rng.uniform(-1.0, 1.0))).collect();
            let (x, u, pi) = factor.solve(&gx, &gu, &c);
            // Dense: [H Cᵀ; C 0] [z; λ] = [−g; c] with the rows x_{k+1} − A x − B u = c.
            let nx = 2 * nd;
            let mut rhs = DVector::zeros(kkt.nrows());
            for k in 0..=n {
                if k >= 1 {
                    for i in 0..nx {
                        rhs[xoff[k] + i] = -gx[k][i];
                    }
                }
                if k < n {
                    for i in 0..nu {
                        rhs[uoff[k] + i] = -gu[k][i];
                    }
                    for i in 0..nd {
                        rhs[nvar + k * nx + i] = c[k][i];
                    }
                }
            }
            let sol = kkt.lu().solve(&rhs).unwrap();
            let mut err = 0.0f64;
            for k in 0..=n {
                if k >= 1 {
                    for i in 0..nx {
                        err = err.max((sol[xoff[k] + i] - x[k][i]).abs());
                    }
                }
                if k < n {
                    for i in 0..nu {
                        err = err.max((sol[uoff[k] + i] - u[k][i]).abs());
                    }
                    // The dense multiplier of row x_{k+1} − ... has the opposite sign to π_k.
                    for i in 0..nx {
                        err = err.max((sol[nvar + k * nx + i] + pi[k][i]).abs());
                    }
                }
            }
            assert!(err < 1e-8, "seed {seed}: error {err:e}");
        }
        assert!(
            tested_wrong >= 5 && tested_right >= 5,
            "{tested_wrong} wrong, {tested_right} right"
        );
    }
}
