//! The receding-horizon controller [`Mpc`].

use super::observer::DisturbanceObserver;
use super::reference::Reference;
use super::rti::{RtiQp, RtiStats, RtiTiming};
use super::settings::MpcSettings;
use crate::algorithms::{project_onto_loops, ProjectionSettings};
use crate::model::Data;
use crate::ocp::guess::{from_trajectory, static_efforts};
use crate::ocp::{
    EulerTranscription, Layout, LiftProblem, Relinearization, TrackingReference, Trajectory,
};
use crate::qp::{reset_riccati_counters, riccati_counters, QpStatus, RiccatiCounters};
use crate::sim::{Plant, PlantSettings};
use crate::Error;
use nalgebra::DVector;
use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Instant;

/// The controller's prediction over its horizon after a tick (knots at `t`, `t + h`, ...).
#[derive(Clone, Debug, PartialEq)]
pub struct Prediction {
    /// Knot times (s), N + 1.
    pub t: Vec<f64>,
    /// Positions per knot (nv).
    pub q: Vec<DVector<f64>>,
    /// Velocities per knot (nv).
    pub v: Vec<DVector<f64>>,
    /// Actuator efforts per interval (n_A).
    pub u: Vec<DVector<f64>>,
}

/// What one tick did.
#[derive(Clone, Debug, PartialEq)]
pub struct TickStats {
    /// Wall time of the tick (s): projection, observer, shift, evaluation, QP.
    pub solve_time: f64,
    /// Processor time of the tick's thread (s; Linux' per-thread run time, 0 where it cannot
    /// be read): `solve_time` less the time the thread waited for a core (other jobs on a
    /// loaded machine).
    pub cpu_time: f64,
    /// The real-time iterations' share of `solve_time` by part (summed over the tick's
    /// iterations); the rest is the projection, the observer, the shift and the references.
    pub timing: RtiTiming,
    /// Interior-point iterations (all real-time iterations of the tick).
    pub qp_iterations: u32,
    /// Real-time iterations (1 except on the first tick).
    pub iterations: usize,
    /// Status of the (last) QP.
    pub qp_status: QpStatus,
    /// Largest NLP constraint violation at the (last) linearization point.
    pub violation: f64,
    /// Largest loop residual of the measured state before its projection (m).
    pub measured_loop_residual: f64,
    /// Largest entry of the disturbance estimate (N m or N).
    pub disturbance: f64,
    /// How far the iterate's first efforts lay outside the actuator limits before the command
    /// was clamped to them, relative to the limit (0 when inside; round-off of the QP
    /// otherwise).
    pub limit_excess: f64,
    /// Whether a real-time iteration's step was rejected (non-finite, a failed QP, or first
    /// efforts more than 1e-6 (relative) outside the actuator limits): the iterate stayed at the
    /// shifted previous solution.
    pub rejected: bool,
}

/// Relative excess of the first efforts over the actuator limits above which a step is
/// rejected (an interior-point iterate lies inside the limits; more is a failed QP).
const REJECT_EXCESS: f64 = 1e-6;

/// The output of one tick.
#[derive(Clone, Debug, PartialEq)]
pub struct MpcStep {
    /// The actuator commands to send now ([`crate::model::Model::active_joints`] order); with
    /// [`MpcSettings::delay`] d they act d ticks later.
    pub command: DVector<f64>,
    /// The predicted trajectory.
    pub prediction: Prediction,
    /// Statistics.
    pub stats: TickStats,
}

