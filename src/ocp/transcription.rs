//! Semi-implicit Euler multiple shooting of the lift problem, as a sparse [`Nlp`].
//!
//! The entry point here is [`EulerTranscription::new`]. Every knot keeps its own
//! [`crate::model::Data`]; values and derivatives are evaluated knot by knot in parallel (rayon)
//! and scattered into the fixed patterns stage by stage (see [`super::layout`]). The objective is
//! a weighted least-squares sum, so the SQP solver uses its Gauss-Newton Hessian `Jᵣᵀ W Jᵣ`.

use super::exact_hessian::ExactHessianPlan;
use super::hessian::{knot_curvature_values, HessianPlan};
use super::layout::{BlockPatterns, Layout};
use super::problem::LiftProblem;
use super::relinearization::Relinearization;
use super::tracking::TrackingReference;
use crate::algorithms::{
    compute_joint_jacobians, compute_loop_jacobian, compute_loop_jacobian_transpose_derivative,
    compute_rnea_derivatives, forward_kinematics, frame_jacobian, frame_placement, rnea,
    ReferenceFrame,
};
use crate::model::Data;
use crate::nlp::{EvalError, HessianKind, LeastSquaresPattern, Nlp, SparsityPattern};
use nalgebra::{DMatrix, DVector, Vector3};
use rayon::prelude::*;

/// Per-knot workspace and results.
#[derive(Clone, Debug)]
struct Knot {
    data: Data,
    /// `RNEA − Sᵀu − J_cᵀλ` (knots k < N).
    dyn_res: DVector<f64>,
    /// Positions of the tracked frames.
    frame_pos: Vec<Vector3<f64>>,
    /// World-aligned Jacobians (6 × nv) of the tracked frames.
    frame_jac: Vec<DMatrix<f64>>,
}

/// The state and controls of one knot, read from the NLP variables.
struct KnotInput<'a> {
    q: &'a [f64],
    v: &'a [f64],
    /// `(a, u, λ)` for knots k < N.
    controls: Option<(&'a [f64], &'a [f64], &'a [f64])>,
}

/// The lift problem transcribed by semi-implicit Euler multiple shooting.
#[derive(Clone, Debug)]
pub struct EulerTranscription {
    problem: LiftProblem,
    layout: Layout,
    patterns: BlockPatterns,
    knots: Vec<Knot>,
    values_at: Option<Vec<f64>>,
    derivatives_at: Option<Vec<f64>>,
    jac_pattern: SparsityPattern,
    /// Start of each stage's entries in the Jacobian values (N + 1 entries).
    jac_offsets: Vec<usize>,
    ls_pattern: LeastSquaresPattern,
    /// Start of each knot's residual rows (N + 2 entries).
    ls_rows: Vec<usize>,
    /// Start of each knot's residual-Jacobian entries (N + 2 entries).
    ls_offsets: Vec<usize>,
    /// Joints that move each tracked frame.
    frame_support: Vec<Vec<usize>>,
    x0: Vec<f64>,
    /// Hessian with projected loop curvature (see [`super::hessian`]); `None`: Gauss-Newton from
    /// the residuals, formed by the solver.
    hessian: Option<HessianPlan>,
    /// The Gauss-Newton part of `hessian` (lower triangle).
    gn_pattern: SparsityPattern,
    /// Workspaces of the curvature evaluation, one per knot 1..N.
    hessian_data: Vec<Data>,
    /// Exact Lagrangian Hessian (finite differences of analytic derivatives), if chosen.
    exact: Option<ExactHessianPlan>,
    /// Per-knot cost references (see [`super::tracking`]); `None`: the problem's constants.
    tracking: Option<TrackingReference>,
    /// A constant generalized effort `d` (nv) added to the actuators' in every dynamics row:
    /// `RNEA − Sᵀu − J_cᵀλ − d = 0`; `None`: zero.
    effort_offset: Option<DVector<f64>>,
}

fn failed(what: &'static str, e: crate::Error) -> EvalError {
    EvalError::Failed { what, detail: e.to_string() }
}

