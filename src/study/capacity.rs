//! Payload capacity: the largest payload each model variant can lift on a task, and why it stops.
//!
//! The entry point here is [`capacity`] (or [`capacity_with_progress`], which reports every
//! solve as it ends); its options are [`super::capacity_options`], what it records
//! [`super::capacity_records`]. For each variant (the full closed-loop model, the tree abstraction with the
//! lower, middle and upper limit sets) it gives every payload of the problem the same mass and
//! searches the largest mass that is **liftable**:
//! - the solve ends `solved`;
//! - every tracked frame ends within [`CapacityOptions::target_tolerance`] of its target;
//! - the plan is executable: in actuator space (a tree plan mapped through the loop kinematics,
//!   as [`crate::ocp::compare::evaluate`] decides and `sqp-solve compare` prints), every
//!   actuator of the limits file stays within its force, speed and stroke limits, whether the
//!   problem imposes them or not. This holds for every variant by default
//!   ([`CapacityJudge::Executable`]): a full-model plan meets the limits its problem imposes by
//!   construction, but not one it leaves free (the RH5 lift, as the paper's task, leaves the
//!   serial motors' speeds free, `motor_speed = false`). With [`CapacityJudge::Imposed`]
//!   ([`CapacityOptions::judge`]) only tree plans are checked, and the full model's capacity is
//!   the reach of its problem's constraints (its actuator usage is recorded all the same).
//!
//! A solve that ends `locally_infeasible` is not liftable (the reason says so); any other status
//! (iteration or time limit, acceptable tolerances only, a failed line search) is **unknown**: the
//! search never counts it as either. The search itself is [`super::capacity_search`]: bracket
//! upward from the file's mass, then bisect, each solve warm-started from the nearest mass whose
//! solve ended `solved`; an unknown mass is retried once a start at most half as far is solved.
//!
//! Every solve is guarded by an iteration and a wall-time budget ([`CapacityOptions::max_iter`],
//! [`CapacityOptions::max_time`]), and the acceptable-tolerance stop of either solver is
//! disabled (`acceptable_iter` above `max_iter`): a capacity solve either reaches `solved` or is
//! unknown. The solver is [`CapacityOptions::solver`]: by default ([`CapacitySolver::Auto`]) the
//! SQP ([`NlpSolver::Auto`], at most [`CapacityOptions::sqp_watch_iter`] SQP iterations) until
//! one of its solves stalls or does not converge, then the
//! interior-point solver (that mass from the SQP's best iterate, [`crate::ocp::auto`], and the
//! variant's later solves from their warm starts). A warm start
//! carries the plan (states, accelerations, efforts, loop forces); the Gauss-Newton SQP's QP
//! Hessian does not use constraint multipliers, and its first QP returns new ones. An
//! interior-point solve also starts from the multipliers of the nearest solved mass (either
//! solver's), with a small barrier and bound push, if that mass is within the current reach
//! (from [`super::WarmIpm::max_step`], adapted to the iterations of each such solve:
//! [`super::WarmIpm::adapt`]); a mass farther from every solved one is approached by ladder
//! solves at that reach ([`Search::ladder`]; [`CapacityOptions::warm_ipm`], on by default).
//!
//! No mass above [`start_guard_top`] is searched: every solve's start guard
//! ([`crate::ocp::checks::check_start`]) refuses it, so it is the top of the variant's range.
//!
//! Variants run in parallel on one rayon pool with as many threads as cores (or
//! [`CapacityOptions::jobs`] if larger): [`CapacityOptions::jobs`] workers take one variant at a
//! time, and the solver's own parallel loops run on the same pool, so the cores are never
//! oversubscribed. Variants are handed out by a counter, not as rayon jobs, so a worker waiting
//! inside a solve never picks up a whole other search (which would inflate its solve's wall time).

