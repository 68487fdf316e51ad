//! The QP Hessian of the transcription: Gauss-Newton for the costs plus the projected curvature
//! of the loop-closure terms.
//!
//! The entry point here is [`HessianPlan`]. A pure Gauss-Newton Hessian `Jᵣᵀ W Jᵣ` ignores the
//! constraint curvature, in particular that of the loop terms `J_c(q)ᵀ λ` ("geometric
//! stiffness"). This plan adds it, projected. It is *not* the default: measured on
//! `problems/hybrid_arm_lift.toml` (filter SQP, QPs in the problem's variable scales), pure
//! Gauss-Newton solves N = 50 in 7 iterations and this plan needs 58 (the projection adds
//! curvature the Lagrangian does not have and shortens the steps). The slow Gauss-Newton runs
//! that motivated it came from inaccurate QP solutions along the nearly free actuator/loop-force
//! split of the light actuator links, not from the missing curvature (see [`crate::sqp`]).
//!
//! We add the exact curvature of the loop terms of the Lagrangian at every knot k,
//!
//! ```text
//!   ℓ_k(q, λ) = μ_kᵀ φ(q) − ν_kᵀ J_c(q)ᵀ λ,
//!   C_k = [ ∇²_q(μ_kᵀφ) − ∇²_q(λ_kᵀ J_c ν_k)    −(D_ν J_c)ᵀ ]
//!         [ −D_ν J_c                             0           ]
//! ```
//!
//! (ν_k, μ_k the multipliers of the dynamics and loop rows, `D_ν J_c = Σ_i ν_i ∂J_c/∂q_i`), on the
//! variables of each group of loops that share joints, and project every block onto the positive
//! semidefinite cone (eigenvalues clipped at 0, as acados' `reg_project`), so the QP stays convex.
//! `∇²_q(μᵀφ)` is analytic ([`crate::algorithms::compute_loop_jacobian_transpose_derivative`]);
//! the third-order term and `D_ν J_c` are central differences of analytic derivatives. The
//! second-order terms of the RNEA itself are left out, as in Gauss-Newton.

use super::layout::Layout;
use super::problem::LiftProblem;
use crate::algorithms::{compute_loop_jacobian, compute_loop_jacobian_transpose_derivative};
use crate::model::{Data, Model};
use crate::nlp::SparsityPattern;
use nalgebra::{DMatrix, DVector};

/// Joints and loop rows of one group of loops that share joints.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LoopGroup {
    /// Joints moved by the group's loops (σ ≠ 0), sorted.
    pub joints: Vec<usize>,
    /// The group's loop rows, sorted.
    pub rows: Vec<usize>,
}

/// Groups the loops of `model` by shared joints.
pub fn loop_groups(model: &Model) -> Vec<LoopGroup> {
    let patterns = super::layout::BlockPatterns::new(model);
    let mut groups: Vec<LoopGroup> = Vec::new();
    for l in model.loops() {
        let rows: Vec<usize> = (l.row_offset..l.row_offset + l.axes.len()).collect();
        let mut joints: Vec<usize> =
            patterns.jc.iter().filter(|(r, _)| rows.contains(r)).map(|&(_, j)| j).collect();
        joints.sort_unstable();
        joints.dedup();
        let mut g = LoopGroup { joints, rows };
        // Merge every existing group that shares a joint.
        let mut i = 0;
        while i < groups.len() {
            if groups[i].joints.iter().any(|j| g.joints.contains(j)) {
                let other = groups.swap_remove(i);
                g.joints.extend(other.joints);
                g.rows.extend(other.rows);
                g.joints.sort_unstable();
                g.joints.dedup();
                g.rows.sort_unstable();
            } else {
                i += 1;
            }
        }
        groups.push(g);
    }
    groups
}

/// The Hessian pattern (lower triangle, duplicates summed) and how to fill it.
#[derive(Clone, Debug)]
pub struct HessianPlan {
    /// The pattern.
    pub pattern: SparsityPattern,
    /// Loop groups.
    pub groups: Vec<LoopGroup>,
    /// Start of each knot's curvature entries (N + 2 entries; knot 0 has none).
    pub curvature_offsets: Vec<usize>,
    /// Start of the Gauss-Newton entries.
    pub gn_offset: usize,
}

