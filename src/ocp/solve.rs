//! One call from a resolved problem to a trajectory: transcribe, solve, evaluate.
//!
//! The entry point here is [`solve_problem`].

use super::auto::{
    direct_handover, handover, HandoverStart, SolverRun, StallSettings, StallWatch, StopKind,
};
use super::guess;
use super::infeasibility::verdict_for;
use super::problem::LiftProblem;
use super::solution::{Summary, Trajectory};
use super::status::{IpmTimingSplit, SolveStatus, SolverDetail, SolverStats};
use super::transcription::EulerTranscription;
use crate::ipm::{Ipm, IpmResult, IpmSettings, WarmDuals};
use crate::sqp::{Solver, SqpResult, SqpSettings};
use crate::Error;

/// Options of [`solve_problem`].
pub struct SolveOptions {
    /// SQP settings; default: the problem's ([`LiftProblem::settings`]).
    pub settings: Option<SqpSettings>,
    /// Start from this trajectory (matched by joint name, resampled in time) instead of the
    /// default guess.
    pub warm_start: Option<Trajectory>,
    /// Print the SQP iteration log to stderr.
    pub log: bool,
    /// Solve the QP subproblems with the structure-exploiting backend (exact elimination to
    /// minimal stage coordinates + Riccati interior point, [`super::OcpQpSolver`]) instead of the
    /// settings' general sparse backend (`SqpSettings::backend`: Clarabel or OSQP, on the
    /// unreduced QP). Default true.
    pub structured_qp: bool,
    /// Curvature of the QP subproblems. Default [`OcpHessian::GaussNewton`].
    pub hessian: OcpHessian,
    /// Refuse problems whose estimated memory ([`super::SizeEstimate`]) exceeds this (bytes;
    /// `f64::INFINITY`: no bound). Default [`super::size::DEFAULT_MAX_MEMORY`] (4 GB).
    pub max_memory: f64,
    /// A tracked frame that ends farther than this from its target gets a "target not reached"
    /// warning in the summary (m). Default [`super::DEFAULT_TARGET_TOLERANCE`] (5 mm).
    pub target_tolerance: f64,
    /// Which NLP solver. Default [`NlpSolver::Auto`].
    pub solver: NlpSolver,
    /// When [`NlpSolver::Auto`] leaves the SQP for the interior point ([`super::auto`]).
    /// Default [`StallSettings::default`].
    pub stall: StallSettings,
    /// Interior-point settings (solver `ipm`); default [`IpmSettings::default`].
    pub ipm_settings: Option<IpmSettings>,
    /// Wall-time limit in seconds for either solver (overrides the settings' `max_time`);
    /// the status is then [`SolveStatus::TimeLimit`] (either solver)
    /// with the best iterate.
    pub max_time: Option<f64>,
    /// From the default guess, when the start cannot be held still within the effort limits,
    /// solve at lighter payloads first and warm-start from that plan ([`super::continuation`]).
    /// Default true.
    pub payload_continuation: bool,
    /// Multipliers to start the interior-point solver from, with `warm_start` (usually the
    /// `lambda` and `z` of an earlier interior-point solve of the same problem with other
    /// data, e.g. another payload mass); ignored by the SQP. Default `None`: least-squares
    /// constraint multipliers and [`IpmSettings::bound_mult_init`].
    pub warm_duals: Option<WarmDuals>,
}

/// The NLP solver of [`solve_problem`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NlpSolver {
    /// SQP with Gauss-Newton Hessian and structured QPs ([`crate::sqp`]).
    Sqp,
    /// Interior point with the exact Hessian and the structured KKT backend ([`crate::ipm`],
    /// [`super::kkt`]).
    Ipm,
    /// The SQP, and the interior point from the SQP's best iterate when the SQP stalls or fails
    /// ([`super::auto`]). The default: the SQP is faster wherever it converges, the interior
    /// point converges where the limits bind on most of the horizon (README, "Where the
    /// Gauss-Newton SQP is weak").
    #[default]
    Auto,
}

