//! Second derivative of the RNEA in the velocities, contracted with a multiplier:
//! `∂²(νᵀ τ(q, v, a)) / ∂v²` (nv × nv, symmetric; it depends on q and ν only, since τ is
//! quadratic in v).
//!
//! With world motion axes `S_j`, world inertias `Y_i`, `w_i = Σ_{j ⪯ i} ν_j S_j` (the body
//! velocity that joint velocities ν would give) and `v_i = J_i v`, the velocity terms of the
//! RNEA give `νᵀτ = Σ_i w_iᵀ (Y_i c_i + v_i ×* Y_i v_i)` with `c_i = Σ_{j ⪯ i} (v_j × S_j) q̇_j`.
//! - `w_iᵀ (v ×* Y_i v) = vᵀ B_i v` with `B_i = crm(w_i)ᵀ Y_i`, whose Hessian is
//!   `J_iᵀ (B_i + B_iᵀ) J_i`; summed over bodies, entry `(l, m)` for `l ⪯ m` is `S_lᵀ K_m S_m`
//!   with `K_m = Σ_{i in subtree(m)} (B_i + B_iᵀ)`;
//! - `Σ_i (Y_i w_i)ᵀ c_i = Σ_j q̇_j (S_j ×* H_j)ᵀ v_j` with `H_j = Σ_{i in subtree(j)} Y_i w_i`,
//!   which adds `r_{jl} = S_lᵀ (S_j ×* H_j)` to entries `(j, l)` and `(l, j)` for `l ≺ j`.
//!
//! Cost O(n · depth) 6-vector products, like the first derivatives.

use super::crba::world_inertia_terms;
use super::kinematics::{compute_joint_axes, forward_kinematics};
use crate::model::{Data, Model};
use crate::spatial::{Force, Motion};
use crate::Error;
use nalgebra::{DMatrix, Matrix6, Vector6};

/// `crm(w)` for `w = [v; ω]` (linear first): `crm(w) x = w × x`.
fn crm(w: &Vector6<f64>) -> Matrix6<f64> {
    let v = nalgebra::Vector3::new(w[0], w[1], w[2]);
    let om = nalgebra::Vector3::new(w[3], w[4], w[5]);
    let (so, sv) = (crate::spatial::skew(&om), crate::spatial::skew(&v));
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&so);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&sv);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&so);
    m
}

/// `∂²(νᵀ τ)/∂v²` at `q` for the multiplier `nu` (one per joint), written into `out`
/// (nv × nv). Writes `data.o_mi` (forward kinematics) and `data.o_s`.
pub fn compute_rnea_velocity_hessian(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    nu: &[f64],
    out: &mut DMatrix<f64>,
) -> Result<(), Error> {
    model.check_size("ν", nu.len())?;
    let n = model.nv();
    if out.shape() != (n, n) {
        return Err(Error::Dimension {
            what: "velocity Hessian (nv × nv)",
            expected: n * n,
            got: out.len(),
        });
    }
    forward_kinematics(model, data, q)?;
    compute_joint_axes(model, data);
    let joints = model.joints();
    let mut w = vec![Vector6::zeros(); n];
    let mut k_sub = vec![Matrix6::zeros(); n];
    let mut h_sub = vec![Vector6::zeros(); n];
    for i in 0..n {
        let wp = joints[i].parent.map_or_else(Vector6::zeros, |p| w[p]);
        w[i] = wp + data.o_s[i] * nu[i];
        let t = world_inertia_terms(&model.inertias()[i], &data.o_mi[i]);
        let y = Matrix6::from_fn(|r, c| t.inertia_mul(&Vector6::ith(c, 1.0))[r]);
        let b = crm(&w[i]).transpose() * y;
        k_sub[i] = b + b.transpose();
        h_sub[i] = y * w[i];
    }
    for i in (0..n).rev() {
        if let Some(p) = joints[i].parent {
            let (k, h) = (k_sub[i], h_sub[i]);
            k_sub[p] += k;
            h_sub[p] += h;
        }
    }
    out.fill(0.0);
    for m in 0..n {
        let sm = data.o_s[m];
        let ks = k_sub[m] * sm;
        let c = Motion::from_vector(&sm).cross_force(&Force::from_vector(&h_sub[m])).to_vector();
        let mut l = Some(m);
        while let Some(ll) = l {
            let sl = &data.o_s[ll];
            let a = sl.dot(&ks);
            out[(ll, m)] += a;
            if ll != m {
                out[(m, ll)] += a;
                let r = sl.dot(&c);
                out[(m, ll)] += r;
                out[(ll, m)] += r;
            }
            l = joints[ll].parent;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::compute_rnea_derivatives;
    use crate::model::sample::{branched_tree, random_state};
    use crate::numdiff::{jacobian_central, relative_error};
    use nalgebra::DVector;

    /// Against central differences of the analytic `∂τ/∂vᵀ ν` in v.
    #[test]
    fn velocity_hessian_matches_finite_differences_of_the_first_derivative() {
        let model = branched_tree().unwrap();
        let n = model.nv();
        let mut data = model.create_data();
        let mut fd = model.create_data();
        for seed in 0..8 {
            let (q, v, a) = random_state(&model, seed);
            let nu: Vec<f64> = (0..n).map(|i| ((i * 7 + seed as usize) % 5) as f64 - 2.0).collect();
            let mut h = DMatrix::zeros(n, n);
            compute_rnea_velocity_hessian(&model, &mut data, q.as_slice(), &nu, &mut h).unwrap();
            let nuv = DVector::from_column_slice(&nu);
            let reference = jacobian_central(
                |vv, out| {
                    compute_rnea_derivatives(
                        &model,
                        &mut fd,
                        q.as_slice(),
                        vv.as_slice(),
                        a.as_slice(),
                    )
                    .unwrap();
                    out.copy_from(&fd.dtau_dv.tr_mul(&nuv));
                },
                &v,
                n,
            );
            let err = relative_error(&h, &reference);
            assert!(err < 1e-7, "seed {seed}: relative error {err:e}");
            assert!((&h - h.transpose()).amax() <= 1e-12 * h.amax().max(1.0));
            assert!(h.amax() > 1e-3, "seed {seed}: trivial Hessian");
        }
    }
}
