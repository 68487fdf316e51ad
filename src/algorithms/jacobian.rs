//! Frame Jacobians.

use super::kinematics::{compute_joint_axes, forward_kinematics, frame_placement};
use crate::model::{Data, Model};
use crate::Error;
use nalgebra::{DMatrix, Vector3};

/// In which frame a Jacobian's twist is expressed (Pinocchio's `ReferenceFrame`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// Twist of the body at the base origin, base axes (spatial velocity).
    World,
    /// Velocity of the frame origin and angular velocity, both in the frame's own axes.
    Local,
    /// Velocity of the frame origin and angular velocity, in base axes.
    LocalWorldAligned,
}

/// Forward kinematics plus the world motion axis of every joint (`data.o_s`); call before
/// [`frame_jacobian`].
pub fn compute_joint_jacobians(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), Error> {
    forward_kinematics(model, data, q)?;
    compute_joint_axes(model, data);
    Ok(())
}

/// Jacobian of frame `frame` (6 × nv, rows `[linear; angular]`) from the last
/// [`compute_joint_jacobians`], written into `out`. The twist of the frame is `out · v`,
/// expressed according to `rf`. Columns of joints that do not move the frame are zero.
pub fn frame_jacobian(
    model: &Model,
    data: &Data,
    frame: usize,
    rf: ReferenceFrame,
    out: &mut DMatrix<f64>,
) -> Result<(), Error> {
    if out.nrows() != 6 || out.ncols() != model.nv() {
        return Err(Error::Dimension {
            what: "frame Jacobian columns (6 rows)",
            expected: model.nv(),
            got: out.ncols(),
        });
    }
    out.fill(0.0);
    let placement = frame_placement(model, data, frame);
    let p = placement.translation;
    let rt = placement.rotation.transpose();
    let mut k = model.frames()[frame].parent;
    while let Some(j) = k {
        let s = &data.o_s[j];
        let w = Vector3::new(s[3], s[4], s[5]);
        let v0 = Vector3::new(s[0], s[1], s[2]);
        let (v, w) = match rf {
            ReferenceFrame::World => (v0, w),
            ReferenceFrame::LocalWorldAligned => (v0 + w.cross(&p), w),
            ReferenceFrame::Local => (rt * (v0 + w.cross(&p)), rt * w),
        };
        let mut col = out.column_mut(j);
        col[0] = v.x;
        col[1] = v.y;
        col[2] = v.z;
        col[3] = w.x;
        col[4] = w.y;
        col[5] = w.z;
        k = model.joints()[j].parent;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::kinematics::update_frame_placements;
    use crate::model::sample::{branched_tree, random_state};
    use crate::numdiff::{jacobian_central, relative_error};
    use crate::spatial::Se3;
    use nalgebra::DVector;

    /// The Jacobian maps q̇ to the frame's velocity: compare with finite differences of the
    /// frame placement (linear part) and of its rotation (angular part, via R(q+h) R(q)ᵀ).
    #[test]
    fn frame_jacobians_match_finite_differences_of_placements() {
        let model = branched_tree().unwrap();
        let mut data = model.create_data();
        for seed in 0..5 {
            let (q, _, _) = random_state(&model, seed);
            compute_joint_jacobians(&model, &mut data, q.as_slice()).unwrap();
            for frame in 0..model.frames().len() {
                let base = frame_placement(&model, &data, frame);
                let mut j_lwa = DMatrix::zeros(6, model.nv());
                frame_jacobian(&model, &data, frame, ReferenceFrame::LocalWorldAligned, &mut j_lwa)
                    .unwrap();
                let mut d2 = model.create_data();
                let fd = jacobian_central(
                    |x: &DVector<f64>, out: &mut DVector<f64>| {
                        forward_kinematics(&model, &mut d2, x.as_slice()).unwrap();
                        update_frame_placements(&model, &mut d2);
                        let m: Se3 = d2.o_mf[frame];
                        let dr = m.rotation * base.rotation.transpose();
                        // Small rotation dR ≈ I + [δθ]x: δθ from the skew part.
                        let w = 0.5
                            * Vector3::new(
                                dr[(2, 1)] - dr[(1, 2)],
                                dr[(0, 2)] - dr[(2, 0)],
                                dr[(1, 0)] - dr[(0, 1)],
                            );
                        for r in 0..3 {
                            out[r] = m.translation[r];
                            out[3 + r] = w[r];
                        }
                    },
                    &q,
                    6,
                );
                assert!(relative_error(&j_lwa, &fd) < 1e-8, "frame {frame}");
                // Local = rotated world-aligned; World = shifted to the base origin.
                let mut j_local = DMatrix::zeros(6, model.nv());
                frame_jacobian(&model, &data, frame, ReferenceFrame::Local, &mut j_local).unwrap();
                let rt = base.rotation.transpose();
                for c in 0..model.nv() {
                    let v = rt * Vector3::new(j_lwa[(0, c)], j_lwa[(1, c)], j_lwa[(2, c)]);
                    assert!((v - j_local.fixed_view::<3, 1>(0, c)).amax() < 1e-14);
                }
                let mut j_world = DMatrix::zeros(6, model.nv());
                frame_jacobian(&model, &data, frame, ReferenceFrame::World, &mut j_world).unwrap();
                for c in 0..model.nv() {
                    let w = Vector3::new(j_world[(3, c)], j_world[(4, c)], j_world[(5, c)]);
                    let v = Vector3::new(j_world[(0, c)], j_world[(1, c)], j_world[(2, c)])
                        + w.cross(&base.translation);
                    assert!((v - j_lwa.fixed_view::<3, 1>(0, c)).amax() < 1e-13);
                }
            }
        }
    }
}