/// A receding-horizon controller on the full closed-loop model: each [`Mpc::tick`] takes the
/// measured state, projects it onto the loop manifold, shifts the previous solution by one tick,
/// runs one real-time iteration ([`RtiQp`](super::RtiQp)) against the plan's references, and returns the
/// first interval's actuator efforts. See [`crate::mpc`] for the problem it solves.
pub struct Mpc {
    settings: MpcSettings,
    model: crate::model::Model,
    nlp: EulerTranscription,
    rti: RtiQp,
    layout: Layout,
    reference: Reference,
    observer: DisturbanceObserver,
    x: Vec<f64>,
    step: Vec<f64>,
    data: Data,
    tick: usize,
    /// Projected state of the last tick and the efforts applied during it (for the observer).
    last: Option<(DVector<f64>, DVector<f64>, DVector<f64>)>,
    u_lower: DVector<f64>,
    u_upper: DVector<f64>,
    /// Commands sent but not yet acting ([`MpcSettings::delay`] of them, oldest first).
    in_flight: VecDeque<DVector<f64>>,
    /// The controller's model as a simulator, to predict through the commands in flight (with
    /// a delay only).
    predictor: Option<Plant>,
    /// The pool the real-time iterations run in ([`MpcSettings::threads`]).
    pool: Arc<rayon::ThreadPool>,
    /// Whether the next tick relinearizes every knot (after a rejected step).
    relinearize_all: bool,
}

