//! The plant: a closed-loop model integrated under actuator commands.

use super::disturbance::{add_frame_force, GaussianNoise, Push};
use crate::algorithms::{
    constrained_forward_dynamics, forward_kinematics, project_onto_loops, Projection,
    ProjectionSettings,
};
use crate::model::{Data, Model, ModelError};
use crate::spatial::Force;
use crate::Error;
use nalgebra::DVector;
use std::collections::VecDeque;

/// The integration scheme of one plant step (on the acceleration-level loop dynamics; the state
/// is projected onto the loop manifold after each step).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// Classical fourth-order Runge-Kutta (4 dynamics evaluations per step).
    #[default]
    Rk4,
    /// Semi-implicit (symplectic) Euler: `v⁺ = v + dt q̈(q, v)`, `q⁺ = q + dt v⁺`.
    SemiImplicitEuler,
}

/// Settings of a [`Plant`].
#[derive(Clone, Debug, PartialEq)]
pub struct PlantSettings {
    /// Integration step (s). Default `1e-3` (1 kHz).
    pub dt: f64,
    /// Integration scheme. Default [`Integrator::Rk4`].
    pub integrator: Integrator,
    /// Projection onto the loop manifold after every step. Default: [`ProjectionSettings`]'s.
    pub projection: ProjectionSettings,
    /// Whole control ticks between a command and its effect: with 1, the command sent at tick
    /// i acts during tick i + 1, and the initial command during tick 0. Default `0`.
    pub actuator_delay: usize,
    /// Seed of the effort noise. Default `0`.
    pub noise_seed: u64,
    /// Largest loop drift of one step before its projection (m); a step that drifts more is
    /// split in halves. Default `1e-6`.
    pub max_drift: f64,
}

/// Most halvings of one integration step (a step of `dt / 2¹⁰` at the finest).
pub const MAX_HALVINGS: u32 = 10;

impl Default for PlantSettings {
    fn default() -> Self {
        Self {
            dt: 1e-3,
            integrator: Integrator::Rk4,
            projection: ProjectionSettings::default(),
            actuator_delay: 0,
            noise_seed: 0,
            max_drift: 1e-6,
        }
    }
}

impl PlantSettings {
    /// Checks the settings: `dt` finite and positive, projection tolerance positive.
    pub fn validate(&self) -> Result<(), ModelError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(ModelError::InvalidOption {
                reason: format!("plant dt = {} must be finite and positive", self.dt),
            });
        }
        if self.max_drift.is_nan() || self.max_drift <= 0.0 {
            return Err(ModelError::InvalidOption {
                reason: "plant max_drift must be positive".into(),
            });
        }
        if self.projection.tolerance.is_nan() || self.projection.tolerance <= 0.0 {
            return Err(ModelError::InvalidOption {
                reason: "plant projection tolerance must be positive".into(),
            });
        }
        Ok(())
    }
}

/// What happened during one [`Plant::advance`].
#[derive(Clone, Debug, PartialEq)]
pub struct TickRecord {
    /// The actuator efforts applied, before noise ([`Model::active_joints`] order).
    pub applied: DVector<f64>,
    /// Largest loop residual reached by an integration step before its projection (m).
    pub drift: f64,
    /// Largest loop residual after the projections (m): the plant's loop residual.
    pub loop_residual: f64,
    /// Integration steps taken (more than `duration / dt` when steps were halved).
    pub steps: usize,
}

/// A simulated closed-loop robot: state, time, pending commands and disturbances.
pub struct Plant {
    model: Model,
    data: Data,
    settings: PlantSettings,
    q: DVector<f64>,
    v: DVector<f64>,
    t: f64,
    /// Commands in flight (front: the one acting now).
    queue: VecDeque<DVector<f64>>,
    pushes: Vec<Push>,
    noise_std: Vec<f64>,
    noise: GaussianNoise,
    tau: DVector<f64>,
    f_ext: Vec<Force>,
    /// Stage states of RK4: (q, v) and (q̇, v̇) per stage.
    stage_q: DVector<f64>,
    stage_v: DVector<f64>,
    k_q: [DVector<f64>; 4],
    k_v: [DVector<f64>; 4],
}

