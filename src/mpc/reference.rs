//! The offline plan as a time-indexed reference, held at its final state after its duration.

use crate::algorithms::{forward_kinematics, frame_placement};
use crate::ocp::guess::static_efforts;
use crate::ocp::{KnotReference, LiftProblem, Trajectory};
use crate::Error;
use nalgebra::{DVector, Vector3};

/// The plan a receding-horizon controller tracks: positions, velocities, efforts and tracked
/// frame positions at the plan's knots (joint and actuator order of the controller's model).
/// [`Reference::knot`] and the accessors interpolate positions and velocities linearly between knots and holds
/// each interval's effort (as the plan applies it); past the plan's duration it holds the final
/// configuration at rest with the efforts that hold it statically.
#[derive(Clone, Debug)]
pub struct Reference {
    dt: f64,
    q: Vec<DVector<f64>>,
    v: Vec<DVector<f64>>,
    u: Vec<DVector<f64>>,
    frames: Vec<Vec<Vector3<f64>>>,
    hold_u: DVector<f64>,
    independent: Vec<usize>,
}

impl Reference {
    /// The reference of `plan`, a solution of `problem` (the controller's model).
    pub fn new(problem: &LiftProblem, plan: &Trajectory) -> Result<Self, Error> {
        let model = &problem.model;
        if plan.joint_names != model.joint_names() {
            return Err(crate::model::ModelError::InvalidOption {
                reason: format!(
                    "the plan of problem `{}` has other joints than the controller's model",
                    plan.problem
                ),
            }
            .into());
        }
        let row = |r: &Vec<f64>, n: usize, what: &'static str| {
            if r.len() != n {
                return Err(Error::Dimension { what, expected: n, got: r.len() });
            }
            Ok(DVector::from_column_slice(r))
        };
        let (n, na) = (model.nv(), model.active_joints().len());
        let q: Vec<DVector<f64>> =
            plan.q.iter().map(|r| row(r, n, "plan q")).collect::<Result<_, _>>()?;
        let v: Vec<DVector<f64>> =
            plan.v.iter().map(|r| row(r, n, "plan v")).collect::<Result<_, _>>()?;
        let u: Vec<DVector<f64>> =
            plan.u.iter().map(|r| row(r, na, "plan u")).collect::<Result<_, _>>()?;
        if q.len() < 2 || v.len() != q.len() || u.len() + 1 != q.len() {
            return Err(Error::Dimension { what: "plan knots", expected: q.len(), got: u.len() });
        }
        let mut data = model.create_data();
        let mut frames = Vec::with_capacity(q.len());
        for qk in &q {
            forward_kinematics(model, &mut data, qk.as_slice())?;
            frames.push(
                problem
                    .frames
                    .iter()
                    .map(|f| frame_placement(model, &data, f.frame).translation)
                    .collect(),
            );
        }
        let mut at_end = problem.clone();
        at_end.q0 = q[q.len() - 1].clone();
        at_end.v0 = DVector::zeros(n);
        let (hold_u, _) = static_efforts(&at_end)?;
        Ok(Self {
            dt: plan.dt,
            q,
            v,
            u,
            frames,
            hold_u,
            independent: model.independent_joints().to_vec(),
        })
    }

    /// The plan's duration (s).
    pub fn duration(&self) -> f64 {
        self.dt * (self.q.len() - 1) as f64
    }

    /// Knot interval and weight `(i, w)` of time `t`: between knots i and i + 1 at fraction w;
    /// `None` past the end.
    fn locate(&self, t: f64) -> Option<(usize, f64)> {
        let s = (t / self.dt).max(0.0);
        let last = self.q.len() - 1;
        if s >= last as f64 {
            return None;
        }
        let i = (s.floor() as usize).min(last - 1);
        Some((i, s - i as f64))
    }

    /// Positions (nv) at time `t`.
    pub fn q(&self, t: f64) -> DVector<f64> {
        match self.locate(t) {
            Some((i, w)) => &self.q[i] * (1.0 - w) + &self.q[i + 1] * w,
            None => self.q[self.q.len() - 1].clone(),
        }
    }

    /// Velocities (nv) at time `t` (zero past the end).
    pub fn v(&self, t: f64) -> DVector<f64> {
        match self.locate(t) {
            Some((i, w)) => &self.v[i] * (1.0 - w) + &self.v[i + 1] * w,
            None => DVector::zeros(self.v[0].len()),
        }
    }

    /// Actuator efforts at time `t`: the plan's interval effort, the holding efforts past the end.
    pub fn u(&self, t: f64) -> DVector<f64> {
        match self.locate(t) {
            Some((i, _)) => self.u[i].clone(),
            None => self.hold_u.clone(),
        }
    }

    /// Tracked frame positions at time `t`.
    pub fn frames(&self, t: f64) -> Vec<Vector3<f64>> {
        match self.locate(t) {
            Some((i, w)) => self.frames[i]
                .iter()
                .zip(&self.frames[i + 1])
                .map(|(a, b)| a * (1.0 - w) + b * w)
                .collect(),
            None => self.frames[self.frames.len() - 1].clone(),
        }
    }

    /// The cost references of one knot at time `t`.
    pub fn knot(&self, t: f64) -> KnotReference {
        let (q, v) = (self.q(t), self.v(t));
        KnotReference {
            frames: self.frames(t),
            posture: self.independent.iter().map(|&j| q[j]).collect(),
            velocity: self.independent.iter().map(|&j| v[j]).collect(),
            control: self.u(t).iter().copied().collect(),
        }
    }
}
