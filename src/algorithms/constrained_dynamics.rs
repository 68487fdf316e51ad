//! Constrained forward dynamics of a closed-loop model: the accelerations and loop forces that
//! efforts produce while every loop stays closed.
//!
//! The entry point here is [`constrained_forward_dynamics`]. With `b(q, v)` the nonlinear effects
//! (RNEA at zero acceleration, gravity and external forces included), it solves the KKT system of
//! the loops at acceleration level,
//!
//! ```text
//!   M(q) q̈ − J_cᵀ λ = τ − b(q, v)
//!   J_c q̈           = −J̇_c v
//! ```
//!
//! (the transcription's sign: `RNEA(q, v, q̈) = τ + J_cᵀ λ`) by the Schur complement on the
//! Delassus matrix `J_c M⁻¹ J_cᵀ`: `L Lᵀ = M`, `Y = L⁻¹ J_cᵀ`, `J_c M⁻¹ J_cᵀ = Yᵀ Y`. This is
//! exact when the loop rows are independent (every loop description of this crate gives
//! independent rows away from singular configurations; a singular one is an error naming the
//! dependent row). The factors stay in [`Data`] for [`super::project_onto_loops`].

use super::closure::{compute_loop_jacobian, loop_velocity_and_drift};
use super::crba::crba;
use super::rnea::rnea_impl;
use crate::model::{Data, Model};
use crate::spatial::Force;
use crate::Error;
use nalgebra::DVector;

/// Why constrained dynamics or a loop projection failed at a configuration.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConstrainedDynamicsError {
    /// The mass matrix has a non-positive pivot (non-physical inertias).
    #[error("the mass matrix is not positive definite (pivot of joint `{joint}`): check the inertias of its body")]
    MassMatrix {
        /// The joint whose pivot failed.
        joint: String,
    },
    /// The loop rows are dependent at this configuration.
    #[error("the loop constraints are singular at this configuration: row `{row}` depends on the rows before it (a singular configuration of its mechanism)")]
    SingularLoops {
        /// The dependent loop row.
        row: String,
    },
    /// Newton's method on the loop residual did not reach the tolerance.
    #[error("projection onto the loop manifold did not converge: residual {residual:.3e} m at row `{row}` after {iterations} iterations")]
    Projection {
        /// The worst loop row.
        row: String,
        /// Its residual (m).
        residual: f64,
        /// Newton iterations done.
        iterations: usize,
    },
}

/// Constrained forward dynamics at `(q, v)` (nv each) under joint efforts `tau` (nv; N m or N) and
/// optional external forces (`f_ext[i]` on the body of joint `i`, in that joint's frame, as in
/// [`super::rnea_with_external_forces`]).
///
/// Writes `data.ddq` (q̈, returned), `data.lambda_c` (λ), `data.tau` (`b(q, v)`, the efforts
/// that hold the state at zero acceleration), `data.mass_matrix`, the loop residual, Jacobian,
/// velocity and drift, and the factors used by [`super::project_onto_loops`].
pub fn constrained_forward_dynamics<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<&'d DVector<f64>, Error> {
    model.check_size("tau", tau.len())?;
    // b(q, v) = RNEA(q, v, 0): ddq's storage serves as the zero acceleration.
    let mut zero = std::mem::replace(&mut data.ddq, DVector::zeros(0));
    zero.fill(0.0);
    let result = rnea_impl(model, data, q, v, zero.as_slice(), f_ext).map(|_| ());
    data.ddq = zero;
    result?;
    crba(model, data, q)?;
    let nc = model.n_loop_rows();
    // a0 = M⁻¹ (τ − b), written into ddq.
    for ((a, t), b) in data.ddq.iter_mut().zip(tau).zip(data.tau.iter()) {
        *a = t - b;
    }
    if nc == 0 {
        factor_mass(model, data)?;
        chol_solve(&data.mass_chol, data.ddq.as_mut_slice());
        data.lambda_c.fill(0.0);
        return Ok(&data.ddq);
    }
    compute_loop_jacobian(model, data, q)?;
    loop_velocity_and_drift(model, data, q, v)?;
    factor_constraints(model, data)?;
    chol_solve(&data.mass_chol, data.ddq.as_mut_slice());
    // λ = (J M⁻¹ Jᵀ)⁻¹ (−J̇v − J a0); q̈ = a0 + M⁻¹ Jᵀ λ.
    data.scratch_rows.copy_from(&data.loop_drift);
    data.scratch_rows.gemv(-1.0, &data.loop_jacobian, &data.ddq, -1.0);
    data.lambda_c.copy_from(&data.scratch_rows);
    chol_solve(&data.delassus_chol, data.lambda_c.as_mut_slice());
    data.ddq.gemv(1.0, &data.minv_jt, &data.lambda_c, 1.0);
    Ok(&data.ddq)
}