use super::capacity_options::{
    CapacityJudge, CapacityOptions, CapacitySolver, CapacityVariant, WarmIpm,
};
use super::capacity_records::{
    CapacityPlan, CapacityReport, FirstAttempt, Reason, Saturation, SolveRecord, VariantCapacity,
    Verdict,
};
use super::capacity_search::{grid, Attempt, Bracket, Next, Phase, Search, SearchSettings};
use super::StudyError;
use crate::ipm::{IpmSettings, WarmDuals};
use crate::ocp::checks::MAX_STATIC_RATIO;
use crate::ocp::compare::{actuator_plan, evaluate, ComparisonRow, STROKE_TOLERANCE};
use crate::ocp::continuation::hold_scale;
use crate::ocp::{
    problem_settings, solve_problem, LiftProblem, LiftProblemBuilder, NlpSolver, OcpResult,
    SolveOptions, SolveStatus, StallSettings, Summary, Trajectory,
};
use crate::sqp::SqpSettings;
use crate::Error;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Checks a payload mass (kg) a study sets: finite and >= 0.
pub fn check_payload_mass(mass: f64) -> Result<(), StudyError> {
    if mass.is_finite() && mass >= 0.0 {
        Ok(())
    } else {
        Err(StudyError::InvalidOption {
            option: "payload mass",
            reason: format!("must be a finite mass >= 0 kg, got {mass}"),
        })
    }
}

/// `base` with every payload's mass set to `mass` (kg); an error if it has no payloads.
pub fn with_payload_mass(
    base: &LiftProblemBuilder,
    mass: f64,
) -> Result<LiftProblemBuilder, StudyError> {
    check_payload_mass(mass)?;
    if base.current_payloads().is_empty() {
        return Err(StudyError::NoPayloads { problem: base.name.clone() });
    }
    let mut payloads = base.current_payloads().to_vec();
    for p in &mut payloads {
        p.mass = mass;
    }
    Ok(base.clone().payloads(payloads))
}

/// The largest mass per payload (kg, on the search's grid for `tolerance`) whose start the
/// model of `base` can hold still within [`MAX_STATIC_RATIO`] times its effort limits: above it
/// every solve is refused up front by the start guard ([`crate::ocp::checks::check_start`]), so
/// no mass above it can be searched. `None` when no effort grows with the payload mass. (The
/// guard rejects bad input; it is not a statement about what the robot can lift.)
pub fn start_guard_top(base: &LiftProblemBuilder, tolerance: f64) -> Result<Option<f64>, Error> {
    let unit = with_payload_mass(base, 1.0)?.build()?;
    Ok(match hold_scale(&unit, MAX_STATIC_RATIO)? {
        // Scales of 1 kg: the mass itself, rounded down onto the grid.
        Some(s) if s.is_finite() => {
            let g = grid(tolerance);
            Some((s / g).floor() * g)
        }
        Some(_) => None,
        None => Some(0.0),
    })
}

/// The capacity of every variant of `options` on the problem of `base` (e.g. a problem file's,
/// from `LiftProblem::builder_from_file`); its variant is replaced by each study variant's.
pub fn capacity(
    base: &LiftProblemBuilder,
    options: &CapacityOptions,
) -> Result<CapacityReport, Error> {
    capacity_with_progress(base, options, &|_| {})
}

