//! Closed-loop and open-loop runs against a plant, tick by tick.

use super::controller::Mpc;
use super::reference::Reference;
use super::rti::RtiTiming;
use crate::algorithms::{forward_kinematics, frame_placement};
use crate::model::Model;
use crate::ocp::LiftProblem;
use crate::sim::{Plant, TickRecord};
use crate::Error;
use nalgebra::{DVector, Vector3};
use serde::Serialize;

/// One tick of a run: the plant's state at its start, what was commanded and applied, the
/// controller's statistics (closed loop only) and the tracking errors at the tick's start.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TickLog {
    /// Time at the tick's start (s).
    pub t: f64,
    /// Plant positions (nv).
    pub q: Vec<f64>,
    /// Plant velocities (nv).
    pub v: Vec<f64>,
    /// Command sent (n_A).
    pub command: Vec<f64>,
    /// Efforts the plant applied during the tick (the command of an earlier tick with a delay;
    /// before noise).
    pub applied: Vec<f64>,
    /// Controller wall time (s); 0 open loop.
    pub solve_time: f64,
    /// Controller processor time (s, [`super::TickStats::cpu_time`]); 0 open loop.
    pub cpu_time: f64,
    /// Its parts in the real-time iterations (zero open loop).
    pub timing: RtiTiming,
    /// Interior-point iterations of the tick (0 open loop).
    pub qp_iterations: u32,
    /// Real-time iterations of the tick (0 open loop).
    pub iterations: usize,
    /// QP status name ("-" open loop).
    pub qp_status: String,
    /// Distance of each tracked frame from the problem's target (m).
    pub target_error: Vec<f64>,
    /// Distance of each tracked frame from the plan's position at this time (m).
    pub reference_error: Vec<f64>,
    /// The plant's largest loop residual over the tick, after its projections (m).
    pub loop_residual: f64,
    /// The plant's largest loop drift before a projection over the tick (m).
    pub loop_drift: f64,
    /// Largest entry of the controller's disturbance estimate (0 open loop).
    pub disturbance: f64,
    /// Relative excess of the controller's efforts over the actuator limits before clamping
    /// (0 open loop).
    pub limit_excess: f64,
    /// Whether the controller rejected its step this tick ([`super::TickStats::rejected`]).
    pub rejected: bool,
}

/// A run: its ticks and the final state's errors.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Run {
    /// `"mpc"` or `"open_loop"`.
    pub kind: String,
    /// Tick length (s).
    pub tick: f64,
    /// Every tick.
    pub ticks: Vec<TickLog>,
    /// Distance of each tracked frame from its target at the end (m).
    pub final_target_error: Vec<f64>,
    /// Final plant positions.
    pub final_q: Vec<f64>,
    /// Final plant velocities.
    pub final_v: Vec<f64>,
}

/// Frame errors of the plant's state against the targets and the reference at time `t`.
struct Tracker<'a> {
    problem: &'a LiftProblem,
    reference: &'a Reference,
    data: crate::model::Data,
}

impl Tracker<'_> {
    fn positions(&mut self, model: &Model, q: &DVector<f64>) -> Result<Vec<Vector3<f64>>, Error> {
        forward_kinematics(model, &mut self.data, q.as_slice())?;
        Ok(self
            .problem
            .frames
            .iter()
            .map(|f| frame_placement(model, &self.data, f.frame).translation)
            .collect())
    }

    fn errors(&mut self, q: &DVector<f64>, t: f64) -> Result<(Vec<f64>, Vec<f64>), Error> {
        let model = &self.problem.model;
        let p = self.positions(model, q)?;
        let r = self.reference.frames(t);
        let target = self.problem.frames.iter().zip(&p).map(|(f, p)| (p - f.target).norm());
        let reference = p.iter().zip(&r).map(|(p, r)| (p - r).norm());
        Ok((target.collect(), reference.collect()))
    }
}

/// The plant's state at a tick's start: time, positions, velocities.
type TickStart = (f64, Vec<f64>, Vec<f64>);

fn start_of(plant: &Plant) -> TickStart {
    (plant.time(), plant.q().iter().copied().collect(), plant.v().iter().copied().collect())
}