/// Factorizes `data.mass_matrix` into `data.mass_chol`.
fn factor_mass(model: &Model, data: &mut Data) -> Result<(), ConstrainedDynamicsError> {
    data.mass_chol.copy_from(&data.mass_matrix);
    cholesky_lower(&mut data.mass_chol)
        .map_err(|j| ConstrainedDynamicsError::MassMatrix { joint: model.joints()[j].name.clone() })
}

/// From `data.mass_matrix` and `data.loop_jacobian`: the Cholesky factor of M
/// (`data.mass_chol`), `M⁻¹ J_cᵀ` (`data.minv_jt`) and the Cholesky factor of the Delassus matrix
/// `J_c M⁻¹ J_cᵀ` (`data.delassus_chol`).
pub(crate) fn factor_constraints(
    model: &Model,
    data: &mut Data,
) -> Result<(), ConstrainedDynamicsError> {
    factor_mass(model, data)?;
    let (n, nc) = (model.nv(), model.n_loop_rows());
    data.minv_jt.tr_copy_from(&data.loop_jacobian);
    // Y = L⁻¹ Jᵀ, Delassus = Yᵀ Y, then M⁻¹ Jᵀ = L⁻ᵀ Y.
    for c in 0..nc {
        let col = &mut data.minv_jt.as_mut_slice()[c * n..(c + 1) * n];
        forward_substitution(&data.mass_chol, col);
    }
    data.delassus_chol.gemm_tr(1.0, &data.minv_jt, &data.minv_jt, 0.0);
    for c in 0..nc {
        let col = &mut data.minv_jt.as_mut_slice()[c * n..(c + 1) * n];
        backward_substitution(&data.mass_chol, col);
    }
    cholesky_lower(&mut data.delassus_chol).map_err(|r| ConstrainedDynamicsError::SingularLoops {
        row: model.constraint_names()[r].clone(),
    })
}

/// Relative pivot below which a Cholesky factorization counts as failed.
const PIVOT_TOLERANCE: f64 = 1e-13;

/// In-place Cholesky factorization `A = L Lᵀ` of the lower triangle of the symmetric `a`
/// (left-looking, column by column; the strict upper triangle is left as it was). `Err(j)` names
/// the first pivot that is not positive relative to the original diagonal entry.
fn cholesky_lower(a: &mut nalgebra::DMatrix<f64>) -> Result<(), usize> {
    let n = a.nrows();
    let s = a.as_mut_slice();
    for j in 0..n {
        let original = s[j * n + j];
        for k in 0..j {
            let ljk = s[k * n + j];
            if ljk != 0.0 {
                let (head, tail) = s.split_at_mut(j * n);
                let col_k = &head[k * n..k * n + n];
                let col_j = &mut tail[..n];
                for i in j..n {
                    col_j[i] -= col_k[i] * ljk;
                }
            }
        }
        let d = s[j * n + j];
        if d.is_nan() || d <= PIVOT_TOLERANCE * original.abs() || d.is_infinite() {
            return Err(j);
        }
        let r = d.sqrt();
        for x in &mut s[j * n + j..j * n + n] {
            *x /= r;
        }
    }
    Ok(())
}

/// Solves `L y = b` in place (`l` from [`cholesky_lower`]).
fn forward_substitution(l: &nalgebra::DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let s = l.as_slice();
    for j in 0..n {
        let x = b[j] / s[j * n + j];
        b[j] = x;
        if x != 0.0 {
            for i in j + 1..n {
                b[i] -= s[j * n + i] * x;
            }
        }
    }
}

/// Solves `Lᵀ x = y` in place.
fn backward_substitution(l: &nalgebra::DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let s = l.as_slice();
    for j in (0..n).rev() {
        let col = &s[j * n..j * n + n];
        // nalgebra's dot product keeps several partial sums (it vectorizes; a plain running
        // sum does not, and this loop was a quarter of a closed-loop run's time).
        let below = nalgebra::DVectorView::from_slice(&col[j + 1..], n - j - 1)
            .dot(&nalgebra::DVectorView::from_slice(&b[j + 1..], n - j - 1));
        b[j] = (b[j] - below) / col[j];
    }
}

