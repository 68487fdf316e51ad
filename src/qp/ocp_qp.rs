//! Optimal-control-structured QPs (OCP-QPs) and their conversion to a [`SparseQp`].
//!
//! The entry point here is [`OcpQp`]: stages k = 0..N with state x_k (x_0 given) and control u_k
//! (k < N),
//!
//! ```text
//!   min  Σ_k ½ x_kᵀ Q_k x_k + u_kᵀ S_k x_k + ½ u_kᵀ R_k u_k + q_kᵀ x_k + r_kᵀ u_k
//!   s.t. x_{k+1} = A_k x_k + B_k u_k + b_k,        x_0 = given,
//!        lbu_k ≤ u_k ≤ ubu_k,   lg_k ≤ C_k x_k + D_k u_k ≤ ug_k.
//! ```
//!
//! It is solved by [`super::ocp_ipm::solve_ocp_qp`] in O(N) with a Riccati recursion.

use super::{CscMatrix, SparseQp};
use nalgebra::{DMatrix, DVector};

/// One stage of an [`OcpQp`]. The last stage (k = N) has no control and no dynamics.
#[derive(Clone, Debug, PartialEq)]
pub struct OcpStage {
    /// State Hessian Q (nx × nx, symmetric).
    pub q_mat: DMatrix<f64>,
    /// Cross term S (nu × nx).
    pub s_mat: DMatrix<f64>,
    /// Control Hessian R (nu × nu, symmetric).
    pub r_mat: DMatrix<f64>,
    /// State gradient q (nx).
    pub q_vec: DVector<f64>,
    /// Control gradient r (nu).
    pub r_vec: DVector<f64>,
    /// Dynamics A (nx_{k+1} × nx); empty for the last stage.
    pub a: DMatrix<f64>,
    /// Dynamics B (nx_{k+1} × nu).
    pub b: DMatrix<f64>,
    /// Dynamics offset b (nx_{k+1}).
    pub b_vec: DVector<f64>,
    /// Control lower bounds (±inf allowed).
    pub lbu: DVector<f64>,
    /// Control upper bounds.
    pub ubu: DVector<f64>,
    /// General constraint C (ng × nx).
    pub c: DMatrix<f64>,
    /// General constraint D (ng × nu).
    pub d: DMatrix<f64>,
    /// General lower bounds (±inf allowed).
    pub lg: DVector<f64>,
    /// General upper bounds.
    pub ug: DVector<f64>,
    /// Softness `σ = 1/ρ ≥ 0` of each control bound (both sides): `lbu − t ≤ u ≤ ubu + t`
    /// with the cost `½ ρ t²` instead of the hard bound; 0 (the default) keeps it hard.
    pub soft_u: DVector<f64>,
    /// Softness of each general row (see [`OcpStage::soft_u`]).
    pub soft_g: DVector<f64>,
}

impl OcpStage {
    /// A stage with zero data of the given sizes (`nx_next` = 0 for the last stage).
    pub fn zeros(nx: usize, nu: usize, nx_next: usize, ng: usize) -> Self {
        Self {
            q_mat: DMatrix::zeros(nx, nx),
            s_mat: DMatrix::zeros(nu, nx),
            r_mat: DMatrix::zeros(nu, nu),
            q_vec: DVector::zeros(nx),
            r_vec: DVector::zeros(nu),
            a: DMatrix::zeros(nx_next, nx),
            b: DMatrix::zeros(nx_next, nu),
            b_vec: DVector::zeros(nx_next),
            lbu: DVector::from_element(nu, f64::NEG_INFINITY),
            ubu: DVector::from_element(nu, f64::INFINITY),
            c: DMatrix::zeros(ng, nx),
            d: DMatrix::zeros(ng, nu),
            lg: DVector::from_element(ng, f64::NEG_INFINITY),
            ug: DVector::from_element(ng, f64::INFINITY),
            soft_u: DVector::zeros(nu),
            soft_g: DVector::zeros(ng),
        }
    }

    /// State dimension.
    pub fn nx(&self) -> usize {
        self.q_mat.nrows()
    }

    /// Control dimension.
    pub fn nu(&self) -> usize {
        self.r_mat.nrows()
    }

    /// General constraint rows.
    pub fn ng(&self) -> usize {
        self.c.nrows()
    }
}

/// An OCP-structured QP.
#[derive(Clone, Debug, PartialEq)]
pub struct OcpQp {
    /// Stages 0..=N.
    pub stages: Vec<OcpStage>,
    /// The given initial state x_0.
    pub x0: DVector<f64>,
}

/// Primal-dual solution of an [`OcpQp`].
#[derive(Clone, Debug, PartialEq, Default)]
pub struct OcpSolution {
    /// States x_0..x_N.
    pub x: Vec<DVector<f64>>,
    /// Controls u_0..u_{N−1}.
    pub u: Vec<DVector<f64>>,
    /// Dynamics multipliers π_1..π_N (π_{k+1} of `x_{k+1} = A x_k + B u_k + b`), convention:
    /// Lagrangian `+ π_{k+1}ᵀ (A x_k + B u_k + b − x_{k+1})`.
    pub pi: Vec<DVector<f64>>,
    /// Multipliers of `u ≤ ubu` (≥ 0) minus those of `u ≥ lbu`, per stage: the net multiplier
    /// `z_u` with Lagrangian `+ z_uᵀ u` (positive at the upper bound).
    pub z_u: Vec<DVector<f64>>,
    /// Net multipliers of the general rows (positive at the upper bound).
    pub z_g: Vec<DVector<f64>>,
    /// Interior-point iterations.
    pub iterations: usize,
}

