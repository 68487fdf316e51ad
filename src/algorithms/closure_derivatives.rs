//! Derivative of the loop-closure force term `J_c(q)ᵀ λ` with respect to q.
//!
//! `J_cᵀ λ` is the gradient of `g(q) = λᵀ φ(q)`, so its derivative is the (symmetric) Hessian of
//! `g`. Per loop, `g = m · (p − o) + const` with `m = R μ`, `μ = Σ_i λ_i a_i` (a force in the
//! reference frame, newtons). With `s_k = v0_k + ω_k × p` the world axis of joint `k` evaluated
//! at the point, `σ_k = χ_P(k) − χ_R(k)` (see [`super::closure`]) and `[j ≺ k]` for "j is a strict
//! ancestor of k":
//!
//! `∂²g/∂q_k∂q_j = σ_k ( χ_R(j) (ω_j × m)·s_k + m·([j ≺ k] (ω_j × s_k − ω_k × s_j)
//!                      + χ_P(j) ω_k × s_j) )`,
//!
//! which vanishes when either joint moves both bodies (a rigid motion of the whole loop).

use super::closure::{axis_at, loop_geometry};
use super::kinematics::{compute_joint_axes, forward_kinematics};
use crate::model::{Data, Model};
use crate::Error;
use nalgebra::Vector3;

/// ∂(J_c(q)ᵀ λ)/∂q (nv × nv, symmetric) for loop forces `λ` (one per loop row, N).
/// Writes `data.djtl_dq`, the forward kinematics and `data.o_s`.
pub fn compute_loop_jacobian_transpose_derivative(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    lambda: &[f64],
) -> Result<(), Error> {
    if lambda.len() != model.n_loop_rows() {
        return Err(Error::Dimension {
            what: "loop forces λ (one per loop row)",
            expected: model.n_loop_rows(),
            got: lambda.len(),
        });
    }
    forward_kinematics(model, data, q)?;
    compute_joint_axes(model, data);
    data.djtl_dq.fill(0.0);
    let joints = model.joints();
    for l in model.loops() {
        let (p, r, _) = loop_geometry(model, data, l);
        let mut mu = Vector3::zeros();
        for (i, a) in l.axes.iter().enumerate() {
            mu += a * lambda[l.row_offset + i];
        }
        let m = r * mu;
        // Joints on exactly one of the two paths; scratch3 holds σ_k (x) and χ_P, χ_R (y, z).
        data.scratch_joints.clear();
        let paths = [
            (model.frames()[l.point_frame].parent, 1usize),
            (model.frames()[l.reference_frame].parent, 2usize),
        ];
        for (start, which) in paths {
            let mut k = start;
            while let Some(j) = k {
                if !data.scratch_joints.contains(&j) {
                    data.scratch_joints.push(j);
                    data.scratch3[j] = Vector3::zeros();
                }
                data.scratch3[j][which] = 1.0;
                k = joints[j].parent;
            }
        }
        let n = data.scratch_joints.len();
        for a in 0..n {
            let k = data.scratch_joints[a];
            let (chi_p_k, chi_r_k) = (data.scratch3[k][1], data.scratch3[k][2]);
            let sigma_k = chi_p_k - chi_r_k;
            if sigma_k == 0.0 {
                continue;
            }
            let sk = axis_at(&data.o_s[k], &p);
            let wk = Vector3::new(data.o_s[k][3], data.o_s[k][4], data.o_s[k][5]);
            for b in 0..n {
                let j = data.scratch_joints[b];
                let (chi_p_j, chi_r_j) = (data.scratch3[j][1], data.scratch3[j][2]);
                if chi_p_j == chi_r_j {
                    continue;
                }
                let sj = axis_at(&data.o_s[j], &p);
                let wj = Vector3::new(data.o_s[j][3], data.o_s[j][4], data.o_s[j][5]);
                let mut h = 0.0;
                if chi_r_j != 0.0 {
                    h += wj.cross(&m).dot(&sk);
                }
                if j != k && model.supports(j, k) {
                    h += m.dot(&(wj.cross(&sk) - wk.cross(&sj)));
                }
                if chi_p_j != 0.0 {
                    h += m.dot(&wk.cross(&sj));
                }
                data.djtl_dq[(k, j)] += sigma_k * h;
            }
        }
        for &j in &data.scratch_joints {
            data.scratch3[j] = Vector3::zeros();
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::compute_loop_jacobian;
    use crate::model::sample::{branched_tree_with_loop, random_state, SplitMix64};
    use crate::numdiff::{jacobian_central, relative_error};
    use nalgebra::DVector;

    #[test]
    fn derivative_of_jacobian_transpose_times_lambda_matches_finite_differences() {
        let model = branched_tree_with_loop().unwrap();
        let mut data = model.create_data();
        let mut fd = model.create_data();
        let mut rng = SplitMix64::new(11);
        for seed in 0..10 {
            let (q, _, _) = random_state(&model, seed);
            let lambda: Vec<f64> =
                (0..model.n_loop_rows()).map(|_| rng.uniform(-50.0, 50.0)).collect();
            compute_loop_jacobian_transpose_derivative(&model, &mut data, q.as_slice(), &lambda)
                .unwrap();
            let l = DVector::from_column_slice(&lambda);
            let num = jacobian_central(
                |x: &DVector<f64>, out: &mut DVector<f64>| {
                    compute_loop_jacobian(&model, &mut fd, x.as_slice()).unwrap();
                    out.copy_from(&(fd.loop_jacobian.transpose() * &l));
                },
                &q,
                model.nv(),
            );
            assert!(relative_error(&data.djtl_dq, &num) < 1e-8, "seed {seed}");
            let asym = (&data.djtl_dq - data.djtl_dq.transpose()).amax();
            assert!(asym < 1e-12 * data.djtl_dq.amax().max(1.0));
        }
    }
}
