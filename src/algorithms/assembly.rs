//! Loop assembly: the full spanning-tree configuration from the independent joints.
//!
//! The entry point here is [`assemble`]. Given the independent joints' values, it solves φ(q) = 0
//! for the dependent joints of every closed-loop submechanism by damped least-norm Newton steps.
//! Without a warm start it follows a continuation path from the reference configuration (the URDF's
//! q = 0, where every loop is closed) to the target, with a tangent predictor and a Newton
//! corrector, so the solution stays on the physical assembly branch. Least-norm steps leave idle
//! passive motions (joints the loops do not determine, such as RH5v2's wrist links) where they
//! start. Joints of submechanisms without loops that are neither independent nor constrained keep
//! their start value.
//!
//! Targets are checked before any work: finite, close enough to q = 0 for the continuation to
//! reach in [`AssemblySettings::max_continuation_steps`] steps, and, with
//! [`AssemblySettings::check_limits`], within the independent joints' position limits
//! ([`check_within_limits`]).

use super::closure::compute_loop_jacobian;
use crate::model::{Data, JointKind, Model, ModelError};
use crate::Error;
use nalgebra::{DMatrix, DVector};

/// Settings of [`assemble`].
#[derive(Clone, Debug, PartialEq)]
pub struct AssemblySettings {
    /// Converged when every loop residual is below this (m). Default `1e-12`.
    pub tolerance: f64,
    /// Newton iterations per corrector. Default `12`.
    pub max_newton_iterations: usize,
    /// Largest change of any independent joint per continuation step (rad or m). Default `0.05`.
    pub max_step: f64,
    /// Smallest continuation step, as a fraction of the path, before giving up. Default `1e-6`.
    pub min_step_fraction: f64,
    /// Levenberg-Marquardt damping of the least-norm step, relative to ‖J Jᵀ‖. Default `1e-14`.
    pub damping: f64,
    /// Most continuation steps (each of at most `max_step`) before giving up; a target farther
    /// from q = 0 than `max_step · max_continuation_steps` is refused up front. Default `10000`
    /// (500 rad or m at the default `max_step`).
    pub max_continuation_steps: usize,
    /// Refuse targets outside the independent joints' position limits (the URDF's). Default
    /// `false`: the loops close beyond the limits too (a simulated plant, a sweep); the places
    /// that take a target from the user (a problem's start, `model --assemble`) check it.
    pub check_limits: bool,
}

impl Default for AssemblySettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_newton_iterations: 12,
            max_step: 0.05,
            min_step_fraction: 1e-6,
            damping: 1e-14,
            max_continuation_steps: 10_000,
            check_limits: false,
        }
    }
}

/// An assembled configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Assembly {
    /// Full configuration (nq), loops closed.
    pub q: DVector<f64>,
    /// Largest |φ_i| at `q` (m).
    pub residual: f64,
    /// Continuation steps taken (0 when a warm start converged directly).
    pub continuation_steps: usize,
    /// Newton iterations in total.
    pub newton_iterations: usize,
}

/// Why an assembly failed: the mechanism, the residual reached, and where.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "cannot assemble submechanism `{mechanism}` (worst loop `{loop_name}`): {reason}; residual \
     {residual:.3e} m at {reached:.1}% of the path to {target}; its joints there: \
     {joints}"
)]
pub struct AssemblyError {
    /// Submechanism that could not be closed.
    pub mechanism: String,
    /// Its loop with the largest residual.
    pub loop_name: String,
    /// Why.
    pub reason: String,
    /// Largest loop residual reached (m).
    pub residual: f64,
    /// How far along the continuation path (percent).
    pub reached: f64,
    /// The submechanism's independent joints and their targets, as `name = value` pairs.
    pub target: String,
    /// The submechanism's joint values where it failed, as `name = value` pairs.
    pub joints: String,
}