impl EulerTranscription {
    /// Transcribes `problem`, starting from `x0` (a warm start, see [`super::check_warm_start`])
    /// or from the default guess.
    pub fn new(problem: LiftProblem, x0: Option<Vec<f64>>) -> Result<Self, crate::Error> {
        let model = &problem.model;
        let layout = Layout::new(model, problem.intervals);
        let patterns = BlockPatterns::new(model);
        let nf = problem.frames.len();
        let knot = Knot {
            data: model.create_data(),
            dyn_res: DVector::zeros(model.nv()),
            frame_pos: vec![Vector3::zeros(); nf],
            frame_jac: vec![DMatrix::zeros(6, model.nv()); nf],
        };
        let knots = vec![knot; layout.n + 1];
        let frame_support = problem
            .frames
            .iter()
            .map(|f| {
                let mut s = Vec::new();
                let mut k = model.frames()[f.frame].parent;
                while let Some(j) = k {
                    s.push(j);
                    k = model.joints()[j].parent;
                }
                s.reverse();
                s
            })
            .collect();
        let x0 = match x0 {
            Some(x) => {
                if x.len() != layout.num_variables() {
                    return Err(crate::Error::Dimension {
                        what: "initial point",
                        expected: layout.num_variables(),
                        got: x.len(),
                    });
                }
                x
            }
            None => super::guess::default_guess(&problem, &layout)?,
        };
        let mut t = Self {
            problem,
            layout,
            patterns,
            knots,
            values_at: None,
            derivatives_at: None,
            jac_pattern: SparsityPattern::new(),
            jac_offsets: Vec::new(),
            ls_pattern: LeastSquaresPattern::default(),
            ls_rows: Vec::new(),
            ls_offsets: Vec::new(),
            frame_support,
            x0,
            hessian: None,
            gn_pattern: SparsityPattern::new(),
            hessian_data: Vec::new(),
            exact: None,
            tracking: None,
            effort_offset: None,
        };
        t.build_jacobian_pattern();
        t.build_least_squares_pattern();
        Ok(t)
    }

    /// Use the Hessian with projected loop curvature, or (the default) the plain Gauss-Newton
    /// Hessian of the residuals, which converges faster (see [`super::hessian`]).
    pub fn set_loop_curvature(&mut self, on: bool) {
        if !on || self.layout.nc == 0 {
            self.hessian = None;
            return;
        }
        self.gn_pattern = self.gauss_newton_pattern();
        self.hessian = Some(HessianPlan::new(&self.problem.model, &self.layout, &self.gn_pattern));
    }

    /// Use the exact Lagrangian Hessian (constraint curvature by central differences of the
    /// analytic derivatives; indefinite, convexified by the SQP; `project`: each knot block
    /// projected onto the positive semidefinite cone instead). Checked against finite
    /// differences (`tests/ocp_transcription.rs`), but not a good SQP Hessian on the lift
    /// problems: the RH5 tree variants do not converge in 500 iterations with it.
    pub fn set_exact_hessian(&mut self, on: bool, project: bool) {
        self.hessian = None;
        self.exact = None;
        if on {
            self.gn_pattern = self.gauss_newton_pattern();
            self.exact = Some(ExactHessianPlan::new(
                &self.patterns,
                &self.layout,
                &self.gn_pattern,
                project,
            ));
        }
    }

    /// Lower triangle of `Jᵣᵀ W Jᵣ`, knot by knot (order used by [`Self::gauss_newton_values`]).
    fn gauss_newton_pattern(&self) -> SparsityPattern {
        let l = &self.layout;
        let ind = self.problem.model.independent_joints();
        let mut p = SparsityPattern::new();
        for k in 0..=l.n {
            if k >= 1 {
                for support in &self.frame_support {
                    for (a, &ja) in support.iter().enumerate() {
                        for &jb in &support[..=a] {
                            p.push(l.q(k) + ja.max(jb), l.q(k) + ja.min(jb));
                        }
                    }
                }
                for &j in ind {
                    p.push(l.q(k) + j, l.q(k) + j);
                }
                for &j in ind {
                    p.push(l.v(k) + j, l.v(k) + j);
                }
            }
            if k < l.n {
                for a in 0..l.na {
                    p.push(l.u(k) + a, l.u(k) + a);
                }
            }
        }
        p
    }