impl Plant {
    /// A plant of `model` at `(q, v)` (nv each; projected onto the loop manifold), at time 0,
    /// holding `initial_command` (actuator efforts, [`Model::active_joints`] order) until the
    /// first command takes effect.
    pub fn new(
        model: Model,
        q: &DVector<f64>,
        v: &DVector<f64>,
        initial_command: &DVector<f64>,
        settings: PlantSettings,
    ) -> Result<Self, Error> {
        settings.validate()?;
        model.check_size("q", q.len())?;
        model.check_size("v", v.len())?;
        let na = model.active_joints().len();
        if initial_command.len() != na {
            return Err(Error::Dimension {
                what: "initial command (one per actuator)",
                expected: na,
                got: initial_command.len(),
            });
        }
        let n = model.nv();
        let mut data = model.create_data();
        let (mut q, mut v) = (q.clone(), v.clone());
        project_onto_loops(
            &model,
            &mut data,
            q.as_mut_slice(),
            v.as_mut_slice(),
            &settings.projection,
        )?;
        let queue = std::iter::repeat_n(initial_command.clone(), settings.actuator_delay).collect();
        let zeros = || DVector::zeros(n);
        Ok(Self {
            noise: GaussianNoise::new(settings.noise_seed),
            noise_std: vec![0.0; na],
            tau: zeros(),
            f_ext: vec![Force::zero(); n],
            stage_q: zeros(),
            stage_v: zeros(),
            k_q: [zeros(), zeros(), zeros(), zeros()],
            k_v: [zeros(), zeros(), zeros(), zeros()],
            model,
            data,
            settings,
            q,
            v,
            t: 0.0,
            queue,
            pushes: Vec::new(),
        })
    }

    /// Adds a force pulse. Errors name a frame index out of range or a bad time or force.
    pub fn add_push(&mut self, push: Push) -> Result<(), Error> {
        if push.frame >= self.model.frames().len() {
            return Err(ModelError::InvalidOption {
                reason: format!("push frame index {} out of range", push.frame),
            }
            .into());
        }
        let finite = push.force.iter().all(|x| x.is_finite())
            && push.start.is_finite()
            && push.duration.is_finite()
            && push.duration >= 0.0;
        if !finite {
            return Err(ModelError::InvalidOption {
                reason: format!(
                    "push on `{}`: force, start and duration must be finite (duration >= 0)",
                    self.model.frames()[push.frame].name
                ),
            }
            .into());
        }
        self.pushes.push(push);
        Ok(())
    }

    /// Gaussian noise added to each actuator's effort at every integration step: standard
    /// deviations (N or N m, [`Model::active_joints`] order; 0 = none).
    pub fn set_effort_noise(&mut self, std: &[f64]) -> Result<(), Error> {
        if std.len() != self.noise_std.len() {
            return Err(Error::Dimension {
                what: "effort noise (one per actuator)",
                expected: self.noise_std.len(),
                got: std.len(),
            });
        }
        if std.iter().any(|s| !(s.is_finite() && *s >= 0.0)) {
            return Err(ModelError::InvalidOption {
                reason: "effort noise deviations must be finite and >= 0".into(),
            }
            .into());
        }
        self.noise_std.copy_from_slice(std);
        Ok(())
    }