impl NlpSolver {
    /// `sqp`, `ipm` or `auto`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sqp => "sqp",
            Self::Ipm => "ipm",
            Self::Auto => "auto",
        }
    }
}

/// The QP Hessian of the lift OCP.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OcpHessian {
    /// Gauss-Newton Hessian of the cost residuals (positive semidefinite, no constraint
    /// curvature). The default: fastest on every problem measured.
    #[default]
    GaussNewton,
    /// Gauss-Newton plus the projected curvature of the loop-closure terms
    /// ([`super::hessian`]); slower on the problems measured (58 instead of 7 SQP iterations on
    /// `hybrid_arm_lift`), kept for experiments. Same as Gauss-Newton on models without loops.
    LoopCurvature,
}

impl Default for SolveOptions {
    fn default() -> Self {
        Self {
            settings: None,
            warm_start: None,
            log: false,
            structured_qp: true,
            hessian: OcpHessian::GaussNewton,
            max_memory: super::size::DEFAULT_MAX_MEMORY,
            target_tolerance: super::DEFAULT_TARGET_TOLERANCE,
            solver: NlpSolver::default(),
            stall: StallSettings::default(),
            ipm_settings: None,
            max_time: None,
            payload_continuation: true,
            warm_duals: None,
        }
    }
}

/// A solved lift problem.
pub struct OcpResult {
    /// The trajectory (also when the solve did not converge: the best iterate).
    pub trajectory: Trajectory,
    /// Checks and statistics.
    pub summary: Summary,
    /// The SQP result (status, multipliers, iteration statistics), if the SQP solved it.
    pub sqp: Option<SqpResult>,
    /// The interior-point result, if the IPM solved it.
    pub ipm: Option<IpmResult>,
}

impl OcpResult {
    /// Did the solver converge (solved or acceptable)?
    pub fn success(&self) -> bool {
        self.summary.status.is_success()
    }
}

/// The SQP settings of a problem (a problem file's `[solver]` table over the defaults): a copy
/// of [`LiftProblem::settings`].
pub fn problem_settings(problem: &LiftProblem) -> Result<SqpSettings, Error> {
    Ok(problem.settings().clone())
}

/// Transcribes and solves `problem`. A solve that does not converge is not an error: the result
/// carries the best iterate and the status says how the solve ended.
pub fn solve_problem(problem: LiftProblem, options: SolveOptions) -> Result<OcpResult, Error> {
    super::checks::check_start(&problem)?;
    if options.warm_start.is_none()
        && options.payload_continuation
        && super::continuation::needed(&problem)?
    {
        if options.solver == NlpSolver::Auto && options.stall.direct_first {
            return solve_direct_first(problem, options);
        }
        if let Some(plan) = super::continuation::plan(&problem)? {
            return solve_with_continuation(problem, options, plan);
        }
    }
    solve_direct(problem, options, None)
}

/// The payload continuation of a direct attempt ([`solve_direct_first`]), planned when the
/// attempt first needs to know whether there is one (planning builds the problem twice more:
/// 0.44 s on RH5 tree-lower, which converges directly).
struct LazyPlan<'p> {
    problem: &'p LiftProblem,
    /// `None`: not planned yet.
    plan: Option<Option<super::continuation::ContinuationPlan>>,
}

impl<'p> LazyPlan<'p> {
    fn new(problem: &'p LiftProblem) -> Self {
        Self { problem, plan: None }
    }

    /// Is there a continuation to fall back on ([`super::continuation::plan`])?
    fn exists(&mut self) -> Result<bool, Error> {
        if self.plan.is_none() {
            self.plan = Some(super::continuation::plan(self.problem)?);
        }
        Ok(matches!(self.plan, Some(Some(_))))
    }

    /// The continuation, planned now if it was not yet.
    fn take(mut self) -> Result<Option<super::continuation::ContinuationPlan>, Error> {
        self.exists()?;
        Ok(self.plan.flatten())
    }
}

