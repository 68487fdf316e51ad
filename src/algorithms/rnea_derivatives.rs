//! Analytical partial derivatives of the RNEA: ∂τ/∂q, ∂τ/∂v (and ∂τ/∂a = M).
//!
//! A recursive algorithm in the spirit of Carpentier and Mansard (RSS 2018), formulated in the
//! world frame. With `S_k` the world motion axis of joint `k`, `λ(k)` its parent, and world
//! velocities/accelerations `v_i`, `a_i` (gravity included):
//!
//! - perturbing `q_k` moves the subtree of `k` rigidly by `S_k`, and adds to every velocity below
//!   `k` the offset `ψ_k = v_λ(k) × S_k` and to every acceleration `φ_k = a_λ(k) × S_k +
//!   v_λ(k) × ψ_k` (plus a term `ψ_k × v_i` that the operator `B` below absorbs);
//! - the body force `f_i = Y_i a_i + v_i ×* Y_i v_i` then varies as
//!   `∂f_i/∂q_k = S_k ×* f_i + Y_i φ_k + B_i ψ_k`, with
//!   `B_i = v_i ×* Y_i − Y_i v_i× + (Y_i v_i)×̄*` (where `h ×̄* x := x ×* h`),
//!   and `∂f_i/∂q̇_k = B_i S_k + 2 Y_i ψ_k`;
//! - summing over subtrees (`Y^C`, `B^C`, `F`) and using `(S_k × S_j)·F = −S_j·(S_k ×* F)`:
//!   for `k` an ancestor of (or equal to) `j`,
//!   `∂τ_j/∂q_k = S_jᵀ (Y^C_j φ_k + B^C_j ψ_k)`, `∂τ_k/∂q_j = S_kᵀ (S_j ×* F_j + Y^C_j φ_j +
//!   B^C_j ψ_j)`, `∂τ_j/∂q̇_k = S_jᵀ (B^C_j S_k + 2 Y^C_j ψ_k)`,
//!   `∂τ_k/∂q̇_j = S_kᵀ (B^C_j S_j + 2 Y^C_j ψ_j)`, and `M_jk = S_jᵀ Y^C_j S_k`.
//!
//! `B` only has right-hand blocks, so it is stored as two 3×3 matrices
//! ([`crate::model::SubtreeTerms`]). Cost: O(n) 3×3 products plus O(n·depth) 6-vector dot products.

use super::crba::world_inertia_terms;
use super::kinematics::{local_placement, world_axis};
use crate::model::{Data, Model};
use crate::spatial::{skew, Force, Motion};
use crate::Error;
use nalgebra::{Vector3, Vector6};