    /// Sends `command` (actuator efforts) and integrates for `duration` (s) in steps of at most
    /// [`PlantSettings::dt`]. With an actuator delay the command acting during this tick is an
    /// earlier one.
    pub fn advance(&mut self, command: &DVector<f64>, duration: f64) -> Result<TickRecord, Error> {
        let na = self.model.active_joints().len();
        if command.len() != na {
            return Err(Error::Dimension {
                what: "command (one per actuator)",
                expected: na,
                got: command.len(),
            });
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(ModelError::InvalidOption {
                reason: format!("tick duration {duration} must be finite and positive"),
            }
            .into());
        }
        if let Some(i) = command.iter().position(|x| !x.is_finite()) {
            return Err(ModelError::NonFinite {
                what: format!("command of actuator `{}`", self.actuator_name(i)),
            }
            .into());
        }
        self.queue.push_back(command.clone());
        let applied = self.queue.pop_front().unwrap_or_else(|| command.clone());
        let steps = (duration / self.settings.dt - 1e-9).ceil().max(1.0) as usize;
        let h = duration / steps as f64;
        let mut record =
            TickRecord { applied: applied.clone(), drift: 0.0, loop_residual: 0.0, steps: 0 };
        let t_end = self.t + duration;
        for s in 0..steps {
            self.set_efforts(&applied);
            self.adaptive_step(h, 0, &mut record)?;
            if s + 1 == steps {
                self.t = t_end;
            }
        }
        Ok(record)
    }

    /// One step of length `h` followed by its projection; a step whose drift exceeds
    /// [`PlantSettings::max_drift`] or whose projection fails is redone as two half steps (at
    /// most [`MAX_HALVINGS`] times), so fast motions stay on the manifold.
    fn adaptive_step(&mut self, h: f64, depth: u32, record: &mut TickRecord) -> Result<(), Error> {
        let (q0, v0, t0) = (self.q.clone(), self.v.clone(), self.t);
        let attempt = self.step(h).and_then(|()| self.project());
        let retry = match &attempt {
            Ok(p) => p.residual_before > self.settings.max_drift,
            Err(_) => true,
        };
        if retry && depth < MAX_HALVINGS {
            self.q.copy_from(&q0);
            self.v.copy_from(&v0);
            self.adaptive_step(0.5 * h, depth + 1, record)?;
            return self.adaptive_step(0.5 * h, depth + 1, record);
        }
        let p = attempt?;
        record.drift = record.drift.max(p.residual_before);
        record.loop_residual = record.loop_residual.max(p.residual_after);
        record.steps += 1;
        self.t = t0 + h;
        Ok(())
    }

    /// Joint efforts of this step: the actuators' (plus noise) on the active joints, 0 elsewhere.
    fn set_efforts(&mut self, applied: &DVector<f64>) {
        self.tau.fill(0.0);
        for (a, &j) in self.model.active_joints().iter().enumerate() {
            let noise =
                if self.noise_std[a] > 0.0 { self.noise_std[a] * self.noise.sample() } else { 0.0 };
            self.tau[j] = applied[a] + noise;
        }
    }

    /// One integration step of length `h` from `(q, v)` at time `t`.
    fn step(&mut self, h: f64) -> Result<(), Error> {
        let mut dynamics = Dynamics {
            model: &self.model,
            data: &mut self.data,
            pushes: &self.pushes,
            tau: &self.tau,
            f_ext: &mut self.f_ext,
        };
        match self.settings.integrator {
            Integrator::SemiImplicitEuler => {
                let ddq = dynamics.acceleration(&self.q, &self.v, self.t)?;
                self.v.axpy(h, ddq, 1.0);
                self.q.axpy(h, &self.v, 1.0);
            }
            Integrator::Rk4 => {
                let offsets = [0.0, 0.5 * h, 0.5 * h, h];
                for (s, &offset) in offsets.iter().enumerate() {
                    self.stage_q.copy_from(&self.q);
                    self.stage_v.copy_from(&self.v);
                    if s > 0 {
                        self.stage_q.axpy(offset, &self.k_q[s - 1], 1.0);
                        self.stage_v.axpy(offset, &self.k_v[s - 1], 1.0);
                    }
                    let ddq =
                        dynamics.acceleration(&self.stage_q, &self.stage_v, self.t + offset)?;
                    self.k_v[s].copy_from(ddq);
                    self.k_q[s].copy_from(&self.stage_v);
                }
                for (s, w) in [1.0, 2.0, 2.0, 1.0].into_iter().enumerate() {
                    self.q.axpy(h * w / 6.0, &self.k_q[s], 1.0);
                    self.v.axpy(h * w / 6.0, &self.k_v[s], 1.0);
                }
            }
        }
        Ok(())
    }

