//! The workspace of the algorithms.

use super::Model;
use crate::spatial::{Force, Inertia, Motion, Se3};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

/// Every buffer the kinematics and dynamics algorithms (the layer above) write, sized for one
/// [`Model`].
///
/// Create it once with [`Model::create_data`] and reuse it: no algorithm allocates. Fields are
/// documented with the algorithm that fills them; "local" means expressed in the joint's frame,
/// "world" in the base frame.
#[derive(Clone, Debug)]
pub struct Data {
    /// Placement of each joint frame in its parent joint frame (forward kinematics).
    pub li_mi: Vec<Se3>,
    /// Placement of each joint frame in the base frame (forward kinematics).
    pub o_mi: Vec<Se3>,
    /// Placement of each frame in the base frame (`update_frame_placements`).
    pub o_mf: Vec<Se3>,
    /// Spatial velocity of each body, local (kinematics with v, RNEA).
    pub v: Vec<Motion>,
    /// Spatial acceleration of each body, local; RNEA includes gravity (a − g).
    pub a: Vec<Motion>,
    /// Force transmitted by each joint, local (RNEA backward pass).
    pub f: Vec<Force>,
    /// Joint efforts (RNEA), nv.
    pub tau: DVector<f64>,
    /// Joint-space mass matrix M(q) (CRBA, full symmetric), nv × nv.
    pub mass_matrix: DMatrix<f64>,
    /// ∂τ/∂q (RNEA derivatives), nv × nv, row i = τ_i.
    pub dtau_dq: DMatrix<f64>,
    /// ∂τ/∂v (RNEA derivatives), nv × nv, row i = τ_i.
    pub dtau_dv: DMatrix<f64>,
    /// Composite inertia of each subtree, local (CRBA).
    pub ycrb: Vec<Inertia>,
    /// Joint motion axes in the world frame (RNEA derivatives, Jacobians).
    pub o_s: Vec<Vector6<f64>>,
    /// World velocity of each body (RNEA derivatives).
    pub o_v: Vec<Motion>,
    /// World acceleration of each body, gravity included (RNEA derivatives).
    pub o_a: Vec<Motion>,
    /// ψ_i = v_parent × S_i, world (RNEA derivatives).
    pub psi: Vec<Vector6<f64>>,
    /// φ_i = a_parent × S_i + v_parent × ψ_i, world (RNEA derivatives).
    pub phi: Vec<Vector6<f64>>,
    /// World-frame composite terms of each subtree (CRBA, RNEA derivatives).
    pub o_sub: Vec<SubtreeTerms>,
    /// A 6 × nv scratch Jacobian (rows `[linear; angular]`).
    pub jacobian: DMatrix<f64>,
    /// Loop residual φ(q) (m), one row per constrained axis (loop closure).
    pub loop_residual: DVector<f64>,
    /// Loop Jacobian J_c = ∂φ/∂q, rows × nv (loop closure).
    pub loop_jacobian: DMatrix<f64>,
    /// Velocity-level loop residual J_c v (m/s).
    pub loop_velocity: DVector<f64>,
    /// Acceleration drift J̇_c v (m/s²): φ̈ = J_c a + J̇_c v.
    pub loop_drift: DVector<f64>,
    /// ∂(J_cᵀ λ)/∂q, nv × nv, symmetric (closure derivatives).
    pub djtl_dq: DMatrix<f64>,
    /// Joint accelerations q̈ (constrained forward dynamics), nv.
    pub ddq: DVector<f64>,
    /// Loop-closure forces λ (constrained forward dynamics), one per loop row, with
    /// `M q̈ + b = τ + J_cᵀ λ` (N, or N m for rows of rotational joints' loops).
    pub lambda_c: DVector<f64>,
    /// Cholesky factor of the mass matrix, lower triangle (constrained forward dynamics).
    pub(crate) mass_chol: DMatrix<f64>,
    /// `M⁻¹ J_cᵀ`, nv × rows (constrained forward dynamics, loop projection).
    pub(crate) minv_jt: DMatrix<f64>,
    /// Cholesky factor of the Delassus matrix `J_c M⁻¹ J_cᵀ`, rows × rows (constrained forward
    /// dynamics, loop projection).
    pub(crate) delassus_chol: DMatrix<f64>,
    /// Loop-row scratch vector.
    pub(crate) scratch_rows: DVector<f64>,
    /// Joint-space scratch vector (loop projection).
    pub(crate) scratch_nv: DVector<f64>,
    /// Per-joint 3-vector scratch (loop closure).
    pub(crate) scratch3: Vec<Vector3<f64>>,
    /// Joint-index scratch (loop closure).
    pub(crate) scratch_joints: Vec<usize>,
}

