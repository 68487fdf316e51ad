//! Loop-closure kinematics: the position-level residual φ(q), its Jacobian J_c(q), the velocity
//! residual J_c v and the acceleration drift J̇_c v.
//!
//! For a loop holding point P (origin of the point frame plus offset) in the reference frame
//! (rotation `R`, origin `o`): `r(q) = Rᵀ (p − o)` and `φ_i = a_i · (r − r0)` (metres) for each
//! axis `a_i` of the loop (reference-frame coordinates). Its time derivative is
//! `ṙ = Rᵀ (v_P − v_R(p))`: the velocity of P relative to the material point of the reference body
//! that coincides with P. Hence column `k` of the Jacobian is `a_iᵀ Rᵀ σ_k (v0_k + ω_k × p)` with
//! `(v0_k, ω_k)` the world axis of joint `k`, `σ_k = +1` for joints that move P only, `−1` for
//! joints that move the reference body only, 0 for their common ancestors.

use super::kinematics::{compute_joint_axes, forward_kinematics, frame_placement, world_axis};
use crate::model::{Data, LoopConstraint, Model};
use crate::spatial::Motion;
use crate::Error;
use nalgebra::{DVector, Matrix3, Vector3, Vector6};

/// World position of a loop's point and placement of its reference frame, from the last forward
/// kinematics: `(p, R_ref, o_ref)`.
#[inline]
pub(crate) fn loop_geometry(
    model: &Model,
    data: &Data,
    l: &LoopConstraint,
) -> (Vector3<f64>, Matrix3<f64>, Vector3<f64>) {
    let mp = frame_placement(model, data, l.point_frame);
    let mr = frame_placement(model, data, l.reference_frame);
    (mp.act_point(&l.point_offset), mr.rotation, mr.translation)
}

/// Point velocity `v0 + ω × p` of a world axis 6-vector `[v0; ω]` at `p`.
#[inline]
pub(crate) fn axis_at(s: &Vector6<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(s[0], s[1], s[2]) + Vector3::new(s[3], s[4], s[5]).cross(p)
}

/// The loop residual φ(q) (m), one row per constrained axis in [`Model::constraint_names`] order.
/// Writes `data.loop_residual` (returned) and the forward kinematics.
pub fn loop_residual<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
) -> Result<&'d DVector<f64>, Error> {
    forward_kinematics(model, data, q)?;
    residual_from_kinematics(model, data);
    Ok(&data.loop_residual)
}

fn residual_from_kinematics(model: &Model, data: &mut Data) {
    for l in model.loops() {
        let (p, r, o) = loop_geometry(model, data, l);
        let rel = r.tr_mul(&(p - o)) - l.reference_position;
        for (i, a) in l.axes.iter().enumerate() {
            data.loop_residual[l.row_offset + i] = a.dot(&rel);
        }
    }
}

/// φ(q) and its Jacobian J_c(q) = ∂φ/∂q (rows × nv). Writes `data.loop_residual`,
/// `data.loop_jacobian`, the forward kinematics and `data.o_s`.
pub fn compute_loop_jacobian(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), Error> {
    forward_kinematics(model, data, q)?;
    compute_joint_axes(model, data);
    residual_from_kinematics(model, data);
    data.loop_jacobian.fill(0.0);
    for l in model.loops() {
        let (p, r, _) = loop_geometry(model, data, l);
        // Accumulate σ_k (v0_k + ω_k × p) per joint: +1 along P's path, −1 along the reference's.
        data.scratch_joints.clear();
        let paths = [
            (model.frames()[l.point_frame].parent, 1.0),
            (model.frames()[l.reference_frame].parent, -1.0),
        ];
        for (start, sign) in paths {
            let mut k = start;
            while let Some(j) = k {
                if !data.scratch_joints.contains(&j) {
                    data.scratch_joints.push(j);
                }
                data.scratch3[j] += axis_at(&data.o_s[j], &p) * sign;
                k = model.joints()[j].parent;
            }
        }
        for &j in &data.scratch_joints {
            let w = r.tr_mul(&data.scratch3[j]);
            for (i, a) in l.axes.iter().enumerate() {
                data.loop_jacobian[(l.row_offset + i, j)] = a.dot(&w);
            }
            data.scratch3[j] = Vector3::zeros();
        }
    }
    Ok(())
}