/// [`solve_problem`] with a payload continuation needed ([`super::continuation::needed`]) and
/// [`StallSettings::direct_first`]: the real payloads from the default guess under the stall
/// watch (a linearly converging SQP, or one that stalls after progress, still goes to the
/// interior point: [`direct_handover`]); if that does not
/// succeed, [`solve_with_continuation`] with the time left. The continuation is planned only
/// when the attempt needs it ([`LazyPlan`]); without one (`plan` is `None`) the attempt is the
/// plain [`solve_direct`] and its result is returned. The summary counts the iterations
/// and the wall time of every stage; the direct attempt's runs come first in `solver.runs`
/// and are also in `solver.continuation.direct_runs`.
fn solve_direct_first(problem: LiftProblem, options: SolveOptions) -> Result<OcpResult, Error> {
    let start = std::time::Instant::now();
    let mut lazy = LazyPlan::new(&problem);
    // The start's multipliers matter only if there is no continuation (as in `solve_direct`).
    let attempt_options =
        SolveOptions { warm_duals: options.warm_duals.clone(), ..options.clone_settings() };
    let direct = solve_direct(problem.clone(), attempt_options, Some(&mut lazy))?;
    if direct.success() || direct.summary.status == SolveStatus::TimeLimit {
        return Ok(direct);
    }
    let Some(plan) = lazy.take()? else {
        return Ok(direct);
    };
    let spent = start.elapsed().as_secs_f64();
    if options.log {
        eprintln!(
            "payload continuation: the direct solve ended {} after {} iterations ({spent:.2} s)",
            direct.summary.status, direct.summary.iterations
        );
    }
    let options =
        SolveOptions { max_time: options.max_time.map(|t| (t - spent).max(1e-9)), ..options };
    let mut result = solve_with_continuation(problem, options, plan)?;
    let s = &mut result.summary;
    s.iterations += direct.summary.iterations;
    s.wall_time_s = start.elapsed().as_secs_f64();
    let direct_longest = direct.summary.solver.longest_linear_solve_s;
    s.solver.longest_linear_solve_s = s.solver.longest_linear_solve_s.max(direct_longest);
    let direct_runs = direct.summary.solver.runs;
    s.solver.runs = direct_runs.iter().cloned().chain(s.solver.runs.drain(..)).collect();
    if let Some(c) = &mut s.solver.continuation {
        c.direct_runs = direct_runs;
    }
    Ok(result)
}

impl SolveOptions {
    /// These options without the start (warm start and multipliers): the settings of another
    /// solve of the same problem.
    fn clone_settings(&self) -> Self {
        Self {
            settings: self.settings.clone(),
            warm_start: None,
            log: self.log,
            structured_qp: self.structured_qp,
            hessian: self.hessian,
            max_memory: self.max_memory,
            target_tolerance: self.target_tolerance,
            solver: self.solver,
            stall: self.stall.clone(),
            ipm_settings: self.ipm_settings.clone(),
            max_time: self.max_time,
            payload_continuation: false,
            warm_duals: None,
        }
    }
}