    /// Values of [`Self::gauss_newton_pattern`] times `sigma` (knots evaluated with derivatives).
    fn gauss_newton_values(&self, x: &[f64], sigma: f64, out: &mut [f64]) {
        let p = &self.problem;
        let l = &self.layout;
        let m = self.ls_pattern.n_residuals;
        let mut r = vec![0.0; m];
        let mut w = vec![0.0; m];
        self.residuals(x, &mut r, &mut w);
        let ni = p.model.independent_joints().len();
        let mut e = 0;
        for k in 0..=l.n {
            let mut row = self.ls_rows[k];
            if k >= 1 {
                for (f, support) in self.frame_support.iter().enumerate() {
                    let jac = &self.knots[k].frame_jac[f];
                    let wt = w[row];
                    for (a, &ja) in support.iter().enumerate() {
                        for &jb in &support[..=a] {
                            let mut h = 0.0;
                            for c in 0..3 {
                                h += jac[(c, ja)] * jac[(c, jb)];
                            }
                            out[e] = sigma * wt * h;
                            e += 1;
                        }
                    }
                    row += 3;
                }
                for _ in 0..2 * ni {
                    out[e] = sigma * w[row];
                    e += 1;
                    row += 1;
                }
            } else {
                row += 3 * p.frames.len() + 2 * ni;
            }
            if k < l.n {
                for a in 0..l.na {
                    out[e] = sigma * w[row] * p.control_scale[a] * p.control_scale[a];
                    e += 1;
                    row += 1;
                }
            }
        }
    }

    /// Per-knot cost references instead of the problem's constants (see [`super::tracking`]);
    /// `None` restores the constants. Errors on sizes that do not fit the problem.
    pub fn set_tracking(
        &mut self,
        tracking: Option<TrackingReference>,
    ) -> Result<(), crate::Error> {
        if let Some(t) = &tracking {
            let p = &self.problem;
            let ni = p.model.independent_joints().len();
            t.check(self.layout.n, p.frames.len(), ni, self.layout.na)?;
        }
        self.tracking = tracking;
        self.invalidate();
        Ok(())
    }

    /// A new start state `(q_0, v_0)` (nv each; a receding horizon moves it every tick).
    pub fn set_start(&mut self, q0: &DVector<f64>, v0: &DVector<f64>) -> Result<(), crate::Error> {
        self.problem.model.check_size("q0", q0.len())?;
        self.problem.model.check_size("v0", v0.len())?;
        self.problem.q0.copy_from(q0);
        self.problem.v0.copy_from(v0);
        self.invalidate();
        Ok(())
    }

    /// A constant generalized effort `d` (nv; N m or N per joint) acting in every dynamics row
    /// besides the actuators' (a disturbance estimate); `None` for none.
    pub fn set_effort_offset(&mut self, d: Option<DVector<f64>>) -> Result<(), crate::Error> {
        if let Some(d) = &d {
            self.problem.model.check_size("effort offset", d.len())?;
        }
        self.effort_offset = d;
        self.invalidate();
        Ok(())
    }

    /// Forgets the cached evaluations (the problem data changed).
    fn invalidate(&mut self) {
        self.values_at = None;
        self.derivatives_at = None;
    }

    /// The problem.
    pub fn problem(&self) -> &LiftProblem {
        &self.problem
    }