impl Data {
    /// Buffers sized for `model`, zero-initialised.
    pub fn new(model: &Model) -> Self {
        let n = model.nv();
        let nf = model.frames().len();
        Self {
            li_mi: vec![Se3::identity(); n],
            o_mi: vec![Se3::identity(); n],
            o_mf: vec![Se3::identity(); nf],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            f: vec![Force::zero(); n],
            tau: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            dtau_dq: DMatrix::zeros(n, n),
            dtau_dv: DMatrix::zeros(n, n),
            ycrb: vec![Inertia::zero(); n],
            o_s: vec![Vector6::zeros(); n],
            o_v: vec![Motion::zero(); n],
            o_a: vec![Motion::zero(); n],
            psi: vec![Vector6::zeros(); n],
            phi: vec![Vector6::zeros(); n],
            o_sub: vec![SubtreeTerms::default(); n],
            jacobian: DMatrix::zeros(6, n),
            loop_residual: DVector::zeros(model.n_loop_rows()),
            loop_jacobian: DMatrix::zeros(model.n_loop_rows(), n),
            loop_velocity: DVector::zeros(model.n_loop_rows()),
            loop_drift: DVector::zeros(model.n_loop_rows()),
            djtl_dq: DMatrix::zeros(n, n),
            ddq: DVector::zeros(n),
            lambda_c: DVector::zeros(model.n_loop_rows()),
            mass_chol: DMatrix::zeros(n, n),
            minv_jt: DMatrix::zeros(n, model.n_loop_rows()),
            delassus_chol: DMatrix::zeros(model.n_loop_rows(), model.n_loop_rows()),
            scratch_rows: DVector::zeros(model.n_loop_rows()),
            scratch_nv: DVector::zeros(n),
            scratch3: vec![Vector3::zeros(); n],
            scratch_joints: Vec::with_capacity(n),
        }
    }
}

/// World-frame quantities summed over a subtree (bodies of a joint and all its descendants),
/// in a parameterisation where sums are plain sums.
///
/// The composite spatial inertia acts on a motion `(v, ω)` (at the world origin) as
/// `(m v − c× ω, c× v + I_o ω)` with `c = first_moment`. The operator `B` of the RNEA
/// derivatives (∂f/∂v-like term `v×* Y − Y v× + (Y v)×̄*`) has only right-hand blocks:
/// `B (x_v, x_ω) = (−2 [momentum]× x_ω, b_ang x_ω)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SubtreeTerms {
    /// Total mass (kg).
    pub mass: f64,
    /// Σ m c: first moment of mass about the world origin (kg m).
    pub first_moment: Vector3<f64>,
    /// Rotational inertia about the world origin, world axes (kg m²).
    pub rot_inertia: Matrix3<f64>,
    /// Σ linear momentum of the bodies (kg m/s).
    pub momentum: Vector3<f64>,
    /// Lower-right block of the operator B (kg m²/s).
    pub b_ang: Matrix3<f64>,
    /// Σ body forces `Y a + v ×* Y v − f_ext`, world (N, N m).
    pub force: Force,
}

impl SubtreeTerms {
    /// Composite inertia times a motion 6-vector `[linear; angular]`.
    #[inline]
    pub fn inertia_mul(&self, x: &Vector6<f64>) -> Vector6<f64> {
        let xv = Vector3::new(x[0], x[1], x[2]);
        let xw = Vector3::new(x[3], x[4], x[5]);
        let lin = xv * self.mass - self.first_moment.cross(&xw);
        let ang = self.first_moment.cross(&xv) + self.rot_inertia * xw;
        Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    }
}