    fn actuator_name(&self, a: usize) -> &str {
        &self.model.joints()[self.model.active_joints()[a]].name
    }

    /// Time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Joint positions (nv), on the loop manifold.
    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }

    /// Joint velocities (nv), tangent to the loop manifold.
    pub fn v(&self) -> &DVector<f64> {
        &self.v
    }

    /// Moves the plant to `(q, v)` (nv each; projected onto the loop manifold) at time `t` (s),
    /// keeping its pending commands, pushes and noise (a controller's one-model predictor).
    pub fn set_state(&mut self, q: &DVector<f64>, v: &DVector<f64>, t: f64) -> Result<(), Error> {
        self.model.check_size("q", q.len())?;
        self.model.check_size("v", v.len())?;
        if !t.is_finite() {
            return Err(ModelError::NonFinite { what: "plant time".into() }.into());
        }
        self.q.copy_from(q);
        self.v.copy_from(v);
        self.project()?;
        self.t = t;
        Ok(())
    }

    /// Projects the state onto the loop manifold (positions, then velocities).
    fn project(&mut self) -> Result<Projection, Error> {
        project_onto_loops(
            &self.model,
            &mut self.data,
            self.q.as_mut_slice(),
            self.v.as_mut_slice(),
            &self.settings.projection,
        )
    }

    /// The plant's model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Total mechanical energy (J): kinetic `½ vᵀ M v` plus gravitational potential
    /// `−Σ m_i g·c_i`, at the current state.
    pub fn energy(&mut self) -> Result<f64, Error> {
        let m = crate::algorithms::crba(&self.model, &mut self.data, self.q.as_slice())?;
        let kinetic = 0.5 * self.v.dot(&(m * &self.v));
        let mut potential = 0.0;
        for (i, y) in self.model.inertias().iter().enumerate() {
            let c = self.data.o_mi[i].act_point(&y.lever);
            potential -= y.mass * self.model.gravity.dot(&c);
        }
        Ok(kinetic + potential)
    }
}

/// What one evaluation of the plant's dynamics needs (borrowed from the [`Plant`]).
struct Dynamics<'a> {
    model: &'a Model,
    data: &'a mut Data,
    pushes: &'a [Push],
    tau: &'a DVector<f64>,
    f_ext: &'a mut [Force],
}

