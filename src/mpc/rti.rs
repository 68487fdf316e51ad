//! One real-time iteration: the Gauss-Newton QP of the horizon at the current iterate, solved by
//! the structured Riccati interior point within a fixed iteration budget.
//!
//! The entry point here is [`RtiQp`]. The QP is the SQP subproblem of
//! [`crate::ocp::EulerTranscription`] (see [`crate::sqp`]) without globalization: the step is
//! taken in full, as a real-time iteration does (the previous solution, shifted by one tick, is
//! close to the new one, so the Newton-type step converges over the ticks). Its patterns are
//! fixed once; each iteration writes values only.

use super::settings::MpcSettings;
use crate::nlp::Nlp;
use crate::ocp::reduction::OcpQpSolver;
use crate::ocp::{EulerTranscription, Relinearization};
use crate::qp::ocp_ipm::IpmSettings;
use crate::qp::{CscMatrix, QpInfo, QpSolver, QpStatus, SparseQp};
use crate::sqp::GaussNewtonPlan;
use crate::Error;
use std::time::Instant;

/// The QP of a real-time iteration and its structured backend.
pub struct RtiQp {
    qp: SparseQp,
    jac_map: Vec<usize>,
    hess_map: Vec<usize>,
    gn: GaussNewtonPlan,
    backend: OcpQpSolver,
    xl: Vec<f64>,
    xu: Vec<f64>,
    cons: Vec<f64>,
    jac: Vec<f64>,
    weights: Vec<f64>,
    ls_jac: Vec<f64>,
    hess: Vec<f64>,
}

/// How a real-time iteration went.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RtiStats {
    /// The QP backend's status (`MaxIterations` when the budget ran out first).
    pub status: QpStatus,
    /// Interior-point iterations.
    pub qp_iterations: u32,
    /// Largest |step| entry.
    pub step: f64,
    /// Largest constraint violation of the NLP at the linearization point.
    pub violation: f64,
    /// Where the time went.
    pub timing: RtiTiming,
}

/// Wall time of the parts of one real-time iteration (s).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct RtiTiming {
    /// The NLP's constraints, gradient, Jacobian and least-squares residuals at the iterate
    /// (the dynamics and loop derivatives).
    pub evaluation: f64,
    /// The Gauss-Newton Hessian, the QP's values and their load into the backend.
    pub assembly: f64,
    /// The elimination to the stage QP ([`QpInfo::reduce_time`]).
    pub reduction: f64,
    /// The interior-point solve of the stage QP.
    pub ipm: f64,
    /// The recovery of the full step and multipliers.
    pub recovery: f64,
}

impl RtiTiming {
    /// The sum of `self` and `other`, part by part.
    pub fn add(&self, other: &Self) -> Self {
        Self {
            evaluation: self.evaluation + other.evaluation,
            assembly: self.assembly + other.assembly,
            reduction: self.reduction + other.reduction,
            ipm: self.ipm + other.ipm,
            recovery: self.recovery + other.recovery,
        }
    }
}

fn qp_error(e: crate::qp::QpError) -> Error {
    e.into()
}

fn eval_error(e: crate::nlp::EvalError) -> Error {
    crate::model::ModelError::InvalidOption { reason: format!("MPC evaluation failed: {e}") }.into()
}