/// Velocity-level residual `J_c v` and acceleration drift `J̇_c v` (so that `φ̈ = J_c a + J̇_c v`),
/// both in loop rows. Writes `data.loop_velocity`, `data.loop_drift`, and the world velocities and
/// accelerations (without gravity, `a = 0`) in `data.o_v`, `data.o_a`.
pub fn loop_velocity_and_drift(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<(), Error> {
    model.check_size("v", v.len())?;
    forward_kinematics(model, data, q)?;
    for (i, joint) in model.joints().iter().enumerate() {
        let s = Motion::from_vector(&world_axis(joint, &data.o_mi[i]));
        let vj = s * v[i];
        let (vp, ap) = match joint.parent {
            Some(p) => (data.o_v[p], data.o_a[p]),
            None => (Motion::zero(), Motion::zero()),
        };
        let vi = vp + vj;
        data.o_v[i] = vi;
        data.o_a[i] = ap + vi.cross(&vj);
    }
    let body = |data: &Data, b: Option<usize>| match b {
        Some(b) => (data.o_v[b], data.o_a[b]),
        None => (Motion::zero(), Motion::zero()),
    };
    for l in model.loops() {
        let (p, r, o) = loop_geometry(model, data, l);
        let (vp, ap) = body(data, model.frames()[l.point_frame].parent);
        let (vr, ar) = body(data, model.frames()[l.reference_frame].parent);
        // Point velocities and classical accelerations of the material points P and o.
        let pd = vp.linear + vp.angular.cross(&p);
        let od = vr.linear + vr.angular.cross(&o);
        let pdd = ap.linear + ap.angular.cross(&p) + vp.angular.cross(&pd);
        let odd = ar.linear + ar.angular.cross(&o) + vr.angular.cross(&od);
        let d = p - o;
        let dd = pd - od;
        let w = vr.angular;
        let rd = r.tr_mul(&(dd - w.cross(&d)));
        let rdd = r.tr_mul(
            &(pdd - odd - 2.0 * w.cross(&dd) - ar.angular.cross(&d) + w.cross(&w.cross(&d))),
        );
        for (i, a) in l.axes.iter().enumerate() {
            data.loop_velocity[l.row_offset + i] = a.dot(&rd);
            data.loop_drift[l.row_offset + i] = a.dot(&rdd);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::sample::{branched_tree_with_loop, random_state};
    use crate::numdiff::{jacobian_central, relative_error};
    use nalgebra::DMatrix;

    #[test]
    fn residual_vanishes_at_the_reference_configuration() {
        let model = branched_tree_with_loop().unwrap();
        let mut data = model.create_data();
        let zero = vec![0.0; model.nv()];
        assert_eq!(model.n_loop_rows(), 5);
        assert!(loop_residual(&model, &mut data, &zero).unwrap().amax() < 1e-15);
    }

    #[test]
    fn loop_jacobian_matches_finite_differences() {
        let model = branched_tree_with_loop().unwrap();
        let mut data = model.create_data();
        let mut fd = model.create_data();
        for seed in 0..10 {
            let (q, _, _) = random_state(&model, seed);
            compute_loop_jacobian(&model, &mut data, q.as_slice()).unwrap();
            let num = jacobian_central(
                |x: &DVector<f64>, out: &mut DVector<f64>| {
                    out.copy_from(loop_residual(&model, &mut fd, x.as_slice()).unwrap());
                },
                &q,
                model.n_loop_rows(),
            );
            assert!(relative_error(&data.loop_jacobian, &num) < 1e-9, "seed {seed}");
        }
    }

    /// J_c v from the velocity formula, and J̇_c v = d/dt (J_c(q + t v) v) at t = 0.
    #[test]
    fn velocity_and_drift_match_finite_differences() {
        let model = branched_tree_with_loop().unwrap();
        let mut data = model.create_data();
        let mut fd = model.create_data();
        for seed in 0..10 {
            let (q, v, _) = random_state(&model, seed);
            loop_velocity_and_drift(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
            compute_loop_jacobian(&model, &mut fd, q.as_slice()).unwrap();
            let jv = &fd.loop_jacobian * &v;
            assert!((&data.loop_velocity - &jv).amax() < 1e-13);
            let t0 = DVector::from_element(1, 0.0);
            let drift = jacobian_central(
                |t: &DVector<f64>, out: &mut DVector<f64>| {
                    let qt = &q + &v * t[0];
                    compute_loop_jacobian(&model, &mut fd, qt.as_slice()).unwrap();
                    out.copy_from(&(&fd.loop_jacobian * &v));
                },
                &t0,
                model.n_loop_rows(),
            );
            let exact =
                DMatrix::from_column_slice(model.n_loop_rows(), 1, data.loop_drift.as_slice());
            assert!(relative_error(&exact, &drift) < 1e-8, "seed {seed}");
        }
    }
}