impl Dynamics<'_> {
    /// Constrained accelerations at `(q, v)` and time `t` under the efforts `tau` and the pushes
    /// active at `t` (written to `data.ddq`, returned).
    fn acceleration(
        &mut self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        t: f64,
    ) -> Result<&DVector<f64>, Error> {
        for f in self.f_ext.iter_mut() {
            *f = Force::zero();
        }
        let any_push = self.pushes.iter().any(|p| p.active(t));
        if any_push {
            forward_kinematics(self.model, self.data, q.as_slice())?;
            for p in self.pushes.iter().filter(|p| p.active(t)) {
                add_frame_force(self.model, self.data, p.frame, &p.force, self.f_ext);
            }
        }
        let f_ext = if any_push { Some(&*self.f_ext) } else { None };
        constrained_forward_dynamics(
            self.model,
            self.data,
            q.as_slice(),
            v.as_slice(),
            self.tau.as_slice(),
            f_ext,
        )?;
        if let Some(i) = self.data.ddq.iter().position(|x| !x.is_finite()) {
            return Err(ModelError::NonFinite {
                what: format!(
                    "plant acceleration of joint `{}` at t = {t:.4} s",
                    self.model.joints()[i].name
                ),
            }
            .into());
        }
        Ok(&self.data.ddq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::fixtures::{assembled_state, hybrid_arm};
    use crate::algorithms::loop_residual;
    use crate::model::sample::SplitMix64;
    use nalgebra::Vector3;

    fn free_plant(integrator: Integrator, dt: f64) -> Plant {
        let model = hybrid_arm();
        let (q, v, _) = assembled_state(&model, &mut SplitMix64::new(9));
        let na = model.active_joints().len();
        let settings = PlantSettings { dt, integrator, ..PlantSettings::default() };
        Plant::new(model, &q, &(v * 0.5), &DVector::zeros(na), settings).unwrap()
    }

    /// Unactuated, the plant conserves its energy (gravity only; the loop forces do no work),
    /// and its loops stay closed; RK4's energy error shrinks by about 2⁴ when the step halves.
    #[test]
    fn unactuated_plant_conserves_energy_and_keeps_loops_closed() {
        let mut errors = Vec::new();
        for dt in [2e-3, 1e-3] {
            let mut p = free_plant(Integrator::Rk4, dt);
            let e0 = p.energy().unwrap();
            let na = p.model().active_joints().len();
            let mut worst = 0.0f64;
            for _ in 0..20 {
                let r = p.advance(&DVector::zeros(na), 0.01).unwrap();
                assert!(r.loop_residual <= 1e-12);
                worst = worst.max((p.energy().unwrap() - e0).abs());
            }
            let mut d = p.model().create_data();
            assert!(loop_residual(p.model(), &mut d, p.q().as_slice()).unwrap().amax() <= 1e-12);
            errors.push(worst);
        }
        assert!(errors[1] < 1e-4, "energy error {:e}", errors[1]);
        assert!(errors[0] / errors[1] > 8.0, "RK4 energy errors {errors:?}");
    }

    /// Holding the static efforts of an assembled pose keeps the plant at rest; a push then moves
    /// the pushed frame along the force, and with a one-tick delay the first tick still applies
    /// the initial command.
    #[test]
    fn static_efforts_hold_and_a_push_moves_the_frame() {
        let model = hybrid_arm();
        let (q, _, _) = assembled_state(&model, &mut SplitMix64::new(2));
        let v = DVector::zeros(model.nv());
        // Static efforts: g(q) = Sᵀ u + Jᵀ λ, least squares over (u, λ).
        let mut data = model.create_data();
        let g =
            crate::algorithms::rnea(&model, &mut data, q.as_slice(), v.as_slice(), v.as_slice())
                .unwrap()
                .clone();
        crate::algorithms::compute_loop_jacobian(&model, &mut data, q.as_slice()).unwrap();
        let (n, na, nc) = (model.nv(), model.active_joints().len(), model.n_loop_rows());
        let mut a = nalgebra::DMatrix::zeros(n, na + nc);
        for (k, &j) in model.active_joints().iter().enumerate() {
            a[(j, k)] = 1.0;
        }
        a.view_mut((0, na), (n, nc)).copy_from(&data.loop_jacobian.transpose());
        let x = a.clone().svd(true, true).solve(&g, 1e-12).unwrap();
        assert!((&a * &x - &g).amax() < 1e-9, "pose not holdable by the actuators");
        let u = x.rows(0, na).into_owned();
        let settings = PlantSettings { actuator_delay: 1, ..PlantSettings::default() };
        let mut p = Plant::new(model.clone(), &q, &v, &u, settings).unwrap();
        let r = p.advance(&DVector::zeros(na), 0.01).unwrap();
        assert_eq!(r.applied, u);
        assert!(p.v().amax() < 1e-9, "moved at rest: {:e}", p.v().amax());
        let frame = model.frame_index("hand").unwrap();
        forward_kinematics(&model, &mut data, p.q().as_slice()).unwrap();
        let before = crate::algorithms::frame_placement(&model, &data, frame).translation;
        p.add_push(Push {
            frame,
            force: Vector3::new(0.0, 30.0, 0.0),
            start: 0.01,
            duration: 0.05,
        })
        .unwrap();
        for _ in 0..5 {
            p.advance(&u, 0.01).unwrap();
        }
        forward_kinematics(&model, &mut data, p.q().as_slice()).unwrap();
        let moved = crate::algorithms::frame_placement(&model, &data, frame).translation - before;
        assert!(moved.y > 1e-4, "moved {moved:?}");
    }
}
