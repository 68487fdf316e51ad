//! Preallocated vectors of the SQP iteration.
//!
//! The entry point here is [`Work`]: every per-iteration vector lives here, sized once when the
//! solver is built, so the iteration itself does not allocate them.

/// Preallocated iteration vectors (scaled problem).
pub(crate) struct Work {
    pub(crate) x: Vec<f64>,
    pub(crate) xt: Vec<f64>,
    pub(crate) x_old: Vec<f64>,
    pub(crate) xl: Vec<f64>,
    pub(crate) xu: Vec<f64>,
    pub(crate) cl_raw: Vec<f64>,
    pub(crate) cu_raw: Vec<f64>,
    pub(crate) cl: Vec<f64>,
    pub(crate) cu: Vec<f64>,
    pub(crate) c: Vec<f64>,
    pub(crate) ct: Vec<f64>,
    pub(crate) f: f64,
    pub(crate) ft: f64,
    pub(crate) g: Vec<f64>,
    pub(crate) jac: Vec<f64>,
    pub(crate) lam: Vec<f64>,
    pub(crate) z: Vec<f64>,
    pub(crate) d: Vec<f64>,
    pub(crate) lam_qp: Vec<f64>,
    pub(crate) z_qp: Vec<f64>,
    pub(crate) jd: Vec<f64>,
    /// Last second-order-corrected step.
    pub(crate) dsoc: Vec<f64>,
    pub(crate) glag: Vec<f64>,
    pub(crate) glag_old: Vec<f64>,
    /// Multipliers of the last elastic step (zero after a normal step).
    pub(crate) lam_el: Vec<f64>,
    /// Rows of the augmented-Lagrangian term (1) or not (0).
    pub(crate) active: Vec<f64>,
    /// Their targets `t = bound − g`.
    pub(crate) target: Vec<f64>,
    /// Active variable bounds (1) or not (0).
    pub(crate) active_bounds: Vec<f64>,
    /// Their targets `t = bound − x`.
    pub(crate) bound_target: Vec<f64>,
}

impl Work {
    pub(crate) fn new(n: usize, m: usize, nnz: usize) -> Self {
        let vn = || vec![0.0; n];
        let vm = || vec![0.0; m];
        Self {
            x: vn(),
            xt: vn(),
            x_old: vn(),
            xl: vn(),
            xu: vn(),
            cl_raw: vm(),
            cu_raw: vm(),
            cl: vm(),
            cu: vm(),
            c: vm(),
            ct: vm(),
            f: 0.0,
            ft: 0.0,
            g: vn(),
            jac: vec![0.0; nnz],
            lam: vm(),
            z: vn(),
            d: vn(),
            lam_qp: vm(),
            z_qp: vn(),
            jd: vm(),
            dsoc: vn(),
            glag: vn(),
            glag_old: vn(),
            lam_el: vm(),
            active: vm(),
            target: vm(),
            active_bounds: vn(),
            bound_target: vn(),
        }
    }
}