/// [`solve_problem`] in two stages: `plan.light` from the default guess, then `problem` from
/// its plan. If the light stage fails, the problem is solved from the default guess. The
/// summary counts the iterations and the wall time of both stages and records the first in
/// `solver.continuation`.
fn solve_with_continuation(
    problem: LiftProblem,
    options: SolveOptions,
    plan: super::continuation::ContinuationPlan,
) -> Result<OcpResult, Error> {
    let start = std::time::Instant::now();
    let note = plan.describe(&problem);
    if options.log {
        eprintln!("{note}");
    }
    let light = solve_direct(plan.light, options.clone_settings(), None)?;
    let spent = start.elapsed().as_secs_f64();
    // The settings need a positive limit: an exhausted one stops the second stage at once.
    // A light stage stopped by the limit leaves none, and neither does a rest shorter than
    // twice one of its iterations (the second stage's first iteration, whose QP starts far
    // from the optimum, cannot be interrupted and is at least as long): the real problem is
    // then only evaluated at the light plan.
    let iteration = light_iteration_time(&light, spent);
    let remaining = match options.max_time {
        Some(_) if light.summary.status == SolveStatus::TimeLimit => Some(1e-9),
        Some(t) if t - spent < 2.0 * iteration => Some(1e-9),
        t => t.map(|t| (t - spent).max(1e-9)),
    };
    let warm = light.success().then(|| light.trajectory.clone());
    if options.log {
        eprintln!(
            "payload continuation: the light stage ended {} after {} iterations ({:.2} s); {}",
            light.summary.status,
            light.summary.iterations,
            spent,
            if warm.is_some() {
                "warm-starting the real payloads"
            } else {
                "solving the real payloads from the default guess"
            }
        );
    }
    let mut result = solve_direct(
        problem,
        SolveOptions {
            warm_start: warm,
            max_time: remaining,
            payload_continuation: false,
            ..options
        },
        None,
    )?;
    let s = &mut result.summary;
    s.iterations += light.summary.iterations;
    s.wall_time_s = start.elapsed().as_secs_f64();
    let light_longest = light.summary.solver.longest_linear_solve_s;
    s.solver.longest_linear_solve_s = s.solver.longest_linear_solve_s.max(light_longest);
    s.solver.continuation = Some(super::continuation::ContinuationRecord {
        note,
        scale: plan.scale,
        actuator: plan.actuator,
        hold_ratio: plan.ratio,
        light_status: light.summary.status,
        light_iterations: light.summary.iterations,
        light_wall_time_s: spent,
        light_longest_linear_solve_s: light_longest,
        light_runs: light.summary.solver.runs.clone(),
        direct_runs: Vec::new(),
    });
    Ok(result)
}

/// The light stage's longest iteration, estimated (s): its mean iteration time or its longest
/// linear solve, whichever is longer.
fn light_iteration_time(light: &OcpResult, spent: f64) -> f64 {
    let mean = spent / light.summary.iterations.max(1) as f64;
    mean.max(light.summary.solver.longest_linear_solve_s)
}

/// [`solve_problem`] from the options' start, without continuation; `attempt`: the direct
/// attempt of [`solve_direct_first`], with its continuation (see [`solve_auto`]).
fn solve_direct(
    problem: LiftProblem,
    options: SolveOptions,
    attempt: Option<&mut LazyPlan<'_>>,
) -> Result<OcpResult, Error> {
    let size = super::SizeEstimate::of(&problem, options.structured_qp)?;
    if size.is_large() && options.log {
        eprintln!("{size}");
    }
    size.check(options.max_memory).map_err(Box::new)?;
    let layout = super::Layout::new(&problem.model, problem.intervals);
    let x0 = match &options.warm_start {
        Some(t) => Some(guess::from_trajectory(&problem, &layout, t)?),
        None => None,
    };
    let nlp = EulerTranscription::new(problem, x0)?;
    match options.solver {
        NlpSolver::Sqp => solve_sqp(nlp, &options, None).map(|(r, _)| r),
        NlpSolver::Ipm => solve_ipm(nlp, &options, None),
        NlpSolver::Auto => solve_auto(nlp, &options, attempt),
    }
}