/// Checks that every value of `q_independent` (one per [`Model::independent_joints`]) is finite
/// and within its joint's position limits (tolerance 1e-9 relative). `what` says where the values
/// come from in the error, which names the joint, the value and the limits, and suggests degrees
/// when the value read as degrees would fit.
pub fn check_within_limits(model: &Model, q_independent: &[f64], what: &str) -> Result<(), Error> {
    let ind = model.independent_joints();
    if q_independent.len() != ind.len() {
        return Err(Error::Dimension {
            what: "independent joint values",
            expected: ind.len(),
            got: q_independent.len(),
        });
    }
    for (&j, &value) in ind.iter().zip(q_independent) {
        let joint = &model.joints()[j];
        if !value.is_finite() {
            return Err(ModelError::NonFinite {
                what: format!("{what}: value of joint `{}`", joint.name),
            }
            .into());
        }
        let (lower, upper) = (joint.limits.lower, joint.limits.upper);
        let tol = 1e-9 * (1.0 + value.abs());
        if value >= lower - tol && value <= upper + tol {
            continue;
        }
        let revolute = joint.kind == JointKind::Revolute;
        let rad = value.to_radians();
        let hint = if revolute && rad >= lower && rad <= upper {
            format!("; is it in degrees? {value}° = {rad:.4} rad")
        } else {
            String::new()
        };
        return Err(ModelError::OutsideLimits {
            what: what.to_string(),
            joint: joint.name.clone(),
            value,
            lower,
            upper,
            unit: if revolute { "rad" } else { "m" },
            hint,
        }
        .into());
    }
    Ok(())
}

/// Assembles the loops with the independent joints at `q_independent` (one value per entry of
/// [`Model::independent_joints`], in that order).
///
/// With `warm_start` (nq), Newton starts there (independent joints replaced by their targets); if
/// it does not converge, or without a warm start, continuation runs from q = 0. Writes the loop
/// residual and Jacobian into `data`.
///
/// Long: Newton from the warm start, then continuation from q = 0, sharing one failure report.
pub fn assemble(
    model: &Model,
    data: &mut Data,
    q_independent: &[f64],
    warm_start: Option<&[f64]>,
    settings: &AssemblySettings,
) -> Result<Assembly, Error> {
    let ind = model.independent_joints();
    if q_independent.len() != ind.len() {
        return Err(Error::Dimension {
            what: "independent joint values",
            expected: ind.len(),
            got: q_independent.len(),
        });
    }
    if let Some(i) = q_independent.iter().position(|x| !x.is_finite()) {
        return Err(ModelError::NonFinite {
            what: format!("value of independent joint `{}`", model.joints()[ind[i]].name),
        }
        .into());
    }
    if settings.check_limits {
        check_within_limits(model, q_independent, "assembly target")?;
    }
    let dep = model.dependent_joints();
    let mut solver = Newton::new(model, &dep, settings);
    if let Some(w) = warm_start {
        model.check_size("warm start", w.len())?;
        let mut q = DVector::from_column_slice(w);
        for (&j, &v) in ind.iter().zip(q_independent) {
            q[j] = v;
        }
        if let Ok(iters) = solver.correct(model, data, &mut q, None) {
            let residual = solver.residual(model, data, &q)?;
            return Ok(Assembly { q, residual, continuation_steps: 0, newton_iterations: iters });
        }
    }
    // Continuation from the reference configuration.
    let mut q = DVector::zeros(model.nv());
    let start: Vec<f64> = ind.iter().map(|&j| q[j]).collect();
    let span = start.iter().zip(q_independent).map(|(a, b)| (b - a).abs()).fold(0.0, f64::max);
    check_path_length(model, q_independent, span, settings)?;
    let mut iterations = solver.correct(model, data, &mut q, None).map_err(|e| {
        e.into_error(
            model,
            "the reference configuration q = 0 is not assembled",
            0.0,
            q_independent,
        )
    })?;
    let mut t = 0.0;
    let mut h = if span > 0.0 { (settings.max_step / span).min(1.0) } else { 1.0 };
    let mut steps = 0;
    // Every attempt either advances or halves the step; this bounds the halvings too.
    let mut attempts = 0usize;
    let max_attempts = 4 * settings.max_continuation_steps + 100;
    while t < 1.0 {
        attempts += 1;
        if attempts > max_attempts {
            return Err(ModelError::InvalidOption {
                reason: format!(
                    "loop assembly: the continuation did not reach the target in {max_attempts} \
                     attempts ({steps} steps, {:.1}% of the path); \
                     AssemblySettings::max_continuation_steps bounds it",
                    100.0 * t
                ),
            }
            .into());
        }
        let h_try = h.min(1.0 - t);
        let t_next = t + h_try;
        let mut q_try = q.clone();
        for (k, &j) in ind.iter().enumerate() {
            q_try[j] = start[k] + t_next * (q_independent[k] - start[k]);
        }
        // Tangent predictor: dependent joints follow the independent ones to first order.
        let dq_ind: Vec<(usize, f64)> = ind.iter().map(|&j| (j, q_try[j] - q[j])).collect();
        solver.predict(model, data, &q, &dq_ind, &mut q_try)?;
        let q_pred = q_try.clone();
        match solver.correct(model, data, &mut q_try, Some(&q_pred)) {
            Ok(it) => {
                iterations += it;
                q = q_try;
                t = t_next;
                steps += 1;
                h = (h_try * 1.5).min(if span > 0.0 { settings.max_step / span } else { 1.0 });
            }
            Err(e) => {
                h = h_try / 2.0;
                if h < settings.min_step_fraction {
                    let reason = "continuation stalled: the target is outside the workspace or \
                                  beyond a singularity";
                    return Err(e.into_error(model, reason, 100.0 * t, q_independent));
                }
            }
        }
    }
    let residual = solver.residual(model, data, &q)?;
    Ok(Assembly { q, residual, continuation_steps: steps, newton_iterations: iterations })
}

