//! Composite rigid body algorithm: the joint-space mass matrix M(q).
//!
//! Formulated in the world frame: with `S_k` the world motion axis of joint `k` and `I^C_j` the
//! world composite inertia of the subtree of `j`, `M_jk = S_jᵀ I^C_j S_k` for every ancestor `k`
//! of `j` (and symmetric).

use super::kinematics::{forward_kinematics, world_axis};
use crate::model::{Data, Model, SubtreeTerms};
use crate::spatial::{skew, Force, Inertia, Se3};
use crate::Error;
use nalgebra::DMatrix;

/// The world-frame composite-inertia terms of one body (`force`, `momentum`, `b_ang` zero).
#[inline]
pub(crate) fn world_inertia_terms(y: &Inertia, o_mi: &Se3) -> SubtreeTerms {
    let c = o_mi.act_point(&y.lever);
    let r = &o_mi.rotation;
    let ic = r * y.inertia * r.transpose();
    let cx = skew(&c);
    SubtreeTerms {
        mass: y.mass,
        first_moment: c * y.mass,
        rot_inertia: ic - cx * cx * y.mass,
        momentum: nalgebra::Vector3::zeros(),
        b_ang: nalgebra::Matrix3::zeros(),
        force: Force::zero(),
    }
}

/// Joint-space mass matrix at `q` (nq). Writes `data.mass_matrix` (nv × nv, full symmetric,
/// returned), `data.li_mi`, `data.o_mi`, `data.o_s` and `data.o_sub`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>, Error> {
    forward_kinematics(model, data, q)?;
    let joints = model.joints();
    for (i, joint) in joints.iter().enumerate() {
        data.o_s[i] = world_axis(joint, &data.o_mi[i]);
        data.o_sub[i] = world_inertia_terms(&model.inertias()[i], &data.o_mi[i]);
    }
    for i in (0..joints.len()).rev() {
        if let Some(p) = joints[i].parent {
            let c = data.o_sub[i];
            let t = &mut data.o_sub[p];
            t.mass += c.mass;
            t.first_moment += c.first_moment;
            t.rot_inertia += c.rot_inertia;
        }
    }
    for j in 0..joints.len() {
        let f = data.o_sub[j].inertia_mul(&data.o_s[j]);
        let mut k = Some(j);
        while let Some(kk) = k {
            let m = f.dot(&data.o_s[kk]);
            data.mass_matrix[(j, kk)] = m;
            data.mass_matrix[(kk, j)] = m;
            k = joints[kk].parent;
        }
    }
    Ok(&data.mass_matrix)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::rnea;
    use crate::model::sample::{branched_tree, random_state};
    use nalgebra::DVector;

    /// Column k of M is τ(q, 0, e_k) − τ(q, 0, 0) (RNEA, an independent algorithm), and M is
    /// symmetric positive definite; joints on different branches do not couple.
    #[test]
    fn mass_matrix_matches_rnea_columns_and_is_spd() {
        let model = branched_tree().unwrap();
        let mut data = model.create_data();
        let n = model.nv();
        for seed in 0..10 {
            let (q, _, _) = random_state(&model, seed);
            let m = crba(&model, &mut data, q.as_slice()).unwrap().clone();
            let zero = DVector::zeros(n);
            let g = rnea(&model, &mut data, q.as_slice(), zero.as_slice(), zero.as_slice())
                .unwrap()
                .clone();
            for k in 0..n {
                let mut e = DVector::zeros(n);
                e[k] = 1.0;
                let col = rnea(&model, &mut data, q.as_slice(), zero.as_slice(), e.as_slice())
                    .unwrap()
                    - &g;
                assert!((col - m.column(k)).amax() < 1e-13, "column {k}");
            }
            assert!(m.clone().cholesky().is_some());
            for a in 0..n {
                for b in 0..n {
                    if !model.supports(a, b) && !model.supports(b, a) {
                        assert_eq!(m[(a, b)], 0.0);
                    }
                }
            }
        }
    }
}