/// The automatic path of [`solve_problem`] ([`super::auto`]): the SQP under a
/// [`StallWatch`]; if it stalls or fails ([`handover`]), the interior point from
/// [`StallSettings::start`] with the time left. The result is the interior point's unless only the SQP converged;
/// its iterations, wall time and longest linear solve cover both runs (`solver.runs`). With
/// `attempt` (the direct attempt before a payload continuation) only a linearly converging SQP
/// ([`super::auto::LinearRate`]) or one that stalled after progress is handed over
/// ([`direct_handover`]); a diverging or failed one is returned as it is. An attempt without a
/// continuation to fall back on (planned here, when the SQP would hand over) is handed over as
/// without `attempt`.
fn solve_auto(
    nlp: EulerTranscription,
    options: &SolveOptions,
    attempt: Option<&mut LazyPlan<'_>>,
) -> Result<OcpResult, Error> {
    let start = std::time::Instant::now();
    let ipm_nlp = nlp.clone();
    let (sqp, stop) = solve_sqp(nlp, options, Some(options.stall.clone()))?;
    if !handover(sqp.summary.status, options.stall.after_iteration_limit) {
        return Ok(sqp);
    }
    // A linearly converging attempt goes over from `stall.start` with or without a
    // continuation to fall back on (unless that start takes the caller's multipliers, which
    // the attempt does not): then the continuation is not planned.
    let same_start = stop == Some(StopKind::Linear)
        && (options.warm_duals.is_none() || options.stall.start != HandoverStart::Guess);
    let attempt = match attempt {
        Some(_) if same_start => true,
        Some(plan) => plan.exists()?,
        None => false,
    };
    let handover_start = if attempt {
        let best = sqp.sqp.as_ref().map_or(0, |r| r.best_iteration);
        match direct_handover(&options.stall, stop, best) {
            Some(s) => s,
            None => return Ok(sqp),
        }
    } else {
        options.stall.start
    };
    let spent = start.elapsed().as_secs_f64();
    let why = match sqp.summary.solver.runs.first().and_then(|r| r.handed_over.clone()) {
        Some(w) => w,
        None => format!("the SQP ended {}", sqp.summary.status),
    };
    if options.log {
        eprintln!(
            "solver auto: {why} after {} iterations ({spent:.2} s); the interior point takes \
             over ({})",
            sqp.summary.iterations,
            handover_start.describe()
        );
    }
    let mut ipm_settings = options.ipm_settings.clone().unwrap_or_default();
    let (x0, warm_duals) = match handover_start {
        // The direct attempt before a continuation starts without multipliers.
        HandoverStart::Guess => (None, options.warm_duals.clone().filter(|_| !attempt)),
        HandoverStart::BestIterate => (sqp.sqp.as_ref().map(|r| r.x.clone()), None),
        HandoverStart::BestIterateWarm { mu_init, bound_push } => {
            ipm_settings.mu_init = mu_init;
            ipm_settings.bound_push = bound_push;
            ipm_settings.bound_frac = bound_push;
            let r = sqp.sqp.as_ref();
            (
                r.map(|r| r.x.clone()),
                r.map(|r| WarmDuals { lambda: r.lambda.clone(), z: r.z.clone() }),
            )
        }
    };
    let ipm_options = SolveOptions {
        max_time: options.max_time.map(|t| (t - spent).max(1e-9)),
        settings: options.settings.clone(),
        warm_start: None,
        ipm_settings: Some(ipm_settings),
        warm_duals,
        stall: options.stall.clone(),
        ..*options
    };
    let ipm = solve_ipm(ipm_nlp, &ipm_options, x0.as_deref())?;
    let mut runs = sqp.summary.solver.runs.clone();
    if let Some(r) = runs.first_mut() {
        r.handed_over = Some(why);
    }
    runs.extend(ipm.summary.solver.runs.iter().cloned());
    let longest =
        sqp.summary.solver.longest_linear_solve_s.max(ipm.summary.solver.longest_linear_solve_s);
    let iterations = sqp.summary.iterations + ipm.summary.iterations;
    let keep_sqp = sqp.success() && !ipm.success();
    let mut result = if keep_sqp { sqp } else { ipm };
    let s = &mut result.summary;
    s.iterations = iterations;
    s.wall_time_s = start.elapsed().as_secs_f64();
    s.solver.longest_linear_solve_s = longest;
    s.solver.runs = runs;
    Ok(result)
}