impl OcpQp {
    /// Number of stages N (intervals).
    pub fn horizon(&self) -> usize {
        self.stages.len().saturating_sub(1)
    }

    /// The same QP as a [`SparseQp`] in the variables `[u_0, x_1, u_1, x_2, ..., x_N]`
    /// (x_0 eliminated), for cross-checks with a general QP solver. General rows come first in
    /// the constraint rows of each stage, then the dynamics.
    ///
    /// Long: one pass over the stages writes cost, bounds and rows into shared triplet lists.
    pub fn to_sparse(&self) -> SparseQp {
        let n_stages = self.horizon();
        // Variable offsets.
        let mut xoff = vec![usize::MAX; n_stages + 1];
        let mut uoff = vec![0usize; n_stages];
        let mut n = 0;
        for k in 0..=n_stages {
            if k >= 1 {
                xoff[k] = n;
                n += self.stages[k].nx();
            }
            if k < n_stages {
                uoff[k] = n;
                n += self.stages[k].nu();
            }
        }
        let mut p_tr: Vec<(usize, usize, f64)> = Vec::new();
        let mut q = vec![0.0; n];
        let mut a_tr: Vec<(usize, usize, f64)> = Vec::new();
        let mut l = Vec::new();
        let mut u = Vec::new();
        let mut lb = vec![f64::NEG_INFINITY; n];
        let mut ub = vec![f64::INFINITY; n];
        let x0 = &self.x0;
        let mut row = 0;
        for (k, st) in self.stages.iter().enumerate() {
            let (nx, nu) = (st.nx(), st.nu());
            // Cost; x_0 terms go into constants / the u gradient.
            if k >= 1 {
                for i in 0..nx {
                    q[xoff[k] + i] += st.q_vec[i];
                    for j in i..nx {
                        p_tr.push((xoff[k] + i, xoff[k] + j, st.q_mat[(i, j)]));
                    }
                }
            }
            if k < n_stages {
                let sx0 = &st.s_mat * x0;
                for i in 0..nu {
                    q[uoff[k] + i] += st.r_vec[i] + if k == 0 { sx0[i] } else { 0.0 };
                    for j in i..nu {
                        p_tr.push((uoff[k] + i, uoff[k] + j, st.r_mat[(i, j)]));
                    }
                    if k >= 1 {
                        for j in 0..nx {
                            // S is (u, x): upper triangle entry (x_j, u_i) since x_k precedes u_k.
                            p_tr.push((xoff[k] + j, uoff[k] + i, st.s_mat[(i, j)]));
                        }
                    }
                    lb[uoff[k] + i] = st.lbu[i];
                    ub[uoff[k] + i] = st.ubu[i];
                }
            }
            // General rows.
            for g in 0..st.ng() {
                let mut off = 0.0;
                for j in 0..nx {
                    if k >= 1 {
                        a_tr.push((row, xoff[k] + j, st.c[(g, j)]));
                    } else {
                        off += st.c[(g, j)] * x0[j];
                    }
                }
                if k < n_stages {
                    for j in 0..nu {
                        a_tr.push((row, uoff[k] + j, st.d[(g, j)]));
                    }
                }
                l.push(st.lg[g] - off);
                u.push(st.ug[g] - off);
                row += 1;
            }
            // Dynamics: A x_k + B u_k − x_{k+1} = −b.
            if k < n_stages {
                let nxn = st.a.nrows();
                let ax0 = &st.a * x0;
                for i in 0..nxn {
                    let mut rhs = -st.b_vec[i];
                    if k >= 1 {
                        for j in 0..nx {
                            a_tr.push((row, xoff[k] + j, st.a[(i, j)]));
                        }
                    } else {
                        rhs -= ax0[i];
                    }
                    for j in 0..nu {
                        a_tr.push((row, uoff[k] + j, st.b[(i, j)]));
                    }
                    a_tr.push((row, xoff[k + 1] + i, -1.0));
                    l.push(rhs);
                    u.push(rhs);
                    row += 1;
                }
            }
        }
        let m = row;
        let build = |nr: usize, nc: usize, tr: &[(usize, usize, f64)]| {
            let rows: Vec<usize> = tr.iter().map(|t| t.0).collect();
            let cols: Vec<usize> = tr.iter().map(|t| t.1).collect();
            let (mut mat, map) = CscMatrix::from_triplets(nr, nc, &rows, &cols)
                .unwrap_or_else(|_| (CscMatrix::empty(nr, nc), Vec::new()));
            mat.nzval.iter_mut().for_each(|v| *v = 0.0);
            for (t, &slot) in tr.iter().zip(&map) {
                mat.nzval[slot] += t.2;
            }
            mat
        };
        let p = build(n, n, &p_tr);
        let a = build(m, n, &a_tr);
        let mut qp = SparseQp::new(p, a);
        qp.q = q;
        qp.l = l;
        qp.u = u;
        qp.lb = lb;
        qp.ub = ub;
        qp
    }
}