fn log(
    (t, q, v): TickStart,
    command: &DVector<f64>,
    record: &TickRecord,
    errors: (Vec<f64>, Vec<f64>),
) -> TickLog {
    TickLog {
        t,
        q,
        v,
        command: command.iter().copied().collect(),
        applied: record.applied.iter().copied().collect(),
        solve_time: 0.0,
        cpu_time: 0.0,
        timing: RtiTiming::default(),
        qp_iterations: 0,
        iterations: 0,
        qp_status: "-".into(),
        target_error: errors.0,
        reference_error: errors.1,
        loop_residual: record.loop_residual,
        loop_drift: record.drift,
        disturbance: 0.0,
        limit_excess: 0.0,
        rejected: false,
    }
}

fn finish(
    kind: &str,
    tick: f64,
    ticks: Vec<TickLog>,
    plant: &Plant,
    tracker: &mut Tracker,
) -> Result<Run, Error> {
    let (final_target_error, _) = tracker.errors(plant.q(), plant.time())?;
    Ok(Run {
        kind: kind.into(),
        tick,
        ticks,
        final_target_error,
        final_q: plant.q().iter().copied().collect(),
        final_v: plant.v().iter().copied().collect(),
    })
}

/// Runs `mpc` against `plant` for `ticks` ticks: each tick measures the plant, asks the
/// controller for a command and advances the plant by one tick with it. `problem` is the
/// controller's problem (targets and frames for the errors).
pub fn run_closed_loop(
    mpc: &mut Mpc,
    plant: &mut Plant,
    problem: &LiftProblem,
    ticks: usize,
) -> Result<Run, Error> {
    let h = mpc.settings().tick();
    let reference = mpc.reference().clone();
    let mut tracker = Tracker { problem, reference: &reference, data: problem.model.create_data() };
    let mut out = Vec::with_capacity(ticks);
    for _ in 0..ticks {
        let start = start_of(plant);
        let errors = tracker.errors(plant.q(), start.0)?;
        let step = mpc.tick(plant.q(), plant.v())?;
        let record = plant.advance(&step.command, h)?;
        let mut entry = log(start, &step.command, &record, errors);
        entry.solve_time = step.stats.solve_time;
        entry.cpu_time = step.stats.cpu_time;
        entry.timing = step.stats.timing;
        entry.qp_iterations = step.stats.qp_iterations;
        entry.iterations = step.stats.iterations;
        entry.qp_status = format!("{:?}", step.stats.qp_status);
        entry.disturbance = step.stats.disturbance;
        entry.limit_excess = step.stats.limit_excess;
        entry.rejected = step.stats.rejected;
        out.push(entry);
    }
    finish("mpc", h, out, plant, &mut tracker)
}

/// Plays the plan open loop on `plant` for `ticks` ticks of length `h`: the command of each
/// tick is the plan's effort at its start time (past the plan: its holding efforts).
pub fn run_open_loop(
    reference: &Reference,
    plant: &mut Plant,
    problem: &LiftProblem,
    ticks: usize,
    h: f64,
) -> Result<Run, Error> {
    let mut tracker = Tracker { problem, reference, data: problem.model.create_data() };
    let mut out = Vec::with_capacity(ticks);
    for _ in 0..ticks {
        let start = start_of(plant);
        let errors = tracker.errors(plant.q(), start.0)?;
        let command = reference.u(start.0);
        let record = plant.advance(&command, h)?;
        out.push(log(start, &command, &record, errors));
    }
    finish("open_loop", h, out, plant, &mut tracker)
}

/// Order statistics of a sample (s for times).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Percentiles {
    /// Median.
    pub median: f64,
    /// 99th percentile (nearest rank).
    pub p99: f64,
    /// Largest value.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

impl Percentiles {
    /// Of `values` (empty: all zero).
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let rank = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Self {
            median: rank(0.5),
            p99: rank(0.99),
            max: v[v.len() - 1],
            mean: v.iter().sum::<f64>() / v.len() as f64,
        }
    }
}