/// The SQP path of [`solve_problem`]; under a [`StallWatch`] with `stall`, if given (then also
/// what stopped the SQP, if the watch did).
fn solve_sqp(
    mut nlp: EulerTranscription,
    options: &SolveOptions,
    stall: Option<StallSettings>,
) -> Result<(OcpResult, Option<StopKind>), Error> {
    let mut settings = options.settings.clone().unwrap_or_else(|| nlp.problem().settings().clone());
    if options.log {
        settings.print_level = settings.print_level.max(1);
    }
    if let Some(t) = options.max_time {
        settings.max_time = t;
    }
    nlp.set_loop_curvature(options.hessian == OcpHessian::LoopCurvature);
    let start = std::time::Instant::now();
    let watch = stall.map(|s| StallWatch::new(s, &settings));
    let reason = watch.as_ref().map(StallWatch::reason_handle);
    let mut solver = Solver::new(&nlp, settings)?;
    if let Some(mut w) = watch {
        solver.set_progress_callback(Box::new(move |row| w.observe(row)));
    }
    if options.structured_qp {
        let layout = nlp.layout().clone();
        solver.set_qp_factory(
            "riccati",
            Box::new(move |qp| {
                Ok(Box::new(super::reduction::OcpQpSolver::new(&layout, qp)?)
                    as Box<dyn crate::qp::QpSolver>)
            }),
        );
    }
    let sqp = solver.solve(&mut nlp)?;
    let wall = start.elapsed().as_secs_f64();
    let problem = nlp.problem();
    let status = SolveStatus::from(sqp.status);
    let trajectory = Trajectory::from_solution(problem, &sqp.x, sqp.objective, status)?;
    let infeasibility = verdict_for(
        &mut nlp,
        status,
        &sqp.x,
        || {
            format!(
                "the SQP's elastic QP cannot reduce the linearized l1 constraint violation from \
                 the returned iterate (max violation {:.3e}): a first-order stationary point of \
                 the violation",
                sqp.constraint_violation
            )
        },
        options.log,
    )?;
    let problem = nlp.problem();
    let stop = reason.and_then(|r| r.lock().ok().and_then(|r| r.clone()));
    let stalled = stop.as_ref().map(|s| s.why.clone());
    let message = if let Some(why) = &stalled {
        Some(why.clone())
    } else {
        (sqp.status == crate::sqp::SqpStatus::QpFailed && options.structured_qp).then(|| {
            "a QP subproblem could not be solved; an infeasible one (inconsistent linearization) \
             would need the elastic QP, which has no structured form and is solved only with \
             --qp sparse (slow); the interior-point solver (--solver ipm) does not need it"
                .to_string()
        })
    };
    let run = SolverRun {
        solver: "sqp".into(),
        status,
        iterations: sqp.iterations,
        wall_time_s: wall,
        longest_linear_solve_s: sqp.timing.longest_qp_solve,
        handed_over: stalled,
    };
    let stats = SolverStats {
        inf_pr: sqp.inf_pr,
        inf_du: sqp.inf_du,
        variables: nlp.layout().num_variables(),
        constraints: nlp.layout().num_constraints(),
        longest_linear_solve_s: sqp.timing.longest_qp_solve,
        message: join_messages(message, infeasibility.as_ref()),
        continuation: None,
        infeasibility,
        runs: vec![run],
        detail: SolverDetail::Sqp {
            timing_s: sqp.timing,
            qp_solves: sqp.counts.qp_solves,
            qp_iterations: sqp.stats.iter().map(|s| s.qp_iterations as usize).sum(),
        },
    };
    let summary = Summary::new(problem, &trajectory, status, sqp.iterations, wall, stats)?
        .with_target_tolerance(options.target_tolerance);
    Ok((OcpResult { trajectory, summary, sqp: Some(sqp), ipm: None }, stop.map(|s| s.kind)))
}