/// [`capacity`], calling `progress` after every solve (from the worker threads).
pub fn capacity_with_progress(
    base: &LiftProblemBuilder,
    options: &CapacityOptions,
    progress: &(dyn Fn(&SolveRecord) + Sync),
) -> Result<CapacityReport, Error> {
    options.validate()?;
    let start = Instant::now();
    let payloads = base.current_payloads();
    let file_mass = payloads.iter().map(|p| p.mass).fold(0.0, f64::max);
    // Fails on a problem without payloads; every variant's problem is built once before any
    // solve, so that bad input is reported at once.
    let base = with_payload_mass(base, file_mass)?;
    let studies = options
        .variants
        .iter()
        .map(|&v| VariantStudy::new(&base, v, options, file_mass))
        .collect::<Result<Vec<_>, Error>>()?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = if options.jobs == 0 { cores } else { options.jobs }.min(studies.len());
    let threads = cores.max(jobs);
    let variants = run_variants(&studies, jobs, threads, progress)?;
    Ok(CapacityReport {
        problem: base.name.clone(),
        payload_frames: payloads.iter().map(|p| p.frame.clone()).collect(),
        file_mass_kg: file_mass,
        mass_range: options.mass_range,
        tolerance_kg: options.tolerance,
        target_tolerance_m: options.target_tolerance,
        judge: options.judge,
        max_iter: options.max_iter,
        solver: options.solver,
        max_time_s: options.max_time,
        jobs,
        threads,
        total_solves: variants.iter().map(|v| v.solves.len()).sum(),
        variants,
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}

/// Runs the searches on a pool of `threads` threads, `jobs` of them taking one variant at a
/// time (see the module documentation); the first error stops the other searches.
fn run_variants(
    studies: &[VariantStudy],
    jobs: usize,
    threads: usize,
    progress: &(dyn Fn(&SolveRecord) + Sync),
) -> Result<Vec<VariantCapacity>, Error> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .stack_size(16 << 20)
        .build()
        .map_err(|e| StudyError::Threads { reason: e.to_string() })?;
    let next = AtomicUsize::new(0);
    let abort = AtomicBool::new(false);
    let results: Mutex<Vec<Option<Result<VariantCapacity, Error>>>> =
        Mutex::new((0..studies.len()).map(|_| None).collect());
    pool.broadcast(|ctx| {
        if ctx.index() >= jobs {
            return;
        }
        loop {
            let i = next.fetch_add(1, Ordering::SeqCst);
            let Some(study) = studies.get(i) else { break };
            let r = study.run(progress, &abort);
            if r.is_err() {
                abort.store(true, Ordering::SeqCst);
            }
            if let Ok(mut all) = results.lock() {
                if let Some(slot) = all.get_mut(i) {
                    *slot = Some(r);
                }
            }
        }
    });
    let results = results
        .into_inner()
        .map_err(|_| StudyError::Threads { reason: "a worker thread panicked".into() })?;
    let mut variants = Vec::with_capacity(results.len());
    let mut aborted = None;
    for r in results {
        match r {
            Some(Ok(v)) => variants.push(v),
            // The error that stopped the others comes first.
            Some(Err(Error::Study(StudyError::Aborted))) => aborted = Some(StudyError::Aborted),
            Some(Err(e)) => return Err(e),
            None => {
                return Err(StudyError::Threads { reason: "a variant was not run".into() }.into())
            }
        }
    }
    match aborted {
        Some(e) => Err(e.into()),
        None => Ok(variants),
    }
}

/// One variant's search: the problem (every payload at the start mass, the variant's model), the
/// solver settings and the search's parameters.
struct VariantStudy {
    base: LiftProblemBuilder,
    variant: CapacityVariant,
    settings: SqpSettings,
    ipm_settings: IpmSettings,
    warm_ipm: Option<WarmIpm>,
    solver: CapacitySolver,
    sqp_watch_iter: usize,
    search: SearchSettings,
    target_tolerance: f64,
    judge: CapacityJudge,
    /// The start guard's largest mass ([`start_guard_top`]) when it is below the range's top.
    guard_top: Option<f64>,
}

/// A solve that ended `solved`: its plan (and, from the interior-point solver, its multipliers)
/// can start a neighbour's solve.
struct Converged {
    mass: f64,
    trajectory: Trajectory,
    duals: Option<WarmDuals>,
}

/// What a variant's search has gathered: every record, the converged plans (warm starts), and
/// the plans at the bracket's current ends.
#[derive(Default)]
struct Gathered {
    records: Vec<SolveRecord>,
    converged: Vec<Converged>,
    plans: Vec<CapacityPlan>,
}

impl Gathered {
    /// Adds a solve (with the interior-point multipliers of its result, if any); keeps the
    /// plans at the ends of `bracket` only.
    fn add(&mut self, plan: CapacityPlan, bracket: &Bracket) {
        let mass = plan.record.mass_kg;
        if plan.summary.status == SolveStatus::Solved {
            let (trajectory, duals) = (plan.trajectory.clone(), plan.duals.clone());
            self.converged.push(Converged { mass, trajectory, duals });
        }
        self.records.push(plan.record.clone());
        self.plans.retain(|p| !same(p.record.mass_kg, mass));
        self.plans.push(plan);
        let keep = |m: f64| {
            bracket.liftable.is_some_and(|l| same(l, m))
                || bracket.upper.is_some_and(|u| same(u.0, m))
        };
        self.plans.retain(|p| keep(p.record.mass_kg));
    }

    /// Takes the plan at mass `m`, if kept.
    fn take_plan(&mut self, m: Option<f64>) -> Option<CapacityPlan> {
        let m = m?;
        let i = self.plans.iter().position(|p| same(p.record.mass_kg, m))?;
        Some(self.plans.swap_remove(i))
    }
}

impl VariantStudy {
    fn new(
        base: &LiftProblemBuilder,
        variant: CapacityVariant,
        options: &CapacityOptions,
        file_mass: f64,
    ) -> Result<Self, Error> {
        let (kind, set) = variant.kind();
        let base = base.clone().variant(kind, set);
        let range = options.mass_range;
        let guard_top = start_guard_top(&base, options.tolerance)?;
        let top = options.top().min(guard_top.unwrap_or(f64::INFINITY));
        if range.from >= top {
            return Err(StudyError::InvalidOption {
                option: "mass range",
                reason: format!(
                    "FROM ({} kg) is not below {top} kg, the largest mass whose start the \
                     `{}` model can hold within {MAX_STATIC_RATIO} times its effort limits \
                     (the start guard of every solve)",
                    range.from,
                    variant.name()
                ),
            }
            .into());
        }
        let start = file_mass.clamp(range.from, top);
        let problem = with_payload_mass(&base, start)?.build()?;
        let mut settings = match &options.settings {
            Some(s) => s.clone(),
            None => problem_settings(&problem)?,
        };
        settings.max_iter = options.max_iter;
        settings.max_time = options.max_time;
        settings.acceptable_iter = settings.acceptable_iter.max(options.max_iter + 1);
        settings.print_level = 0;
        settings.validate().map_err(crate::sqp::SqpError::from)?;
        let mut ipm_settings = options.ipm_settings.clone().unwrap_or_default();
        ipm_settings.max_iter = options.max_iter;
        ipm_settings.max_time = options.max_time;
        ipm_settings.acceptable_iter = ipm_settings.acceptable_iter.max(options.max_iter + 1);
        ipm_settings.print_level = 0;
        ipm_settings.validate().map_err(crate::ipm::IpmError::from)?;
        let step = options.step.unwrap_or((start / 3.0).max(4.0 * options.tolerance));
        Ok(Self {
            base,
            variant,
            settings,
            ipm_settings,
            warm_ipm: options.warm_ipm,
            solver: options.solver,
            sqp_watch_iter: options.sqp_watch_iter,
            search: SearchSettings {
                from: range.from,
                to: top,
                start,
                tolerance: options.tolerance,
                step,
                growth: options.step_growth,
                max_solves: options.max_solves,
            },
            target_tolerance: options.target_tolerance,
            judge: options.judge,
            guard_top: guard_top.filter(|&g| g < options.top()),
        })
    }

    fn run(
        &self,
        progress: &(dyn Fn(&SolveRecord) + Sync),
        abort: &AtomicBool,
    ) -> Result<VariantCapacity, Error> {
        let start = Instant::now();
        let mut search = Search::new(self.search.clone());
        let mut gathered = Gathered::default();
        let mut solver = self.solver.first();
        // The current reach of a multiplier-started solve (a fraction of the solved mass).
        let mut reach = self.warm_ipm.map_or(f64::INFINITY, |w| w.max_step);
        let resolution = loop {
            if abort.load(Ordering::SeqCst) {
                return Err(StudyError::Aborted.into());
            }
            let (mass, phase) = match search.next() {
                Next::Done(r) => break r,
                Next::Solve { mass, phase } => (mass, phase),
            };
            let (mass, phase) =
                self.ladder(&search, mass, phase, &gathered.converged, solver, reach);
            let warm = nearest_converged(mass, &gathered.converged);
            let number = gathered.records.len() + 1;
            let mut plan = self.solve_at(mass, phase, warm, number, &mut solver, reach)?;
            let solved = plan.summary.status == SolveStatus::Solved;
            if let (Some(w), true) = (self.warm_ipm, plan.record.warm_multipliers) {
                reach = w.adapt(reach, plan.record.iterations, solved);
            }
            let attempt = Attempt {
                start: warm.map(|w| w.mass),
                solved,
                margin: self.margin(&plan.record).filter(|_| solved),
            };
            search.record(mass, phase, plan.record.verdict.class(), attempt);
            let bracket = search.bracket();
            plan.record.bracket_liftable_kg = bracket.liftable;
            plan.record.bracket_upper_kg = bracket.upper.map(|u| u.0);
            progress(&plan.record);
            gathered.add(plan, &bracket);
        };
        let b = search.bracket();
        let plan = gathered.take_plan(b.liftable);
        let plan_above = gathered.take_plan(b.upper.map(|u| u.0));
        let limited_by = match plan_above.as_ref().map(|p| &p.record.verdict) {
            Some(Verdict::NotLiftable { reasons }) => reasons.clone(),
            _ => Vec::new(),
        };
        Ok(VariantCapacity {
            variant: self.variant,
            resolution,
            capacity_kg: b.liftable,
            upper_kg: b.upper.map(|u| u.0),
            upper_class: b.upper.map(|u| u.1),
            limited_by,
            unknown_inside_kg: search.unknown_inside(),
            start_guard_kg: self.guard_top,
            solves: gathered.records,
            wall_time_s: start.elapsed().as_secs_f64(),
            plan,
            plan_above,
        })
    }

    /// Solves the problem at `mass` from `warm` (the default guess when `None`) with `solver`
    /// and judges it. With [`CapacitySolver::Auto`] the solve is [`NlpSolver::Auto`] (the SQP,
    /// the interior point from its best iterate when it stalls or fails); once the interior
    /// point took over, `solver` becomes the interior point for the variant's later solves.
    fn solve_at(
        &self,
        mass: f64,
        phase: Phase,
        warm: Option<&Converged>,
        number: usize,
        solver: &mut NlpSolver,
        reach: f64,
    ) -> Result<CapacityPlan, Error> {
        let problem = with_payload_mass(&self.base, mass)?.build()?;
        let result = self.solve_with(&problem, mass, warm, *solver, reach)?;
        let runs = &result.summary.solver.runs;
        let first_attempt = match runs.as_slice() {
            [first, _, ..] => Some(FirstAttempt {
                solver: first.solver.clone(),
                status: first.status.to_string(),
                iterations: first.iterations,
                time_s: first.wall_time_s,
            }),
            _ => None,
        };
        // From a warm start, the SQP did not converge (handed over, or at the time limit); from
        // the default guess (whose first attempts may be a direct try and a continuation), the
        // interior point ended it: the interior point from now on.
        let sqp_failed = match warm {
            Some(_) => runs.first().is_some_and(|r| r.solver == "sqp" && !r.status.is_success()),
            None => runs.last().is_some_and(|r| r.solver == "ipm"),
        };
        if *solver == NlpSolver::Auto && sqp_failed {
            *solver = NlpSolver::Ipm;
        }
        let used = match runs.last().map(|r| r.solver.as_str()) {
            Some("ipm") => NlpSolver::Ipm,
            _ => NlpSolver::Sqp,
        };
        let row = evaluate(&problem, &result)?;
        let executability = self.judge.checks_executability(self.variant);
        let verdict = judge(&result.summary, &row, self.target_tolerance, executability);
        let free_limit_ratio = match self.variant {
            CapacityVariant::Full => free_limit_usage(&problem, &result.trajectory)?,
            _ => None,
        };
        let s = &result.summary;
        let saturated = s
            .actuators
            .iter()
            .filter(|a| !a.effort_active_knots.is_empty())
            .map(|a| Saturation { name: a.name.clone(), intervals: a.effort_active_knots.len() })
            .collect();
        let record = SolveRecord {
            variant: self.variant,
            solve: number,
            phase,
            mass_kg: mass,
            warm_start_from_kg: warm.map(|w| w.mass),
            solver: used.name().into(),
            warm_multipliers: warm.is_some_and(|w| self.warm_duals(w, mass, used, reach).is_some()),
            first_attempt: first_attempt.clone(),
            status: s.status,
            iterations: s.iterations - first_attempt.as_ref().map_or(0, |f| f.iterations),
            time_s: s.wall_time_s,
            objective: s.objective,
            tracking_error_m: s.tracking_error.clone(),
            max_tracking_error_m: row.target_error,
            max_violation: s.constraint_violation.values().copied().fold(0.0, f64::max),
            peak_force_ratio: row.max_force_ratio,
            peak_force_actuator: row.max_force_actuator.clone(),
            peak_force_interval: row.max_force_knot,
            peak_speed_ratio: row.max_speed_ratio,
            peak_speed_actuator: row.max_speed_actuator.clone(),
            stroke_violation_m: row.max_stroke_violation,
            free_limit_ratio,
            executable: row.executable,
            saturated,
            verdict,
            bracket_liftable_kg: None,
            bracket_upper_kg: None,
        };
        let duals = match (result.ipm, result.sqp) {
            (Some(r), _) => Some(WarmDuals { lambda: r.lambda, z: r.z }),
            (None, Some(r)) => Some(WarmDuals { lambda: r.lambda, z: r.z }),
            (None, None) => None,
        };
        Ok(CapacityPlan {
            problem,
            trajectory: result.trajectory,
            summary: result.summary,
            record,
            duals,
        })
    }
}

impl VariantStudy {
    /// The usage of the limit that decides a plan's liftability (the search's margin: at most 1
    /// when executable): a tree plan's peak actuator force or speed over the limit, mapped into
    /// actuator space; a full-model plan's peak usage of the limits its problem leaves free
    /// ([`SolveRecord::free_limit_ratio`]; the imposed ones stay at 1 at most by construction),
    /// if they count ([`CapacityJudge::checks_executability`]). `None` otherwise.
    fn margin(&self, record: &SolveRecord) -> Option<f64> {
        let m = match self.variant {
            CapacityVariant::Full if self.judge.checks_executability(self.variant) => {
                record.free_limit_ratio?
            }
            CapacityVariant::Full => return None,
            _ => record.peak_force_ratio.max(record.peak_speed_ratio),
        };
        m.is_finite().then_some(m)
    }

    /// The longest step (kg) an interior-point solve with multipliers takes from a solved
    /// `mass` at the current `reach` (a fraction of the mass; at least the tolerance); infinite
    /// without [`CapacityOptions::warm_ipm`].
    fn reach(&self, mass: f64, reach: f64) -> f64 {
        match self.warm_ipm {
            Some(_) => (reach * mass).max(self.search.tolerance),
            None => f64::INFINITY,
        }
    }

    /// The multipliers an interior-point solve (`solver`) at `mass` starting from `warm` starts
    /// with: `warm`'s, if [`CapacityOptions::warm_ipm`] is on and `mass` is within its reach.
    fn warm_duals<'w>(
        &self,
        warm: &'w Converged,
        mass: f64,
        solver: NlpSolver,
        reach: f64,
    ) -> Option<&'w WarmDuals> {
        let near = (mass - warm.mass).abs() <= self.reach(warm.mass, reach) + 1e-9;
        let on = solver == NlpSolver::Ipm && self.warm_ipm.is_some() && near;
        warm.duals.as_ref().filter(|_| on)
    }

    /// The mass to solve instead of `mass` (asked by the search in `phase`): once the variant
    /// solves with the interior point and [`CapacityOptions::warm_ipm`] is on, a mass beyond
    /// the reach of the nearest solved one is approached by a ladder solve
    /// ([`Search::ladder`]).
    fn ladder(
        &self,
        search: &Search,
        mass: f64,
        phase: Phase,
        converged: &[Converged],
        solver: NlpSolver,
        reach: f64,
    ) -> (f64, Phase) {
        match nearest_converged(mass, converged) {
            Some(near) if solver == NlpSolver::Ipm && self.warm_ipm.is_some() => {
                search.ladder(mass, phase, near.mass, self.reach(near.mass, reach))
            }
            _ => (mass, phase),
        }
    }

    /// One solve of `problem` (every payload at `mass`) from `warm` with `solver` and the
    /// study's budgets.
    fn solve_with(
        &self,
        problem: &LiftProblem,
        mass: f64,
        warm: Option<&Converged>,
        solver: NlpSolver,
        reach: f64,
    ) -> Result<OcpResult, Error> {
        let duals = warm.and_then(|w| self.warm_duals(w, mass, solver, reach)).cloned();
        let ipm_settings = match (&duals, &self.warm_ipm) {
            (Some(_), Some(w)) => IpmSettings {
                mu_init: w.mu_init,
                bound_push: w.bound_push,
                bound_frac: w.bound_push,
                max_iter: w.max_iter.min(self.ipm_settings.max_iter),
                ..self.ipm_settings.clone()
            },
            _ => self.ipm_settings.clone(),
        };
        let options = SolveOptions {
            settings: Some(self.settings.clone()),
            ipm_settings: Some(ipm_settings),
            solver,
            warm_start: warm.map(|w| w.trajectory.clone()),
            warm_duals: duals,
            // The iteration budget is per solver run: an SQP at it hands over.
            stall: StallSettings {
                after_iteration_limit: true,
                max_iter: self.sqp_watch_iter,
                ..StallSettings::default()
            },
            target_tolerance: self.target_tolerance,
            ..SolveOptions::default()
        };
        solve_problem(problem.clone(), options)
    }
}