    /// The variable layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    fn input<'a>(&'a self, x: &'a [f64], k: usize) -> KnotInput<'a> {
        let l = &self.layout;
        let (q, v) = if k == 0 {
            (self.problem.q0.as_slice(), self.problem.v0.as_slice())
        } else {
            (&x[l.q(k)..l.q(k) + l.nv], &x[l.v(k)..l.v(k) + l.nv])
        };
        let controls = (k < l.n).then(|| {
            (
                &x[l.a(k)..l.a(k) + l.nv],
                &x[l.u(k)..l.u(k) + l.na],
                &x[l.lambda(k)..l.lambda(k) + l.nc],
            )
        });
        KnotInput { q, v, controls }
    }

    fn build_jacobian_pattern(&mut self) {
        let l = self.layout.clone();
        let pat = &self.patterns;
        let act = self.problem.model.active_joints().to_vec();
        let mut p = SparsityPattern::new();
        let mut offsets = Vec::with_capacity(l.n + 1);
        for k in 0..l.n {
            offsets.push(p.len());
            let r = l.dyn_row(k);
            if k >= 1 {
                for &(i, j) in &pat.dq {
                    p.push(r + i, l.q(k) + j);
                }
                for &(i, j) in &pat.ancestor {
                    p.push(r + i, l.v(k) + j);
                }
            }
            for &(i, j) in &pat.ancestor {
                p.push(r + i, l.a(k) + j);
            }
            for (a, &j) in act.iter().enumerate() {
                p.push(r + j, l.u(k) + a);
            }
            for &(row, j) in &pat.jc {
                p.push(r + j, l.lambda(k) + row);
            }
            let rv = r + l.nv;
            let rq = r + 2 * l.nv;
            for i in 0..l.nv {
                p.push(rv + i, l.v(k + 1) + i);
                if k >= 1 {
                    p.push(rv + i, l.v(k) + i);
                }
                p.push(rv + i, l.a(k) + i);
                p.push(rq + i, l.q(k + 1) + i);
                if k >= 1 {
                    p.push(rq + i, l.q(k) + i);
                }
                p.push(rq + i, l.v(k + 1) + i);
            }
            let rc = r + 3 * l.nv;
            for &(row, j) in &pat.jc {
                p.push(rc + row, l.q(k + 1) + j);
            }
        }
        offsets.push(p.len());
        self.jac_pattern = p;
        self.jac_offsets = offsets;
    }

    fn residuals_per_knot(&self, k: usize) -> usize {
        let ni = self.problem.model.independent_joints().len();
        3 * self.problem.frames.len() + 2 * ni + if k < self.layout.n { self.layout.na } else { 0 }
    }

    fn build_least_squares_pattern(&mut self) {
        let l = self.layout.clone();
        let ind = self.problem.model.independent_joints().to_vec();
        let mut p = SparsityPattern::new();
        let mut rows = Vec::with_capacity(l.n + 2);
        let mut offsets = Vec::with_capacity(l.n + 2);
        let mut row = 0;
        for k in 0..=l.n {
            rows.push(row);
            offsets.push(p.len());
            for support in &self.frame_support {
                for r in 0..3 {
                    if k >= 1 {
                        for &j in support {
                            p.push(row + r, l.q(k) + j);
                        }
                    }
                }
                row += 3;
            }
            for &j in &ind {
                if k >= 1 {
                    p.push(row, l.q(k) + j);
                }
                row += 1;
            }
            for &j in &ind {
                if k >= 1 {
                    p.push(row, l.v(k) + j);
                }
                row += 1;
            }
            if k < l.n {
                for a in 0..l.na {
                    p.push(row, l.u(k) + a);
                    row += 1;
                }
            }
            debug_assert_eq!(row - rows[k], self.residuals_per_knot(k));
        }
        rows.push(row);
        offsets.push(p.len());
        self.ls_pattern = LeastSquaresPattern { n_residuals: row, jacobian: p };
        self.ls_rows = rows;
        self.ls_offsets = offsets;
    }

    /// Moves every knot's evaluation one knot earlier (knot k takes knot k + 1's values and
    /// derivatives), as a receding horizon shifts its iterate by one tick; the last knot's slot
    /// then holds the first's, to be evaluated anew ([`Self::relinearize`] with a plan that
    /// includes it). Forgets the cached evaluation point.
    pub fn shift_knots(&mut self) {
        self.knots.rotate_left(1);
        self.invalidate();
    }

    /// Evaluates every knot's values at `x` and the derivatives of the knots `plan` names
    /// ([`Relinearization::derivatives`]); the other knots keep the derivatives of their last
    /// evaluation (with [`Self::shift_knots`]: of the knot they were a tick earlier). `x` then
    /// counts as evaluated: [`Nlp::gradient`], [`Nlp::jacobian_values`] and
    /// [`Nlp::least_squares_values`] at `x` use these derivatives until the next evaluation.
    /// The receding-horizon controller's real-time iteration with kept derivatives
    /// ([`super::relinearization`]).
    pub fn relinearize(&mut self, x: &[f64], plan: &Relinearization) -> Result<(), EvalError> {
        if plan.horizon() != self.layout.n {
            return Err(EvalError::Failed {
                what: "relinearization",
                detail: format!(
                    "a plan for {} intervals on a horizon of {}",
                    plan.horizon(),
                    self.layout.n
                ),
            });
        }
        let mut knots = std::mem::take(&mut self.knots);
        let this = &*self;
        let result: Result<(), EvalError> = knots
            .par_iter_mut()
            .enumerate()
            .try_for_each(|(k, knot)| this.evaluate_knot(x, k, knot, plan.derivatives(k)));
        self.knots = knots;
        result?;
        self.values_at = Some(x.to_vec());
        self.derivatives_at = Some(x.to_vec());
        Ok(())
    }

    /// Evaluates every knot's values (and derivatives when `derivatives`) at `x`, in parallel.
    fn evaluate(&mut self, x: &[f64], derivatives: bool) -> Result<(), EvalError> {
        if derivatives {
            if self.derivatives_at.as_deref() == Some(x) {
                return Ok(());
            }
        } else if self.values_at.as_deref() == Some(x) || self.derivatives_at.as_deref() == Some(x)
        {
            return Ok(());
        }
        let mut knots = std::mem::take(&mut self.knots);
        let this = &*self;
        let result: Result<(), EvalError> = knots
            .par_iter_mut()
            .enumerate()
            .try_for_each(|(k, knot)| this.evaluate_knot(x, k, knot, derivatives));
        self.knots = knots;
        result?;
        self.values_at = Some(x.to_vec());
        if derivatives {
            self.derivatives_at = Some(x.to_vec());
        }
        Ok(())
    }

    fn evaluate_knot(
        &self,
        x: &[f64],
        k: usize,
        knot: &mut Knot,
        derivatives: bool,
    ) -> Result<(), EvalError> {
        let model = &self.problem.model;
        let inp = self.input(x, k);
        let nc = self.layout.nc;
        let d = &mut knot.data;
        let what = if derivatives { "derivatives" } else { "constraints" };
        if let Some((a, _, lambda)) = inp.controls {
            if derivatives {
                compute_rnea_derivatives(model, d, inp.q, inp.v, a).map_err(|e| failed(what, e))?;
                if nc > 0 {
                    compute_loop_jacobian_transpose_derivative(model, d, inp.q, lambda)
                        .map_err(|e| failed(what, e))?;
                }
            } else {
                rnea(model, d, inp.q, inp.v, a).map_err(|e| failed(what, e))?;
            }
        }
        if nc > 0 {
            compute_loop_jacobian(model, d, inp.q).map_err(|e| failed(what, e))?;
        } else if derivatives {
            compute_joint_jacobians(model, d, inp.q).map_err(|e| failed(what, e))?;
        } else {
            forward_kinematics(model, d, inp.q).map_err(|e| failed(what, e))?;
        }
        if let Some((_, u, lambda)) = inp.controls {
            knot.dyn_res.copy_from(&d.tau);
            for (i, &j) in model.active_joints().iter().enumerate() {
                knot.dyn_res[j] -= u[i];
            }
            if nc > 0 {
                let l = DVector::from_column_slice(lambda);
                knot.dyn_res -= d.loop_jacobian.tr_mul(&l);
            }
            if let Some(off) = &self.effort_offset {
                knot.dyn_res -= off;
            }
        }
        for (f, target) in self.problem.frames.iter().enumerate() {
            knot.frame_pos[f] = frame_placement(model, d, target.frame).translation;
            if derivatives {
                frame_jacobian(
                    model,
                    d,
                    target.frame,
                    ReferenceFrame::LocalWorldAligned,
                    &mut knot.frame_jac[f],
                )
                .map_err(|e| failed(what, e))?;
            }
        }
        Ok(())
    }

    /// Residuals `r` and weights `w` of the objective `½ Σ w r²`, knot by knot.
    fn residuals(&self, x: &[f64], r: &mut [f64], w: &mut [f64]) {
        let p = &self.problem;
        let ind = p.model.independent_joints();
        let n = self.layout.n;
        for k in 0..=n {
            let inp = self.input(x, k);
            let running = k < n;
            let refs = self.tracking.as_ref().map(|t| &t.knots[k]);
            let mut row = self.ls_rows[k];
            for (f, t) in p.frames.iter().enumerate() {
                let wt = if running { t.running * p.dt } else { t.terminal };
                let target = refs.map_or(t.target, |r| r.frames[f]);
                let e = self.knots[k].frame_pos[f] - target;
                for c in 0..3 {
                    r[row] = e[c];
                    w[row] = wt;
                    row += 1;
                }
            }
            let (pr, pt) = p.posture_weights;
            for (i, &j) in ind.iter().enumerate() {
                let target = refs.map_or(p.posture_reference[i], |r| r.posture[i]);
                r[row] = inp.q[j] - target;
                w[row] = p.posture_factor[i] * if running { pr * p.dt } else { pt };
                row += 1;
            }
            let (vr, vt) = p.velocity_weights;
            for (i, &j) in ind.iter().enumerate() {
                r[row] = inp.v[j] - refs.map_or(0.0, |r| r.velocity[i]);
                w[row] = if running { vr * p.dt } else { vt };
                row += 1;
            }
            if let Some((_, u, _)) = inp.controls {
                for (a, &ua) in u.iter().enumerate() {
                    r[row] = p.control_scale[a] * (ua - refs.map_or(0.0, |r| r.control[a]));
                    w[row] = p.control_weight * p.dt;
                    row += 1;
                }
            }
        }
    }

    /// Writes the residual-Jacobian values in pattern order.
    fn residual_jacobian(&self, values: &mut [f64]) {
        let p = &self.problem;
        let ni = p.model.independent_joints().len();
        let n = self.layout.n;
        for k in 0..=n {
            let mut e = self.ls_offsets[k];
            if k >= 1 {
                for (f, support) in self.frame_support.iter().enumerate() {
                    let jac = &self.knots[k].frame_jac[f];
                    for r in 0..3 {
                        for &j in support {
                            values[e] = jac[(r, j)];
                            e += 1;
                        }
                    }
                }
                for _ in 0..2 * ni {
                    values[e] = 1.0;
                    e += 1;
                }
            }
            if k < n {
                for a in 0..self.layout.na {
                    values[e] = p.control_scale[a];
                    e += 1;
                }
            }
            debug_assert_eq!(e, self.ls_offsets[k + 1]);
        }
    }

    /// Writes one stage's Jacobian values (pattern order of [`Self::build_jacobian_pattern`]).
    fn stage_jacobian(&self, k: usize, out: &mut [f64]) {
        let l = &self.layout;
        let pat = &self.patterns;
        let dt = self.problem.dt;
        let d = &self.knots[k].data;
        let mut e = 0;
        let mut put = |v: f64| {
            out[e] = v;
            e += 1;
        };
        if k >= 1 {
            for &(i, j) in &pat.dq {
                let mut v = d.dtau_dq[(i, j)];
                if l.nc > 0 {
                    v -= d.djtl_dq[(i, j)];
                }
                put(v);
            }
            for &(i, j) in &pat.ancestor {
                put(d.dtau_dv[(i, j)]);
            }
        }
        for &(i, j) in &pat.ancestor {
            put(d.mass_matrix[(i, j)]);
        }
        for _ in 0..l.na {
            put(-1.0);
        }
        for &(row, j) in &pat.jc {
            put(-d.loop_jacobian[(row, j)]);
        }
        for _ in 0..l.nv {
            put(1.0);
            if k >= 1 {
                put(-1.0);
            }
            put(-dt);
            put(1.0);
            if k >= 1 {
                put(-1.0);
            }
            put(-dt);
        }
        let next = &self.knots[k + 1].data;
        for &(row, j) in &pat.jc {
            put(next.loop_jacobian[(row, j)]);
        }
    }
}