/// The figures of a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    /// `"mpc"` or `"open_loop"`.
    pub kind: String,
    /// Ticks run.
    pub ticks: usize,
    /// Distance of each tracked frame from its target at the end (m), by frame name.
    pub final_target_error: Vec<(String, f64)>,
    /// Largest distance of a tracked frame from the plan over the run (m).
    pub max_reference_error: f64,
    /// Mean distance of the tracked frames from the plan over the run (m).
    pub mean_reference_error: f64,
    /// Controller time per tick (s), the first tick (its initial iterations) excluded.
    pub solve_time: Percentiles,
    /// Controller processor time per tick (s, [`TickLog::cpu_time`]), the first tick excluded.
    pub cpu_time: Percentiles,
    /// Controller time per tick (s), every tick (the first included).
    pub solve_time_all: Percentiles,
    /// The first tick's time (s).
    pub first_tick_time: f64,
    /// Interior-point iterations per tick, the first tick excluded.
    pub qp_iterations: Percentiles,
    /// How many ticks' QPs ended with each status.
    pub qp_status: std::collections::BTreeMap<String, usize>,
    /// The plant's largest loop residual (m).
    pub max_loop_residual: f64,
    /// The plant's largest loop drift of a step before its projection (m).
    pub max_loop_drift: f64,
    /// Largest relative excess of the controller's efforts over the limits before clamping.
    pub max_limit_excess: f64,
    /// Ticks whose real-time iteration step was rejected (the shifted previous solution kept).
    pub rejected_steps: usize,
    /// Per actuator: largest |applied effort| / limit (null without a limit), by name.
    pub effort_usage: Vec<(String, Option<f64>)>,
}

impl Run {
    /// The run's figures; `problem` names the frames and gives the limits.
    pub fn summary(&self, problem: &LiftProblem) -> RunSummary {
        let later: Vec<&TickLog> = self.ticks.iter().skip(1).collect();
        let times: Vec<f64> = later.iter().map(|t| t.solve_time).collect();
        let iters: Vec<f64> = later.iter().map(|t| f64::from(t.qp_iterations)).collect();
        let mut qp_status = std::collections::BTreeMap::new();
        for t in &self.ticks {
            *qp_status.entry(t.qp_status.clone()).or_insert(0) += 1;
        }
        let ref_errors: Vec<f64> =
            self.ticks.iter().flat_map(|t| t.reference_error.iter().copied()).collect();
        let model = &problem.model;
        let b = &problem.bounds;
        let effort_usage = model
            .active_joints()
            .iter()
            .enumerate()
            .map(|(a, &j)| {
                let limit = b.u_lower[a].abs().max(b.u_upper[a].abs());
                let used = self.ticks.iter().map(|t| t.applied[a].abs()).fold(0.0, f64::max);
                (model.joints()[j].name.clone(), limit.is_finite().then(|| used / limit))
            })
            .collect();
        let fold = |f: fn(&TickLog) -> f64| self.ticks.iter().map(f).fold(0.0, f64::max);
        RunSummary {
            kind: self.kind.clone(),
            ticks: self.ticks.len(),
            final_target_error: problem
                .frames
                .iter()
                .zip(&self.final_target_error)
                .map(|(f, &e)| (f.name.clone(), e))
                .collect(),
            max_reference_error: ref_errors.iter().copied().fold(0.0, f64::max),
            mean_reference_error: ref_errors.iter().sum::<f64>() / ref_errors.len().max(1) as f64,
            solve_time: Percentiles::of(&times),
            cpu_time: Percentiles::of(&later.iter().map(|t| t.cpu_time).collect::<Vec<_>>()),
            solve_time_all: Percentiles::of(
                &self.ticks.iter().map(|t| t.solve_time).collect::<Vec<_>>(),
            ),
            first_tick_time: self.ticks.first().map_or(0.0, |t| t.solve_time),
            qp_iterations: Percentiles::of(&iters),
            qp_status,
            max_loop_residual: fold(|t| t.loop_residual),
            max_loop_drift: fold(|t| t.loop_drift),
            max_limit_excess: fold(|t| t.limit_excess),
            rejected_steps: self.ticks.iter().filter(|t| t.rejected).count(),
            effort_usage,
        }
    }
}
