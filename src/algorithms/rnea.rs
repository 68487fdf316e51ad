//! Recursive Newton-Euler algorithm: inverse dynamics τ = M(q) a + b(q, v) − Σ Jᵀ f_ext.

use super::kinematics::{local_placement, motion_subspace};
use crate::model::{Data, Model};
use crate::spatial::{Force, Motion};
use crate::Error;
use nalgebra::DVector;

/// Inverse dynamics: the joint efforts τ (N m or N, nv) that produce accelerations `a` at state
/// `(q, v)` under the model's gravity.
///
/// Writes `data.tau` (returned), `data.li_mi`, `data.v`, `data.a` (local, gravity included) and
/// `data.f` (local joint forces).
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<&'d DVector<f64>, Error> {
    rnea_impl(model, data, q, v, a, None)
}

/// [`rnea`] with external forces: `f_ext[i]` (nv entries) acts on the body of joint `i`, expressed
/// in that joint's frame (moment about the joint frame origin). The result balances them:
/// `τ = M a + b − Σ_i J_iᵀ f_ext[i]`.
pub fn rnea_with_external_forces<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    f_ext: &[Force],
) -> Result<&'d DVector<f64>, Error> {
    rnea_impl(model, data, q, v, a, Some(f_ext))
}

pub(crate) fn rnea_impl<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<&'d DVector<f64>, Error> {
    model.check_size("q", q.len())?;
    model.check_size("v", v.len())?;
    model.check_size("a", a.len())?;
    if let Some(f) = f_ext {
        if f.len() != model.nv() {
            return Err(Error::Dimension {
                what: "external forces (one per joint)",
                expected: model.nv(),
                got: f.len(),
            });
        }
    }
    let a0 = Motion::new(-model.gravity, nalgebra::Vector3::zeros());
    let joints = model.joints();
    for (i, joint) in joints.iter().enumerate() {
        let li = local_placement(joint, q[i]);
        data.li_mi[i] = li;
        let s = motion_subspace(joint);
        let vj = s * v[i];
        let (vp, ap) = match joint.parent {
            Some(p) => (li.act_inv_motion(&data.v[p]), li.act_inv_motion(&data.a[p])),
            None => (Motion::zero(), li.act_inv_motion(&a0)),
        };
        let vi = vp + vj;
        let ai = ap + s * a[i] + vi.cross(&vj);
        let y = &model.inertias()[i];
        let h = y * &vi;
        let mut f = y * &ai + vi.cross_force(&h);
        if let Some(fe) = f_ext {
            f -= fe[i];
        }
        data.v[i] = vi;
        data.a[i] = ai;
        data.f[i] = f;
    }
    for i in (0..joints.len()).rev() {
        let joint = &joints[i];
        data.tau[i] = motion_subspace(joint).dot(&data.f[i]);
        if let Some(p) = joint.parent {
            let fp = data.li_mi[i].act_force(&data.f[i]);
            data.f[p] += fp;
        }
    }
    Ok(&data.tau)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::{compute_joint_jacobians, crba, frame_jacobian, ReferenceFrame};
    use crate::model::sample::{branched_tree, random_state};
    use nalgebra::{DMatrix, Vector3};

    /// τ(q, v, a) − τ(q, v, 0) = M(q) a, with M from CRBA (an independent algorithm).
    #[test]
    fn rnea_is_affine_in_acceleration_with_crba_mass_matrix() {
        let model = branched_tree().unwrap();
        let mut data = model.create_data();
        for seed in 0..10 {
            let (q, v, a) = random_state(&model, seed);
            let tau =
                rnea(&model, &mut data, q.as_slice(), v.as_slice(), a.as_slice()).unwrap().clone();
            let zero = DVector::zeros(model.nv());
            let b = rnea(&model, &mut data, q.as_slice(), v.as_slice(), zero.as_slice())
                .unwrap()
                .clone();
            let m = crba(&model, &mut data, q.as_slice()).unwrap().clone();
            assert!((&tau - &b - &m * &a).amax() < 1e-12 * tau.amax().max(1.0));
        }
    }

    /// An external force on a body enters as −Jᵀ f (local Jacobian of the joint frame).
    #[test]
    fn external_forces_enter_through_the_local_jacobian_transpose() {
        let model = branched_tree().unwrap();
        let mut data = model.create_data();
        let (q, v, a) = random_state(&model, 3);
        let tau0 =
            rnea(&model, &mut data, q.as_slice(), v.as_slice(), a.as_slice()).unwrap().clone();
        let body = 3;
        let fe = Force::new(Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, 0.1, -0.7));
        let mut f_ext = vec![Force::zero(); model.nv()];
        f_ext[body] = fe;
        let tau1 = rnea_with_external_forces(
            &model,
            &mut data,
            q.as_slice(),
            v.as_slice(),
            a.as_slice(),
            &f_ext,
        )
        .unwrap()
        .clone();
        compute_joint_jacobians(&model, &mut data, q.as_slice()).unwrap();
        let mut j = DMatrix::zeros(6, model.nv());
        let frame = model.joints()[body].frame;
        frame_jacobian(&model, &data, frame, ReferenceFrame::Local, &mut j).unwrap();
        let expected = tau0 - j.transpose() * fe.to_vector();
        assert!((tau1 - expected).amax() < 1e-12);
    }

    /// Static gravity torque equals the virtual work of gravity: τ_g = −∂V/∂q, V = Σ m g·c.
    #[test]
    fn gravity_torque_is_the_gradient_of_potential_energy() {
        let model = branched_tree().unwrap();
        let mut data = model.create_data();
        let (q, _, _) = random_state(&model, 7);
        let zero = DVector::zeros(model.nv());
        let tau = rnea(&model, &mut data, q.as_slice(), zero.as_slice(), zero.as_slice())
            .unwrap()
            .clone();
        let mut d2 = model.create_data();
        let potential = |x: &DVector<f64>, out: &mut DVector<f64>| {
            crate::algorithms::forward_kinematics(&model, &mut d2, x.as_slice()).unwrap();
            let mut e = 0.0;
            for (i, y) in model.inertias().iter().enumerate() {
                let c = d2.o_mi[i].act_point(&y.lever);
                e -= y.mass * model.gravity.dot(&c);
            }
            out[0] = e;
        };
        let grad = crate::numdiff::jacobian_central(potential, &q, 1);
        assert!((grad.transpose() - tau).amax() < 1e-8);
    }
}