/// Refuses a continuation path longer than `max_continuation_steps` steps of `max_step`,
/// naming the farthest joint.
fn check_path_length(
    model: &Model,
    target: &[f64],
    span: f64,
    settings: &AssemblySettings,
) -> Result<(), Error> {
    if model.n_loop_rows() == 0 || settings.max_step.is_nan() || settings.max_step <= 0.0 {
        return Ok(());
    }
    let steps = span / settings.max_step;
    if steps <= settings.max_continuation_steps as f64 {
        return Ok(());
    }
    let ind = model.independent_joints();
    let far =
        target
            .iter()
            .enumerate()
            .fold(0, |best, (k, x)| if x.abs() > target[best].abs() { k } else { best });
    let name = ind.get(far).map_or("?", |&j| model.joints()[j].name.as_str());
    Err(ModelError::InvalidOption {
        reason: format!(
            "loop assembly: `{name}` = {} is {span:.3e} from the reference configuration q = 0; the \
             continuation would need {steps:.3e} steps of {} (at most {}: \
             AssemblySettings::max_continuation_steps)",
            target[far], settings.max_step, settings.max_continuation_steps
        ),
    }
    .into())
}

/// Failure of one corrector: which loop row is worst and why, and the configuration there.
struct CorrectorFailure {
    row: usize,
    residual: f64,
    reason: String,
    q: DVector<f64>,
}

impl CorrectorFailure {
    fn into_error(self, model: &Model, reason: &str, reached: f64, target: &[f64]) -> Error {
        let l = model
            .loops()
            .iter()
            .find(|l| self.row >= l.row_offset && self.row < l.row_offset + l.axes.len());
        let (mechanism, loop_name, joints, target) = match l {
            Some(l) => {
                let sub = &model.submechanisms()[l.submechanism];
                let joints = sub
                    .joints
                    .iter()
                    .map(|&j| format!("{} = {:.6}", model.joints()[j].name, self.q[j]))
                    .collect::<Vec<_>>()
                    .join(", ");
                let ind = model.independent_joints();
                let target = sub
                    .independent
                    .iter()
                    .filter_map(|j| ind.iter().position(|i| i == j))
                    .map(|k| format!("{} = {:.6}", model.joints()[ind[k]].name, target[k]))
                    .collect::<Vec<_>>()
                    .join(", ");
                (sub.name.clone(), l.name.clone(), joints, target)
            }
            None => (String::new(), String::new(), String::new(), String::new()),
        };
        Error::Assembly(Box::new(AssemblyError {
            mechanism,
            loop_name,
            reason: format!("{reason} ({})", self.reason),
            residual: self.residual,
            reached,
            target,
            joints,
        }))
    }
}

/// Damped least-norm Newton on the dependent joints.
struct Newton<'a> {
    dep: &'a [usize],
    settings: &'a AssemblySettings,
    jd: DMatrix<f64>,
}

