//! Projection of a state onto the loop manifold `φ(q) = 0`, `J_c(q) v = 0`.
//!
//! The entry point here is [`project_onto_loops`]. Both projections are orthogonal in the metric
//! of the mass matrix, the one physics picks: the velocity projection is the velocity after the
//! inelastic impulse of the loop constraints, `v⁺ = v − M⁻¹ J_cᵀ (J_c M⁻¹ J_cᵀ)⁻¹ J_c v`, and the
//! position projection is Newton's method with the same mass-weighted least-norm steps,
//! `q ← q − M⁻¹ J_cᵀ (J_c M⁻¹ J_cᵀ)⁻¹ φ(q)` (M at the first iterate). Unlike
//! [`super::assemble`], every joint may move: it corrects the small drift of an integrator or of a
//! measurement, not a configuration far from the manifold.

use super::closure::compute_loop_jacobian;
use super::constrained_dynamics::{chol_solve, factor_constraints, ConstrainedDynamicsError};
use super::crba::crba;
use crate::model::{Data, Model};
use crate::Error;

/// Settings of [`project_onto_loops`].
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectionSettings {
    /// Converged when every |φ_i| is at most this (m). Default `1e-12`.
    pub tolerance: f64,
    /// Newton iterations before giving up. Default `10`.
    pub max_iterations: usize,
}

impl Default for ProjectionSettings {
    fn default() -> Self {
        Self { tolerance: 1e-12, max_iterations: 10 }
    }
}

/// What a projection did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Projection {
    /// Largest |φ_i| before (m).
    pub residual_before: f64,
    /// Largest |φ_i| after (m).
    pub residual_after: f64,
    /// Largest |(J_c v)_i| before (m/s).
    pub velocity_residual_before: f64,
    /// Newton iterations on the positions.
    pub iterations: usize,
}

/// Projects `(q, v)` (nv each, overwritten) onto the loop manifold. Writes the loop residual and
/// Jacobian at the projected `q`, the mass matrix and the constraint factors into `data`. A model
/// without loops is left unchanged.
pub fn project_onto_loops(
    model: &Model,
    data: &mut Data,
    q: &mut [f64],
    v: &mut [f64],
    settings: &ProjectionSettings,
) -> Result<Projection, Error> {
    model.check_size("q", q.len())?;
    model.check_size("v", v.len())?;
    let mut out = Projection::default();
    if model.n_loop_rows() == 0 {
        return Ok(out);
    }
    compute_loop_jacobian(model, data, q)?;
    out.residual_before = data.loop_residual.amax();
    crba(model, data, q)?;
    factor_constraints(model, data)?;
    let mut dq = std::mem::replace(&mut data.scratch_nv, nalgebra::DVector::zeros(0));
    let result = newton_and_impulse(model, data, q, v, settings, dq.as_mut_slice(), &mut out);
    data.scratch_nv = dq;
    result.map(|()| out)
}

/// The two projections of [`project_onto_loops`], with `dq` (nv) as scratch.
fn newton_and_impulse(
    model: &Model,
    data: &mut Data,
    q: &mut [f64],
    v: &mut [f64],
    settings: &ProjectionSettings,
    dq: &mut [f64],
    out: &mut Projection,
) -> Result<(), Error> {
    while data.loop_residual.amax() > settings.tolerance {
        if out.iterations == settings.max_iterations || !data.loop_residual.amax().is_finite() {
            let (row, residual) = worst_row(data);
            return Err(ConstrainedDynamicsError::Projection {
                row: model.constraint_names()[row].clone(),
                residual,
                iterations: out.iterations,
            }
            .into());
        }
        // Δq = −M⁻¹ Jᵀ (J M⁻¹ Jᵀ)⁻¹ φ; M⁻¹ Jᵀ of the first iterate, J of the current one.
        data.scratch_rows.copy_from(&data.loop_residual);
        chol_solve(&data.delassus_chol, data.scratch_rows.as_mut_slice());
        mul(&data.minv_jt, data.scratch_rows.as_slice(), dq);
        for (x, d) in q.iter_mut().zip(dq.iter()) {
            *x -= d;
        }
        out.iterations += 1;
        compute_loop_jacobian(model, data, q)?;
    }
    out.residual_after = data.loop_residual.amax();
    // Velocity: the impulse projection at the final configuration.
    crba(model, data, q)?;
    factor_constraints(model, data)?;
    for r in 0..model.n_loop_rows() {
        let row = data.loop_jacobian.row(r);
        data.scratch_rows[r] = row.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
    }
    out.velocity_residual_before = data.scratch_rows.amax();
    chol_solve(&data.delassus_chol, data.scratch_rows.as_mut_slice());
    mul(&data.minv_jt, data.scratch_rows.as_slice(), dq);
    for (x, d) in v.iter_mut().zip(dq.iter()) {
        *x -= d;
    }
    Ok(())
}