impl HessianPlan {
    /// The plan for the transcription with `layout`; `gn` is the Gauss-Newton pattern (lower
    /// triangle) appended after the curvature blocks.
    pub fn new(model: &Model, layout: &Layout, gn: &SparsityPattern) -> Self {
        let groups = loop_groups(model);
        let mut p = SparsityPattern::new();
        let mut offsets = vec![0usize];
        for k in 1..=layout.n {
            for g in &groups {
                let vars = group_variables(layout, g, k);
                for (a, &va) in vars.iter().enumerate() {
                    for &vb in &vars[..=a] {
                        p.push(va.max(vb), va.min(vb));
                    }
                }
            }
            offsets.push(p.len());
        }
        let gn_offset = p.len();
        for (&r, &c) in gn.rows.iter().zip(&gn.cols) {
            p.push(r, c);
        }
        Self { pattern: p, groups, curvature_offsets: offsets, gn_offset }
    }
}

/// NLP variable indices of a group at knot k: its joints' q_k, then its rows' λ_k (k < N).
pub fn group_variables(layout: &Layout, g: &LoopGroup, k: usize) -> Vec<usize> {
    let mut v: Vec<usize> = g.joints.iter().map(|&j| layout.q(k) + j).collect();
    if k < layout.n {
        v.extend(g.rows.iter().map(|&r| layout.lambda(k) + r));
    }
    v
}

/// The projected curvature block of one group at one knot, in [`group_variables`] order
/// (full symmetric, PSD).
pub fn group_curvature(
    model: &Model,
    data: &mut Data,
    g: &LoopGroup,
    q: &[f64],
    mu: &[f64],
    nu: Option<&[f64]>,
    lambda: Option<&[f64]>,
) -> Result<DMatrix<f64>, crate::Error> {
    let c = raw_group_curvature(model, data, g, q, mu, nu, lambda)?;
    let eig = c.symmetric_eigen();
    let mut vals = eig.eigenvalues.clone();
    for v in vals.iter_mut() {
        *v = v.max(0.0);
    }
    let v = &eig.eigenvectors;
    Ok(v * DMatrix::from_diagonal(&vals) * v.transpose())
}

/// The curvature block `C_k` of one group before projection (symmetric, indefinite).
pub fn raw_group_curvature(
    model: &Model,
    data: &mut Data,
    g: &LoopGroup,
    q: &[f64],
    mu: &[f64],
    nu: Option<&[f64]>,
    lambda: Option<&[f64]>,
) -> Result<DMatrix<f64>, crate::Error> {
    let nj = g.joints.len();
    let nr = if lambda.is_some() { g.rows.len() } else { 0 };
    let mut c = DMatrix::zeros(nj + nr, nj + nr);
    // ∇²(μᵀφ), analytic.
    compute_loop_jacobian_transpose_derivative(model, data, q, mu)?;
    for (a, &ja) in g.joints.iter().enumerate() {
        for (b, &jb) in g.joints.iter().enumerate() {
            c[(a, b)] = data.djtl_dq[(ja, jb)];
        }
    }
    if let (Some(nu), Some(lambda)) = (nu, lambda) {
        let nu_v = DVector::from_column_slice(nu);
        let scale = nu_v.amax();
        if scale > 0.0 {
            // −∇²_q(λᵀ J ν): central differences of ∇_q(λᵀ J ν) = ∇²(λᵀφ) ν.
            let mut qp = q.to_vec();
            for (b, &jb) in g.joints.iter().enumerate() {
                let h = 1e-6 * q[jb].abs().max(1.0);
                qp[jb] = q[jb] + h;
                compute_loop_jacobian_transpose_derivative(model, data, &qp, lambda)?;
                let gp = &data.djtl_dq * &nu_v;
                qp[jb] = q[jb] - h;
                compute_loop_jacobian_transpose_derivative(model, data, &qp, lambda)?;
                let gm = &data.djtl_dq * &nu_v;
                qp[jb] = q[jb];
                for (a, &ja) in g.joints.iter().enumerate() {
                    c[(a, b)] -= (gp[ja] - gm[ja]) / (2.0 * h);
                }
            }
            // −D_ν J_c: central differences of J_c along ν.
            let h = 1e-6 / scale;
            let qp: Vec<f64> = q.iter().zip(nu).map(|(x, n)| x + h * n).collect();
            let qm: Vec<f64> = q.iter().zip(nu).map(|(x, n)| x - h * n).collect();
            compute_loop_jacobian(model, data, &qp)?;
            let jp = data.loop_jacobian.clone();
            compute_loop_jacobian(model, data, &qm)?;
            for (r, &row) in g.rows.iter().enumerate() {
                for (a, &ja) in g.joints.iter().enumerate() {
                    let d = -(jp[(row, ja)] - data.loop_jacobian[(row, ja)]) / (2.0 * h);
                    c[(nj + r, a)] = d;
                    c[(a, nj + r)] = d;
                }
            }
        }
    }
    Ok((&c + c.transpose()) * 0.5)
}