/// Runs `f(data, k, out)` for knots k = 1..=n in parallel, `out` being knot k's slice
/// `offsets[k-1]..offsets[k]` of `values` and `data` a per-knot workspace from `datas` (created
/// on first use).
fn per_knot<F>(
    problem: &LiftProblem,
    n: usize,
    datas: &mut Vec<Data>,
    values: &mut [f64],
    offsets: &[usize],
    f: F,
) -> Result<(), EvalError>
where
    F: Fn(&mut Data, usize, &mut [f64]) -> Result<(), crate::Error> + Sync,
{
    let mut chunks: Vec<(usize, &mut [f64])> = Vec::with_capacity(n);
    let mut rest = values;
    for k in 1..=n {
        let (head, tail) = rest.split_at_mut(offsets[k] - offsets[k - 1]);
        chunks.push((k, head));
        rest = tail;
    }
    if datas.len() != n {
        *datas = vec![problem.model.create_data(); n];
    }
    chunks
        .into_par_iter()
        .zip(datas.par_iter_mut())
        .try_for_each(|((k, out), data)| f(data, k, out).map_err(|e| failed("hessian", e)))
}

impl EulerTranscription {
    fn exact_hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        let Some(plan) = self.exact.as_ref() else {
            return Err(EvalError::NotImplemented("hessian_values"));
        };
        let (curv, gn) = values.split_at_mut(plan.gn_offset);
        let mut datas = std::mem::take(&mut self.hessian_data);
        let (problem, layout) = (&self.problem, &self.layout);
        let result =
            per_knot(problem, layout.n, &mut datas, curv, &plan.offsets, |data, k, out| {
                plan.knot_values(problem, layout, data, x, lambda, k, out)
            });
        self.hessian_data = datas;
        result?;
        self.gauss_newton_values(x, obj_factor, gn);
        Ok(())
    }
}