/// The verdict on a solve (see the module documentation); `row` is its evaluation in actuator
/// space, whose limits count when `executability` ([`CapacityJudge::checks_executability`]).
pub fn judge(
    summary: &Summary,
    row: &ComparisonRow,
    target_tolerance: f64,
    executability: bool,
) -> Verdict {
    match summary.status {
        SolveStatus::Solved => {}
        SolveStatus::LocallyInfeasible => {
            return Verdict::NotLiftable { reasons: vec![Reason::LocallyInfeasible] };
        }
        other => return Verdict::Unknown { cause: other.to_string() },
    }
    let mut reasons: Vec<Reason> = summary
        .tracking_error
        .iter()
        .filter(|(_, &e)| e.is_nan() || e > target_tolerance)
        .map(|(f, &e)| Reason::TargetMissed { frame: f.clone(), error_m: e })
        .collect();
    // The limits one by one (`row.executable` in reasons), with `row.executable`'s tolerances.
    if executability {
        if row.max_force_ratio > 1.0 + 1e-6 {
            reasons.push(Reason::ForceLimit {
                actuator: row.max_force_actuator.clone(),
                ratio: row.max_force_ratio,
            });
        }
        if row.max_speed_ratio > 1.0 + 1e-6 {
            reasons.push(Reason::SpeedLimit {
                actuator: row.max_speed_actuator.clone(),
                ratio: row.max_speed_ratio,
            });
        }
        if row.max_stroke_violation > STROKE_TOLERANCE {
            reasons.push(Reason::Stroke { violation_m: row.max_stroke_violation });
        }
    }
    if reasons.is_empty() {
        Verdict::Liftable
    } else {
        Verdict::NotLiftable { reasons }
    }
}