impl<'a> Newton<'a> {
    fn new(model: &Model, dep: &'a [usize], settings: &'a AssemblySettings) -> Self {
        Self { dep, settings, jd: DMatrix::zeros(model.n_loop_rows(), dep.len()) }
    }

    fn residual(&self, model: &Model, data: &mut Data, q: &DVector<f64>) -> Result<f64, Error> {
        Ok(super::closure::loop_residual(model, data, q.as_slice())?.amax())
    }

    /// Least-norm solution `x` of `J_D x = rhs` (damped).
    fn least_norm(&self, rhs: &DVector<f64>) -> Option<DVector<f64>> {
        let jjt = &self.jd * self.jd.transpose();
        let scale = jjt.amax().max(1e-300);
        let mut m = jjt;
        for i in 0..m.nrows() {
            m[(i, i)] += self.settings.damping * scale;
        }
        let y = m.cholesky()?.solve(rhs);
        Some(self.jd.transpose() * y)
    }

    fn load_jacobian(&mut self, data: &Data) {
        for (c, &j) in self.dep.iter().enumerate() {
            self.jd.set_column(c, &data.loop_jacobian.column(j));
        }
    }

    /// Adds the tangent step `−J_D⁺ J_I Δq_I` to the dependent joints of `q_out`.
    fn predict(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &DVector<f64>,
        dq_ind: &[(usize, f64)],
        q_out: &mut DVector<f64>,
    ) -> Result<(), Error> {
        if model.n_loop_rows() == 0 {
            return Ok(());
        }
        compute_loop_jacobian(model, data, q.as_slice())?;
        self.load_jacobian(data);
        let mut rhs = DVector::zeros(model.n_loop_rows());
        for &(j, d) in dq_ind {
            rhs -= data.loop_jacobian.column(j) * d;
        }
        if let Some(x) = self.least_norm(&rhs) {
            for (c, &j) in self.dep.iter().enumerate() {
                q_out[j] += x[c];
            }
        }
        Ok(())
    }

    /// Newton corrector; returns the iterations used. With `predicted`, rejects solutions that
    /// drift far from the prediction (a jump to another assembly branch).
    fn correct(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &mut DVector<f64>,
        predicted: Option<&DVector<f64>>,
    ) -> Result<usize, CorrectorFailure> {
        let fail = |data: &Data, q: &DVector<f64>, reason: &str| {
            let (row, residual) = data
                .loop_residual
                .iter()
                .enumerate()
                .map(|(i, r)| (i, r.abs()))
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            CorrectorFailure { row, residual, reason: reason.into(), q: q.clone() }
        };
        if model.n_loop_rows() == 0 {
            return Ok(0);
        }
        let tol = self.settings.tolerance;
        for it in 0..=self.settings.max_newton_iterations {
            if compute_loop_jacobian(model, data, q.as_slice()).is_err() {
                return Err(fail(data, q, "invalid configuration"));
            }
            let norm = data.loop_residual.amax();
            if !norm.is_finite() {
                return Err(fail(data, q, "non-finite residual"));
            }
            if norm <= tol {
                return Ok(it);
            }
            if it == self.settings.max_newton_iterations {
                break;
            }
            self.load_jacobian(data);
            let rhs = -data.loop_residual.clone();
            let Some(step) = self.least_norm(&rhs) else {
                return Err(fail(data, q, "singular loop Jacobian"));
            };
            // Backtracking: accept the first step length that reduces the residual.
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..12 {
                let mut trial = q.clone();
                for (c, &j) in self.dep.iter().enumerate() {
                    trial[j] += alpha * step[c];
                }
                let r = match super::closure::loop_residual(model, data, trial.as_slice()) {
                    Ok(r) => r.amax(),
                    Err(_) => f64::INFINITY,
                };
                if r < norm {
                    *q = trial;
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                let _ = super::closure::loop_residual(model, data, q.as_slice());
                return Err(fail(data, q, "no descent step (singular or unreachable)"));
            }
            if let Some(p) = predicted {
                let drift = self.dep.iter().map(|&j| (q[j] - p[j]).abs()).fold(0.0, f64::max);
                if drift > 0.2 {
                    return Err(fail(data, q, "corrector left the assembly branch"));
                }
            }
        }
        Err(fail(data, q, "Newton did not converge"))
    }
}