/// Solves `L Lᵀ x = b` in place.
pub(crate) fn chol_solve(l: &nalgebra::DMatrix<f64>, b: &mut [f64]) {
    forward_substitution(l, b);
    backward_substitution(l, b);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::fixtures::{assembled_state, hybrid_arm};
    use crate::algorithms::{compute_loop_jacobian, loop_velocity_and_drift, rnea};
    use crate::model::sample::{branched_tree, random_state, SplitMix64};
    use nalgebra::{DMatrix, Vector3};

    /// The result satisfies both KKT rows: RNEA(q, v, q̈) = τ + J_cᵀ λ (RNEA as the independent
    /// inverse dynamics) and J_c q̈ + J̇_c v = 0.
    #[test]
    fn accelerations_satisfy_dynamics_and_loop_rows() {
        let model = hybrid_arm();
        let mut data = model.create_data();
        let mut check = model.create_data();
        let mut rng = SplitMix64::new(11);
        for seed in 0..10 {
            let (q, v, tau) = assembled_state(&model, &mut rng);
            let ddq = constrained_forward_dynamics(
                &model,
                &mut data,
                q.as_slice(),
                v.as_slice(),
                tau.as_slice(),
                None,
            )
            .unwrap()
            .clone();
            let lambda = data.lambda_c.clone();
            let id = rnea(&model, &mut check, q.as_slice(), v.as_slice(), ddq.as_slice())
                .unwrap()
                .clone();
            compute_loop_jacobian(&model, &mut check, q.as_slice()).unwrap();
            loop_velocity_and_drift(&model, &mut check, q.as_slice(), v.as_slice()).unwrap();
            let dyn_res = id - &tau - check.loop_jacobian.tr_mul(&lambda);
            let scale = tau.amax().max(ddq.amax()).max(lambda.amax());
            assert!(dyn_res.amax() < 1e-10 * scale, "seed {seed}: {:e}", dyn_res.amax());
            let acc_res = &check.loop_jacobian * &ddq + &check.loop_drift;
            assert!(acc_res.amax() < 1e-10 * scale, "seed {seed}: {:e}", acc_res.amax());
        }
    }

    /// Without loops it is the unconstrained forward dynamics: RNEA(q, v, q̈) = τ; an external
    /// force enters as in RNEA with external forces.
    #[test]
    fn without_loops_it_inverts_rnea_with_external_forces() {
        let model = branched_tree().unwrap();
        let mut data = model.create_data();
        let mut check = model.create_data();
        let (q, v, a) = random_state(&model, 4);
        let mut f_ext = vec![Force::zero(); model.nv()];
        f_ext[2] = Force::new(Vector3::new(3.0, -1.0, 2.0), Vector3::new(0.2, 0.4, -0.1));
        let tau = crate::algorithms::rnea_with_external_forces(
            &model,
            &mut check,
            q.as_slice(),
            v.as_slice(),
            a.as_slice(),
            &f_ext,
        )
        .unwrap()
        .clone();
        let ddq = constrained_forward_dynamics(
            &model,
            &mut data,
            q.as_slice(),
            v.as_slice(),
            tau.as_slice(),
            Some(&f_ext),
        )
        .unwrap();
        assert!((ddq - &a).amax() < 1e-11);
    }

    /// Gauss's principle, solved by a dense LU of the whole KKT matrix (an independent linear
    /// algebra path): the same accelerations and forces.
    #[test]
    fn matches_a_dense_kkt_solve() {
        let model = hybrid_arm();
        let mut data = model.create_data();
        let (n, nc) = (model.nv(), model.n_loop_rows());
        let mut rng = SplitMix64::new(5);
        for _ in 0..5 {
            let (q, v, tau) = assembled_state(&model, &mut rng);
            constrained_forward_dynamics(
                &model,
                &mut data,
                q.as_slice(),
                v.as_slice(),
                tau.as_slice(),
                None,
            )
            .unwrap();
            let mut kkt = DMatrix::zeros(n + nc, n + nc);
            kkt.view_mut((0, 0), (n, n)).copy_from(&data.mass_matrix);
            kkt.view_mut((0, n), (n, nc)).copy_from(&(-data.loop_jacobian.transpose()));
            kkt.view_mut((n, 0), (nc, n)).copy_from(&data.loop_jacobian);
            let mut rhs = DVector::zeros(n + nc);
            rhs.rows_mut(0, n).copy_from(&(&tau - &data.tau));
            rhs.rows_mut(n, nc).copy_from(&(-&data.loop_drift));
            let x = kkt.lu().solve(&rhs).unwrap();
            assert!((x.rows(0, n) - &data.ddq).amax() < 1e-9 * x.amax());
            assert!((x.rows(n, nc) - &data.lambda_c).amax() < 1e-9 * x.amax());
        }
    }

    /// A duplicated loop row is reported as singular, naming it.
    #[test]
    fn dependent_rows_are_named() {
        let model = hybrid_arm();
        let mut data = model.create_data();
        let (q, _, _) = assembled_state(&model, &mut SplitMix64::new(1));
        compute_loop_jacobian(&model, &mut data, q.as_slice()).unwrap();
        crba(&model, &mut data, q.as_slice()).unwrap();
        let row = data.loop_jacobian.row(0).into_owned();
        data.loop_jacobian.row_mut(2).copy_from(&row);
        let err = factor_constraints(&model, &mut data).unwrap_err();
        assert_eq!(
            err,
            ConstrainedDynamicsError::SingularLoops { row: model.constraint_names()[2].clone() }
        );
    }
}