/// `out = m x` for a column-major matrix.
fn mul(m: &nalgebra::DMatrix<f64>, x: &[f64], out: &mut [f64]) {
    let n = m.nrows();
    out.fill(0.0);
    for (c, &xc) in x.iter().enumerate() {
        let col = &m.as_slice()[c * n..(c + 1) * n];
        for (o, a) in out.iter_mut().zip(col) {
            *o += a * xc;
        }
    }
}

/// The loop row with the largest |φ_i| and that value.
fn worst_row(data: &Data) -> (usize, f64) {
    data.loop_residual.iter().enumerate().fold((0, 0.0), |(bi, bv), (i, &x)| {
        if x.abs() > bv {
            (i, x.abs())
        } else {
            (bi, bv)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::fixtures::{assembled_state, hybrid_arm};
    use crate::algorithms::loop_residual;
    use crate::model::sample::SplitMix64;
    use nalgebra::DVector;

    /// From an assembled configuration moved off the manifold: the projection closes the loops
    /// to the tolerance, removes J_c v, and moves the state by a step that is M-orthogonal to the
    /// manifold's tangent space (first-order optimality of the mass-weighted projection).
    #[test]
    fn projection_closes_loops_and_is_mass_orthogonal() {
        let model = hybrid_arm();
        let mut data = model.create_data();
        let mut rng = SplitMix64::new(3);
        for _ in 0..5 {
            let (q, v_start, _) = assembled_state(&model, &mut rng);
            let n = model.nv();
            let q_start = &q + DVector::from_fn(n, |_, _| rng.uniform(-1e-4, 1e-4));
            let (mut q, mut v) = (q_start.clone(), v_start.clone());
            let p = project_onto_loops(
                &model,
                &mut data,
                q.as_mut_slice(),
                v.as_mut_slice(),
                &ProjectionSettings::default(),
            )
            .unwrap();
            assert!(p.residual_before > 1e-6 && p.iterations >= 1);
            let mut check = model.create_data();
            assert!(loop_residual(&model, &mut check, q.as_slice()).unwrap().amax() <= 1e-12);
            compute_loop_jacobian(&model, &mut check, q.as_slice()).unwrap();
            assert!((&check.loop_jacobian * &v).amax() < 1e-12);
            // The velocity correction is M-orthogonal to the null space of J: Zᵀ M Δv = 0.
            crba(&model, &mut check, q.as_slice()).unwrap();
            // Null space of J: the last n − rows columns of the full Q of Jᵀ = Q R.
            let qr = check.loop_jacobian.transpose().qr();
            let mut qt = nalgebra::DMatrix::identity(n, n);
            qr.q_tr_mul(&mut qt);
            let rank = model.n_loop_rows();
            let z = qt.rows(rank, n - rank).transpose();
            let dv = &v_start - &v;
            assert!((z.transpose() * &check.mass_matrix * &dv).amax() < 1e-10 * dv.amax());
            let dq = &q_start - &q;
            let zm = z.transpose() * &check.mass_matrix * &dq;
            assert!(zm.amax() < 1e-3 * dq.amax(), "{:e}", zm.amax());
        }
    }
}