impl Mpc {
    /// A controller for `problem` (the controller's model, limits and cost structure) tracking
    /// `plan` (a solution of `problem`), with `settings` (horizon, rate, budget, weights).
    pub fn new(
        problem: &LiftProblem,
        plan: &Trajectory,
        settings: MpcSettings,
    ) -> Result<Self, Error> {
        settings.validate()?;
        let reference = Reference::new(problem, plan)?;
        let mut horizon = problem.clone();
        horizon.intervals = settings.horizon;
        horizon.dt = settings.tick();
        for f in &mut horizon.frames {
            f.running = settings.frame;
            f.terminal = settings.frame_terminal;
        }
        horizon.posture_weights = (settings.posture, settings.posture_terminal);
        horizon.velocity_weights = (settings.velocity, settings.velocity_terminal);
        horizon.control_weight = settings.control;
        let layout = Layout::new(&horizon.model, horizon.intervals);
        let x = from_trajectory(&horizon, &layout, plan)?;
        let (u_lower, u_upper) = (horizon.bounds.u_lower.clone(), horizon.bounds.u_upper.clone());
        let mut nlp = EulerTranscription::new(horizon, Some(x.clone()))?;
        let rti = RtiQp::new(&mut nlp, &settings)?;
        let model = &problem.model;
        let (in_flight, predictor) = if settings.delay > 0 {
            let (hold, _) = static_efforts(problem)?;
            let plant = Plant::new(
                model.clone(),
                &problem.q0,
                &problem.v0,
                &hold,
                PlantSettings::default(),
            )?;
            (std::iter::repeat_n(hold, settings.delay).collect(), Some(plant))
        } else {
            (VecDeque::new(), None)
        };
        let pool =
            rayon::ThreadPoolBuilder::new().num_threads(settings.threads).build().map_err(|e| {
                crate::model::ModelError::InvalidOption {
                    reason: format!("[mpc] threads = {}: no thread pool ({e})", settings.threads),
                }
            })?;
        Ok(Self {
            pool: Arc::new(pool),
            in_flight,
            predictor,
            model: model.clone(),
            observer: DisturbanceObserver::new(model, settings.observer_gain),
            data: model.create_data(),
            step: vec![0.0; x.len()],
            x,
            nlp,
            rti,
            layout,
            reference,
            settings,
            tick: 0,
            last: None,
            relinearize_all: false,
            u_lower,
            u_upper,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &MpcSettings {
        &self.settings
    }

    /// The reference being tracked.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The current disturbance estimate (nv).
    pub fn disturbance(&self) -> &DVector<f64> {
        self.observer.estimate()
    }

    /// The Riccati counters ([`crate::qp::riccati_counters`]) of the controller's pool, summed
    /// over its threads: the ticks run there, and the counters are per thread.
    pub fn riccati_counters(&self) -> RiccatiCounters {
        self.pool
            .broadcast(|_| riccati_counters())
            .iter()
            .fold(RiccatiCounters::default(), |a, c| a.merge(c))
    }

    /// Sets the Riccati counters of every thread of the controller's pool to zero.
    pub fn reset_riccati_counters(&self) {
        self.pool.broadcast(|_| reset_riccati_counters());
    }

    /// One control tick at time `tick · h` from the measured state `(q, v)` (nv each), run in
    /// the controller's thread pool ([`MpcSettings::threads`]).
    pub fn tick(&mut self, q: &DVector<f64>, v: &DVector<f64>) -> Result<MpcStep, Error> {
        let start = Instant::now();
        let pool = Arc::clone(&self.pool);
        let (step, cpu_time) = pool.install(|| {
            let cpu = thread_cpu_time();
            let step = self.tick_in_pool(q, v);
            (step, cpu.zip(thread_cpu_time()).map_or(0.0, |(a, b)| b - a))
        });
        let mut step = step?;
        step.stats.solve_time = start.elapsed().as_secs_f64();
        step.stats.cpu_time = cpu_time;
        Ok(step)
    }

    /// [`Mpc::tick`] within the pool.
    fn tick_in_pool(&mut self, q: &DVector<f64>, v: &DVector<f64>) -> Result<MpcStep, Error> {
        let start = Instant::now();
        let model = &self.model;
        let h = self.settings.tick();
        let (mut q, mut v) = (q.clone(), v.clone());
        let projection = project_onto_loops(
            model,
            &mut self.data,
            q.as_mut_slice(),
            v.as_mut_slice(),
            &ProjectionSettings::default(),
        )?;
        if let Some((q_last, v_last, u_last)) = &self.last {
            self.observer.update(model, (q_last, v_last), &v, h, u_last)?;
            self.shift();
        }
        let t = self.tick as f64 * h;
        // The state when this tick's command will act, and its time.
        let delay = self.in_flight.len();
        let t_plan = t + delay as f64 * h;
        let (q_plan, v_plan) = match &mut self.predictor {
            Some(p) if delay > 0 => {
                p.set_state(&q, &v, t)?;
                for u in &self.in_flight {
                    p.advance(u, h)?;
                }
                (p.q().clone(), p.v().clone())
            }
            _ => (q.clone(), v.clone()),
        };
        let n = self.layout.n;
        let tracking = TrackingReference {
            knots: (0..=n).map(|k| self.reference.knot(t_plan + k as f64 * h)).collect(),
        };
        self.nlp.set_tracking(Some(tracking))?;
        self.nlp.set_start(&q_plan, &v_plan)?;
        let offset = (self.settings.observer_gain > 0.0).then(|| self.observer.estimate().clone());
        self.nlp.set_effort_offset(offset)?;
        let iterations = if self.tick == 0 { self.settings.initial_iterations.max(1) } else { 1 };
        let mut total_qp = 0;
        let mut last: Option<RtiStats> = None;
        let mut rejected = false;
        let mut timing = RtiTiming::default();
        let n_knots = self.layout.n;
        for i in 0..iterations {
            // After a shift: the first knot, the last ones and `relinearize` more in turn;
            // every knot on the first tick's iterations and after a rejected step.
            let plan = if i == 0 && self.tick > 0 && !self.relinearize_all {
                Relinearization::shifted(n_knots, self.tick, self.settings.relinearize)
            } else {
                Relinearization::all(n_knots)
            };
            let s = self.rti.solve(&mut self.nlp, &self.x, &mut self.step, &plan)?;
            total_qp += s.qp_iterations;
            timing = timing.add(&s.timing);
            if self.step_is_acceptable(s.status) {
                for (x, d) in self.x.iter_mut().zip(&self.step) {
                    *x += d;
                }
            } else {
                rejected = true;
            }
            last = Some(s);
        }
        self.relinearize_all = rejected;
        let stats = last.unwrap_or(RtiStats {
            status: QpStatus::NumericalError,
            qp_iterations: 0,
            step: 0.0,
            violation: f64::NAN,
            timing: RtiTiming::default(),
        });
        let l = &self.layout;
        let mut command = DVector::from_column_slice(&self.x[l.u(0)..l.u(0) + l.na]);
        let mut limit_excess = 0.0f64;
        for a in 0..l.na {
            let (lo, hi) = (self.u_lower[a], self.u_upper[a]);
            let excess = (lo - command[a]).max(command[a] - hi).max(0.0);
            limit_excess = limit_excess.max(excess / lo.abs().max(hi.abs()).max(1.0));
            command[a] = command[a].clamp(lo, hi);
        }
        let prediction = self.prediction(t_plan, &q_plan, &v_plan);
        // The efforts acting during this tick: the oldest command in flight, or this one.
        let applied = if delay > 0 {
            self.in_flight.push_back(command.clone());
            self.in_flight.pop_front().unwrap_or_else(|| command.clone())
        } else {
            command.clone()
        };
        self.last = Some((q, v, applied));
        self.tick += 1;
        Ok(MpcStep {
            command,
            prediction,
            stats: TickStats {
                solve_time: start.elapsed().as_secs_f64(),
                cpu_time: 0.0,
                timing,
                qp_iterations: total_qp,
                iterations,
                qp_status: stats.status,
                violation: stats.violation,
                measured_loop_residual: projection.residual_before,
                disturbance: self.observer.estimate().amax(),
                limit_excess,
                rejected,
            },
        })
    }

    /// Whether the step in `self.step` may be taken: finite, from a QP that did not fail, and
    /// with the first efforts within the actuator limits (to [`REJECT_EXCESS`]).
    fn step_is_acceptable(&self, status: QpStatus) -> bool {
        if status == QpStatus::NumericalError || !self.step.iter().all(|d| d.is_finite()) {
            return false;
        }
        let l = &self.layout;
        (0..l.na).all(|a| {
            let u = self.x[l.u(0) + a] + self.step[l.u(0) + a];
            let (lo, hi) = (self.u_lower[a], self.u_upper[a]);
            let excess = (lo - u).max(u - hi).max(0.0);
            excess <= REJECT_EXCESS * lo.abs().max(hi.abs()).max(1.0)
        })
    }

    /// Moves every stage one tick earlier; the last stage is repeated.
    fn shift(&mut self) {
        let sv = self.layout.stage_vars;
        let n = self.layout.n;
        // Stages 1..N−1 move to 0..N−2; stage N−1 keeps its value (repeated).
        self.x.copy_within(sv..n * sv, 0);
        // The kept derivatives and elimination move with it.
        self.nlp.shift_knots();
        self.rti.shift();
    }

    /// The current iterate as a prediction from `(q, v)` at time `t` (with a delay: the
    /// predicted state when this tick's command acts).
    fn prediction(&self, t: f64, q: &DVector<f64>, v: &DVector<f64>) -> Prediction {
        let l = &self.layout;
        let h = self.settings.tick();
        let mut p = Prediction {
            t: (0..=l.n).map(|k| t + k as f64 * h).collect(),
            q: vec![q.clone()],
            v: vec![v.clone()],
            u: Vec::with_capacity(l.n),
        };
        for k in 0..l.n {
            p.u.push(DVector::from_column_slice(&self.x[l.u(k)..l.u(k) + l.na]));
            p.q.push(DVector::from_column_slice(&self.x[l.q(k + 1)..l.q(k + 1) + l.nv]));
            p.v.push(DVector::from_column_slice(&self.x[l.v(k + 1)..l.v(k + 1) + l.nv]));
        }
        p
    }
}

/// The calling thread's processor time so far (s): `clock_gettime(CLOCK_THREAD_CPUTIME_ID)`,
/// which brings the scheduler's count up to date first (the first field of
/// `/proc/thread-self/schedstat`, read before, lags by up to one scheduler tick, 4 ms here, so
/// the tick times read from it came in multiples of 4 ms); `None` where it fails.
#[cfg(unix)]
fn thread_cpu_time() -> Option<f64> {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable `timespec`; the call writes nothing else.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
}

/// No per-thread processor time off Unix.
#[cfg(not(unix))]
fn thread_cpu_time() -> Option<f64> {
    None
}