/// The interior-point path of [`solve_problem`], from `x0` if given (else the transcription's
/// start).
fn solve_ipm(
    mut nlp: EulerTranscription,
    options: &SolveOptions,
    x0: Option<&[f64]>,
) -> Result<OcpResult, Error> {
    let mut settings = options.ipm_settings.clone().unwrap_or_default();
    if options.log {
        settings.print_level = settings.print_level.max(1);
    }
    if let Some(t) = options.max_time {
        settings.max_time = t;
    }
    nlp.set_loop_curvature(false);
    let start = std::time::Instant::now();
    let mut kkt = super::kkt::StructuredKkt::new(&nlp)
        .map_err(|e| crate::ipm::IpmError::Start(e.to_string()))?;
    let mut ipm = Ipm::new(settings)?;
    let r = match (&options.warm_duals, x0) {
        (None, None) => ipm.solve(&mut nlp, &mut kkt)?,
        (duals, x0) => {
            let x = match x0 {
                Some(x) => x.to_vec(),
                None => {
                    let mut x = vec![0.0; crate::nlp::Nlp::num_variables(&nlp)];
                    crate::nlp::Nlp::initial_point(&nlp, &mut x);
                    x
                }
            };
            ipm.solve_from_warm(&mut nlp, &mut kkt, &x, duals.as_ref())?
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let problem = nlp.problem();
    let status = SolveStatus::from(r.status);
    let trajectory = Trajectory::from_solution(problem, &r.x, r.objective, status)?;
    let certificate = || match &r.infeasibility {
        Some(c) => format!(
            "the interior point's restoration phase stopped at a checked first-order stationary \
             point of the l1 violation of the dynamics rows within the bounds, the other rows \
             met (stationarity {:.3e} <= {:.1e}: the projected gradient of the violation; \
             violation {:.3e} max unscaled, {:.3e} l1 scaled, on {} rows)",
            c.stationarity, c.stationarity_tol, c.violation_max, c.violation_l1, c.violated_rows
        ),
        None => format!(
            "the interior point ended locally infeasible (max unscaled residual {:.3e})",
            r.constraint_violation
        ),
    };
    let infeasibility = verdict_for(&mut nlp, status, &r.x, certificate, options.log)?;
    let problem = nlp.problem();
    let kt = kkt.timing();
    let per_iter = |t: f64| if r.iterations > 0 { t / r.iterations as f64 } else { 0.0 };
    let share = |t: f64| if r.timing.total > 0.0 { t / r.timing.total } else { 0.0 };
    let run = SolverRun {
        solver: "ipm".into(),
        status,
        iterations: r.iterations,
        wall_time_s: wall,
        longest_linear_solve_s: r.timing.longest_linear_solve,
        handed_over: None,
    };
    let stats = SolverStats {
        inf_pr: r.inf_pr,
        inf_du: r.inf_du,
        variables: nlp.layout().num_variables(),
        constraints: nlp.layout().num_constraints(),
        longest_linear_solve_s: r.timing.longest_linear_solve,
        message: match &infeasibility {
            // The verdict names the rows of the restoration's message.
            Some(v) if v.certificate.is_some() => Some(v.message.clone()),
            v => join_messages(Some(r.message.clone()), v.as_ref()),
        },
        continuation: None,
        infeasibility,
        runs: vec![run],
        detail: SolverDetail::Ipm {
            timing_s: IpmTimingSplit {
                solver: r.timing,
                exact_hessian: kt.hessian,
                elimination: kt.elimination,
                reduction: kt.reduction,
                riccati_factorization: kt.factorization,
                kkt_solve: kt.solve,
                exact_hessian_per_iteration: per_iter(kt.hessian),
                exact_hessian_share: share(kt.hessian),
            },
            factorizations: r.counts.factorizations,
            kkt_solves: r.counts.solves,
            restoration_iterations: r.counts.restoration_iterations,
        },
    };
    let summary = Summary::new(problem, &trajectory, status, r.iterations, wall, stats)?
        .with_target_tolerance(options.target_tolerance);
    Ok(OcpResult { trajectory, summary, sqp: None, ipm: Some(r) })
}

/// The solver's own message followed by the infeasibility verdict's.
fn join_messages(
    message: Option<String>,
    verdict: Option<&super::InfeasibilityVerdict>,
) -> Option<String> {
    match (message, verdict) {
        (Some(m), Some(v)) => Some(format!("{m}; {}", v.message)),
        (m, v) => m.or_else(|| v.map(|v| v.message.clone())),
    }
}