/// Multipliers of knot k from the constraint multipliers (ν_k of the dynamics rows of stage k,
/// k < N; μ_k of the loop rows of stage k − 1, k ≥ 1).
pub fn knot_multipliers<'a>(
    layout: &Layout,
    lambda: &'a [f64],
    k: usize,
) -> (Option<&'a [f64]>, &'a [f64]) {
    let nu = (k < layout.n).then(|| &lambda[layout.dyn_row(k)..layout.dyn_row(k) + layout.nv]);
    let mu_start = layout.dyn_row(k - 1) + 3 * layout.nv;
    (nu, &lambda[mu_start..mu_start + layout.nc])
}

/// Writes the curvature entries of knot k (pattern order of [`HessianPlan::new`]).
#[allow(clippy::too_many_arguments)]
pub fn knot_curvature_values(
    problem: &LiftProblem,
    plan: &HessianPlan,
    layout: &Layout,
    data: &mut Data,
    x: &[f64],
    lambda_mult: &[f64],
    k: usize,
    out: &mut [f64],
) -> Result<(), crate::Error> {
    let q = &x[layout.q(k)..layout.q(k) + layout.nv];
    let (nu, mu) = knot_multipliers(layout, lambda_mult, k);
    let lam = (k < layout.n).then(|| &x[layout.lambda(k)..layout.lambda(k) + layout.nc]);
    let mut e = 0;
    for g in &plan.groups {
        let c = group_curvature(&problem.model, data, g, q, mu, nu, lam)?;
        let n = c.nrows();
        for a in 0..n {
            for b in 0..=a {
                out[e] = c[(a, b)];
                e += 1;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::sample::{branched_tree_with_loop, random_state, SplitMix64};
    use crate::numdiff::{jacobian_central, relative_error};

    /// C equals the Hessian of ℓ(q, λ) = μᵀφ(q) − νᵀ J_c(q)ᵀ λ on the group's variables, by central
    /// differences of the analytic gradient (∇_q ℓ = J_cᵀμ − ∇²(λᵀφ)ν, ∇_λ ℓ = −J_c ν).
    #[test]
    fn raw_curvature_is_the_hessian_of_the_loop_lagrangian() {
        let model = branched_tree_with_loop().unwrap();
        let groups = loop_groups(&model);
        assert_eq!(groups.len(), 1);
        let g = &groups[0];
        let mut data = model.create_data();
        let mut fd = model.create_data();
        let mut rng = SplitMix64::new(4);
        for seed in 0..5 {
            let (q, nu, _) = random_state(&model, seed);
            let nc = model.n_loop_rows();
            let mu: Vec<f64> = (0..nc).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let lambda: Vec<f64> = (0..nc).map(|_| rng.uniform(-50.0, 50.0)).collect();
            let c = raw_group_curvature(
                &model,
                &mut data,
                g,
                q.as_slice(),
                &mu,
                Some(nu.as_slice()),
                Some(&lambda),
            )
            .unwrap();
            let nj = g.joints.len();
            let z0: Vec<f64> =
                g.joints.iter().map(|&j| q[j]).chain(g.rows.iter().map(|&r| lambda[r])).collect();
            let grad = |z: &DVector<f64>, out: &mut DVector<f64>| {
                let mut qq = q.clone();
                let mut ll = lambda.clone();
                for (a, &j) in g.joints.iter().enumerate() {
                    qq[j] = z[a];
                }
                for (b, &r) in g.rows.iter().enumerate() {
                    ll[r] = z[nj + b];
                }
                compute_loop_jacobian(&model, &mut fd, qq.as_slice()).unwrap();
                let jtmu = fd.loop_jacobian.transpose() * DVector::from_column_slice(&mu);
                let jnu = &fd.loop_jacobian * &nu;
                compute_loop_jacobian_transpose_derivative(&model, &mut fd, qq.as_slice(), &ll)
                    .unwrap();
                let hnu = &fd.djtl_dq * &nu;
                for (a, &j) in g.joints.iter().enumerate() {
                    out[a] = jtmu[j] - hnu[j];
                }
                for (b, &r) in g.rows.iter().enumerate() {
                    out[nj + b] = -jnu[r];
                }
            };
            let h = jacobian_central(grad, &DVector::from_vec(z0), nj + g.rows.len());
            let hs = (&h + h.transpose()) * 0.5;
            assert!(relative_error(&c, &hs) < 1e-6, "seed {seed}: {:e}", relative_error(&c, &hs));
        }
    }
}