/// Analytical derivatives of [`crate::algorithms::rnea`] at `(q, v, a)`.
///
/// Writes `data.dtau_dq` and `data.dtau_dv` (nv × nv, row i = τ_i), `data.mass_matrix` (= ∂τ/∂a),
/// `data.tau`, and the world-frame scratch `data.o_mi`, `data.o_s`, `data.o_v`, `data.o_a`,
/// `data.psi`, `data.phi`, `data.o_sub`.
pub fn compute_rnea_derivatives(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<(), Error> {
    derivatives_impl(model, data, q, v, a, None)
}

/// [`compute_rnea_derivatives`] with external forces `f_ext[i]` on the body of joint `i`, in that
/// joint's frame (as [`crate::algorithms::rnea_with_external_forces`]); the forces are fixed in the
/// body, so they rotate with it.
pub fn compute_rnea_derivatives_with_external_forces(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    f_ext: &[Force],
) -> Result<(), Error> {
    if f_ext.len() != model.nv() {
        return Err(Error::Dimension {
            what: "external forces (one per joint)",
            expected: model.nv(),
            got: f_ext.len(),
        });
    }
    derivatives_impl(model, data, q, v, a, Some(f_ext))
}

#[inline]
fn lin(x: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(x[0], x[1], x[2])
}

#[inline]
fn ang(x: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(x[3], x[4], x[5])
}

#[inline]
fn stack(l: &Vector3<f64>, a: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(l.x, l.y, l.z, a.x, a.y, a.z)
}

fn derivatives_impl(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<(), Error> {
    model.check_size("q", q.len())?;
    model.check_size("v", v.len())?;
    model.check_size("a", a.len())?;
    let joints = model.joints();
    let a0 = Motion::new(-model.gravity, Vector3::zeros());
    // Forward pass: world kinematics and per-body terms.
    for (i, joint) in joints.iter().enumerate() {
        let li = local_placement(joint, q[i]);
        data.li_mi[i] = li;
        let (omi, vp, ap) = match joint.parent {
            Some(p) => (data.o_mi[p] * li, data.o_v[p], data.o_a[p]),
            None => (li, Motion::zero(), a0),
        };
        data.o_mi[i] = omi;
        let s6 = world_axis(joint, &omi);
        let s = Motion::from_vector(&s6);
        let vj = s * v[i];
        let vi = vp + vj;
        let ai = ap + s * a[i] + vi.cross(&vj);
        let psi = vp.cross(&s);
        let phi = ap.cross(&s) + vp.cross(&psi);
        data.o_s[i] = s6;
        data.o_v[i] = vi;
        data.o_a[i] = ai;
        data.psi[i] = psi.to_vector();
        data.phi[i] = phi.to_vector();

        let mut t = world_inertia_terms(&model.inertias()[i], &omi);
        let h = Force::from_vector(&t.inertia_mul(&vi.to_vector()));
        let mut f = Force::from_vector(&t.inertia_mul(&ai.to_vector())) + vi.cross_force(&h);
        if let Some(fe) = f_ext {
            f -= omi.act_force(&fe[i]);
        }
        let w = skew(&vi.angular);
        let vx = skew(&vi.linear);
        let cx = skew(&t.first_moment);
        t.b_ang = w * t.rot_inertia - t.rot_inertia * w - vx * cx - cx * vx - skew(&h.angular);
        t.momentum = h.linear;
        t.force = f;
        data.o_sub[i] = t;
    }
    // Backward pass: subtree sums and τ.
    for i in (0..joints.len()).rev() {
        let t = data.o_sub[i];
        data.tau[i] =
            t.force.linear.dot(&lin(&data.o_s[i])) + t.force.angular.dot(&ang(&data.o_s[i]));
        if let Some(p) = joints[i].parent {
            let tp = &mut data.o_sub[p];
            tp.mass += t.mass;
            tp.first_moment += t.first_moment;
            tp.rot_inertia += t.rot_inertia;
            tp.momentum += t.momentum;
            tp.b_ang += t.b_ang;
            tp.force += t.force;
        }
    }
    // Pairs (j, k) with k an ancestor of or equal to j.
    for j in 0..joints.len() {
        let t = &data.o_sub[j];
        let s = data.o_s[j];
        let (s_v, s_w) = (lin(&s), ang(&s));
        let ys = t.inertia_mul(&s);
        let bts = 2.0 * t.momentum.cross(&s_v) + t.b_ang.transpose() * s_w;
        let psi = data.psi[j];
        let psi_w = ang(&psi);
        let bpsi = stack(&(-2.0 * t.momentum.cross(&psi_w)), &(t.b_ang * psi_w));
        let sf = Motion::from_vector(&s).cross_force(&t.force).to_vector();
        let w = sf + t.inertia_mul(&data.phi[j]) + bpsi;
        let bs = stack(&(-2.0 * t.momentum.cross(&s_w)), &(t.b_ang * s_w));
        let u = bs + 2.0 * t.inertia_mul(&psi);
        let mut k = Some(j);
        while let Some(kk) = k {
            let sk = &data.o_s[kk];
            let psik = &data.psi[kk];
            data.dtau_dq[(j, kk)] = ys.dot(&data.phi[kk]) + bts.dot(&ang(psik));
            data.dtau_dv[(j, kk)] = bts.dot(&ang(sk)) + 2.0 * ys.dot(psik);
            let m = ys.dot(sk);
            data.mass_matrix[(j, kk)] = m;
            if kk != j {
                data.dtau_dq[(kk, j)] = sk.dot(&w);
                data.dtau_dv[(kk, j)] = sk.dot(&u);
                data.mass_matrix[(kk, j)] = m;
            }
            k = joints[kk].parent;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::{rnea, rnea_with_external_forces};
    use crate::model::sample::{branched_tree, random_state};
    use crate::numdiff::{jacobian_central, relative_error};
    use nalgebra::DVector;

    #[test]
    fn derivatives_match_central_finite_differences_of_rnea() {
        let model = branched_tree().unwrap();
        let mut data = model.create_data();
        let mut fd_data = model.create_data();
        let mut f_ext = vec![Force::zero(); model.nv()];
        f_ext[2] = Force::new(Vector3::new(1.0, 0.5, -2.0), Vector3::new(0.2, -0.3, 0.1));
        f_ext[5] = Force::new(Vector3::new(-0.4, 1.5, 0.3), Vector3::new(0.0, 0.6, -0.2));
        for seed in 0..10 {
            let (q, v, a) = random_state(&model, seed);
            let with_ext = seed % 2 == 1;
            let fe = if with_ext { f_ext.clone() } else { vec![Force::zero(); model.nv()] };
            compute_rnea_derivatives_with_external_forces(
                &model,
                &mut data,
                q.as_slice(),
                v.as_slice(),
                a.as_slice(),
                &fe,
            )
            .unwrap();
            let n = model.nv();
            let tau = rnea_with_external_forces(
                &model,
                &mut fd_data,
                q.as_slice(),
                v.as_slice(),
                a.as_slice(),
                &fe,
            )
            .unwrap()
            .clone();
            assert!((&data.tau - &tau).amax() < 1e-12);
            let dq = jacobian_central(
                |x: &DVector<f64>, out: &mut DVector<f64>| {
                    let t = rnea_with_external_forces(
                        &model,
                        &mut fd_data,
                        x.as_slice(),
                        v.as_slice(),
                        a.as_slice(),
                        &fe,
                    )
                    .unwrap();
                    out.copy_from(t);
                },
                &q,
                n,
            );
            let dv = jacobian_central(
                |x: &DVector<f64>, out: &mut DVector<f64>| {
                    out.copy_from(
                        rnea(&model, &mut fd_data, q.as_slice(), x.as_slice(), a.as_slice())
                            .unwrap(),
                    );
                },
                &v,
                n,
            );
            assert!(relative_error(&data.dtau_dq, &dq) < 1e-8, "seed {seed}: dtau/dq");
            // External forces do not depend on v, so the plain RNEA has the same ∂τ/∂v.
            assert!(relative_error(&data.dtau_dv, &dv) < 1e-8, "seed {seed}: dtau/dv");
            let m = crate::algorithms::crba(&model, &mut fd_data, q.as_slice()).unwrap();
            assert!((&data.mass_matrix - m).amax() < 1e-13);
        }
    }
}