/// The peak usage of the actuator limits that the full-model `problem` leaves free: max |u| /
/// force limit and max |v| / speed limit (the plan's knots and intervals) over the actuators of
/// the limits file whose bound in the problem is absent or looser than the limit (a serial
/// motor's speed with `motor_speed = false`, ...). `None` when the problem imposes every force
/// and speed limit, or for a tree problem. (Strokes are lengths, not ratios: they count in the
/// verdict, not here.)
pub fn free_limit_usage(
    problem: &LiftProblem,
    trajectory: &Trajectory,
) -> Result<Option<f64>, Error> {
    if problem.variant != crate::ocp::VariantKind::Full {
        return Ok(None);
    }
    let Some(limits) = problem.actuator_limits.as_ref() else { return Ok(None) };
    let plan = actuator_plan(problem, trajectory)?;
    let b = &problem.bounds;
    // A bound within 1e-9 relative of the limit imposes it.
    let looser = |lo: Option<&f64>, hi: Option<&f64>, limit: f64| {
        let slack = limit * (1.0 + 1e-9);
        !matches!((lo, hi), (Some(&lo), Some(&hi)) if lo >= -slack && hi <= slack)
    };
    // Peak |x_a| / limit over the rows (knots or intervals).
    let peak = |rows: &[nalgebra::DVector<f64>], a: usize, limit: f64| {
        rows.iter().filter_map(|x| x.get(a)).fold(0.0, |m: f64, x| m.max(x.abs() / limit))
    };
    let mut usage: Option<f64> = None;
    for (a, &j) in problem.full_model().active_joints().iter().enumerate() {
        let Some(l) = limits.actuator(j) else { continue };
        let mut free = Vec::new();
        if looser(b.v_lower.get(j), b.v_upper.get(j), l.speed) {
            free.push(peak(&plan.speeds, a, l.speed));
        }
        if looser(b.u_lower.get(a), b.u_upper.get(a), l.effort) {
            free.push(peak(&plan.efforts, a, l.effort));
        }
        for r in free {
            usage = Some(usage.map_or(r, |u| u.max(r)));
        }
    }
    Ok(usage)
}

/// The starting point of a solve at `mass`: the plan of the nearest converged mass (the lower
/// one on a tie); `None`: the default guess.
fn nearest_converged(mass: f64, converged: &[Converged]) -> Option<&Converged> {
    converged.iter().min_by(|a, b| {
        let (da, db) = ((a.mass - mass).abs(), (b.mass - mass).abs());
        da.total_cmp(&db).then(a.mass.total_cmp(&b.mass))
    })
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs())
}