impl RtiQp {
    /// Fixes the QP patterns of `nlp` and builds the backend with the interior-point budget
    /// and tolerance of `settings` ([`MpcSettings::qp_iterations`],
    /// [`MpcSettings::qp_tolerance`]).
    pub fn new(nlp: &mut EulerTranscription, settings: &MpcSettings) -> Result<Self, Error> {
        let (qp_iterations, qp_tolerance) = (settings.qp_iterations, settings.qp_tolerance);
        let (n, m) = (nlp.num_variables(), nlp.num_constraints());
        let jp = nlp.jacobian_pattern();
        let (a, jac_map) = CscMatrix::from_triplets(m, n, &jp.rows, &jp.cols).map_err(qp_error)?;
        let ls =
            nlp.least_squares_pattern().ok_or_else(|| crate::model::ModelError::InvalidOption {
                reason: "the MPC needs a least-squares objective".into(),
            })?;
        let gn = GaussNewtonPlan::new(&ls, n)?;
        let hp = gn.pattern();
        let (p, hess_map) = CscMatrix::from_triplets(n, n, &hp.rows, &hp.cols).map_err(qp_error)?;
        let mut qp = SparseQp::new(p, a);
        let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
        nlp.variable_bounds(&mut xl, &mut xu);
        // Equality rows: any value makes the pattern; the solve sets them.
        qp.l.fill(0.0);
        qp.u.fill(0.0);
        let mut backend = OcpQpSolver::new(nlp.layout(), &qp)?;
        // The iteration takes the primal step only.
        backend.set_equality_multipliers(false);
        let defaults = IpmSettings::default();
        backend.set_ipm_settings(IpmSettings {
            max_iter: qp_iterations,
            tol: qp_tolerance,
            tol_acceptable: defaults.tol_acceptable.max(qp_tolerance),
            ..defaults
        });
        Ok(Self {
            qp,
            jac_map,
            hess_map,
            gn,
            backend,
            xl,
            xu,
            cons: vec![0.0; m],
            jac: vec![0.0; jp.len()],
            weights: vec![0.0; ls.n_residuals],
            ls_jac: vec![0.0; ls.jacobian.len()],
            hess: vec![0.0; hp.len()],
        })
    }

    /// Moves the kept linearization one stage earlier, with the iterate's and `nlp`'s shift
    /// ([`EulerTranscription::shift_knots`]); the next [`RtiQp::solve`] must relinearize the
    /// first knot and the last ones ([`Relinearization::shifted`]).
    pub fn shift(&mut self) {
        self.backend.shift();
    }

    /// Linearizes `nlp` at `x` (the derivatives of the knots `plan` marks; the others keep
    /// those of the last solve, shifted) and solves the QP; `step` receives the step
    /// (length n).
    pub fn solve(
        &mut self,
        nlp: &mut EulerTranscription,
        x: &[f64],
        step: &mut [f64],
        plan: &Relinearization,
    ) -> Result<RtiStats, Error> {
        let start = Instant::now();
        let partial = !plan.is_all();
        if partial {
            nlp.relinearize(x, plan).map_err(eval_error)?;
        }
        // The gradient first: it evaluates the knots with derivatives, which the constraints
        // then reuse (the other order evaluates every knot twice).
        nlp.gradient(x, &mut self.qp.q).map_err(eval_error)?;
        nlp.constraints(x, &mut self.cons).map_err(eval_error)?;
        nlp.jacobian_values(x, &mut self.jac).map_err(eval_error)?;
        nlp.least_squares_values(x, &mut self.weights, &mut self.ls_jac).map_err(eval_error)?;
        let evaluated = Instant::now();
        self.gn.values(1.0, &self.weights, &self.ls_jac, &mut self.hess);
        self.qp.P.nzval.fill(0.0);
        for (&slot, &v) in self.hess_map.iter().zip(&self.hess) {
            self.qp.P.nzval[slot] += v;
        }
        self.qp.A.nzval.fill(0.0);
        for (&slot, &v) in self.jac_map.iter().zip(&self.jac) {
            self.qp.A.nzval[slot] += v;
        }
        for (i, &c) in self.cons.iter().enumerate() {
            self.qp.l[i] = -c;
            self.qp.u[i] = -c;
        }
        for (j, &xj) in x.iter().enumerate() {
            self.qp.lb[j] = self.xl[j] - xj;
            self.qp.ub[j] = self.xu[j] - xj;
        }
        if partial {
            self.backend.update_values_relinearized(&self.qp, plan)?;
        } else {
            self.backend.update_values(&self.qp)?;
        }
        let assembled = Instant::now();
        let status = self.backend.solve();
        let info: QpInfo = self.backend.info();
        let timing = RtiTiming {
            evaluation: (evaluated - start).as_secs_f64(),
            assembly: (assembled - evaluated).as_secs_f64(),
            reduction: info.reduce_time,
            ipm: info.reduced_solve_time,
            recovery: info.recover_time,
        };
        step.copy_from_slice(self.backend.solution().x);
        Ok(RtiStats {
            status,
            qp_iterations: info.iterations,
            step: step.iter().fold(0.0f64, |a, b| a.max(b.abs())),
            violation: self.cons.iter().fold(0.0f64, |a, b| a.max(b.abs())),
            timing,
        })
    }
}