impl Nlp for EulerTranscription {
    fn num_variables(&self) -> usize {
        self.layout.num_variables()
    }

    fn num_constraints(&self) -> usize {
        self.layout.num_constraints()
    }

    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let l = &self.layout;
        let b = &self.problem.bounds;
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
        for k in 0..l.n {
            for a in 0..l.na {
                lower[l.u(k) + a] = b.u_lower[a];
                upper[l.u(k) + a] = b.u_upper[a];
            }
            for j in 0..l.nv {
                lower[l.q(k + 1) + j] = b.q_lower[j];
                upper[l.q(k + 1) + j] = b.q_upper[j];
                lower[l.v(k + 1) + j] = b.v_lower[j];
                upper[l.v(k + 1) + j] = b.v_upper[j];
            }
        }
    }

    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(0.0);
        upper.fill(0.0);
    }

    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x0);
    }

    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        self.evaluate(x, false)?;
        let m = self.ls_pattern.n_residuals;
        let mut r = vec![0.0; m];
        let mut w = vec![0.0; m];
        self.residuals(x, &mut r, &mut w);
        Ok(0.5 * r.iter().zip(&w).map(|(r, w)| w * r * r).sum::<f64>())
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        self.evaluate(x, true)?;
        let m = self.ls_pattern.n_residuals;
        let mut r = vec![0.0; m];
        let mut w = vec![0.0; m];
        self.residuals(x, &mut r, &mut w);
        let mut jv = vec![0.0; self.ls_pattern.jacobian.len()];
        self.residual_jacobian(&mut jv);
        grad.fill(0.0);
        let jp = &self.ls_pattern.jacobian;
        for e in 0..jp.len() {
            let row = jp.rows[e];
            grad[jp.cols[e]] += w[row] * r[row] * jv[e];
        }
        Ok(())
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.evaluate(x, false)?;
        let l = self.layout.clone();
        let dt = self.problem.dt;
        let this = &*self;
        g.par_chunks_mut(l.stage_rows).enumerate().for_each(|(k, gk)| {
            let now = this.input(x, k);
            let next = this.input(x, k + 1);
            let (a, _, _) = now.controls.unwrap_or((&[], &[], &[]));
            gk[..l.nv].copy_from_slice(this.knots[k].dyn_res.as_slice());
            for i in 0..l.nv {
                gk[l.nv + i] = next.v[i] - now.v[i] - dt * a[i];
                gk[2 * l.nv + i] = next.q[i] - now.q[i] - dt * next.v[i];
            }
            if l.nc > 0 {
                gk[3 * l.nv..].copy_from_slice(this.knots[k + 1].data.loop_residual.as_slice());
            }
        });
        Ok(())
    }

    fn jacobian_pattern(&self) -> SparsityPattern {
        self.jac_pattern.clone()
    }

    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        self.evaluate(x, true)?;
        let mut chunks: Vec<&mut [f64]> = Vec::with_capacity(self.layout.n);
        let mut rest = values;
        for k in 0..self.layout.n {
            let len = self.jac_offsets[k + 1] - self.jac_offsets[k];
            let (head, tail) = rest.split_at_mut(len);
            chunks.push(head);
            rest = tail;
        }
        let this = &*self;
        chunks.into_par_iter().enumerate().for_each(|(k, out)| this.stage_jacobian(k, out));
        Ok(())
    }

    fn hessian_pattern(&self) -> Option<(HessianKind, SparsityPattern)> {
        if let Some(e) = &self.exact {
            let kind = if e.project { HessianKind::GaussNewton } else { HessianKind::Lagrangian };
            return Some((kind, e.pattern.clone()));
        }
        // Positive semidefinite by construction (projected), so no inertia correction is needed.
        self.hessian.as_ref().map(|h| (HessianKind::GaussNewton, h.pattern.clone()))
    }

    fn hessian_values(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        self.evaluate(x, true)?;
        if self.exact.is_some() {
            return self.exact_hessian_values(x, obj_factor, lambda, values);
        }
        let Some(plan) = self.hessian.as_ref() else {
            return Err(EvalError::NotImplemented("hessian_values"));
        };
        let (curv, gn) = values.split_at_mut(plan.gn_offset);
        let mut datas = std::mem::take(&mut self.hessian_data);
        let (problem, layout) = (&self.problem, &self.layout);
        let offsets = &plan.curvature_offsets;
        let result = per_knot(problem, layout.n, &mut datas, curv, offsets, |data, k, out| {
            knot_curvature_values(problem, plan, layout, data, x, lambda, k, out)
        });
        self.hessian_data = datas;
        result?;
        self.gauss_newton_values(x, obj_factor, gn);
        Ok(())
    }

    /// Forces and torques get their typical magnitude, the rest 1: `u_a` its bound
    /// `max(|lower|, |upper|)` (if finite, else the largest `|u_a|` of the initial guess), every
    /// loop force `λ` the largest of those (at least 1 each).
    fn variable_scales(&self, scales: &mut [f64]) -> bool {
        let l = &self.layout;
        let b = &self.problem.bounds;
        scales.fill(1.0);
        let su: Vec<f64> = (0..l.na)
            .map(|a| {
                let m = b.u_lower[a].abs().max(b.u_upper[a].abs());
                let m = if m.is_finite() {
                    m
                } else {
                    (0..l.n).fold(0.0f64, |acc, k| acc.max(self.x0[l.u(k) + a].abs()))
                };
                m.max(1.0)
            })
            .collect();
        let sl = su.iter().fold(1.0f64, |a, &v| a.max(v));
        for k in 0..l.n {
            scales[l.u(k)..l.u(k) + l.na].copy_from_slice(&su);
            scales[l.lambda(k)..l.lambda(k) + l.nc].fill(sl);
        }
        true
    }

    fn least_squares_pattern(&self) -> Option<LeastSquaresPattern> {
        Some(self.ls_pattern.clone())
    }

    fn least_squares_values(
        &mut self,
        x: &[f64],
        weights: &mut [f64],
        jacobian: &mut [f64],
    ) -> Result<(), EvalError> {
        self.evaluate(x, true)?;
        let mut r = vec![0.0; self.ls_pattern.n_residuals];
        self.residuals(x, &mut r, weights);
        self.residual_jacobian(jacobian);
        Ok(())
    }
}
