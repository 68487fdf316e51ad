//! Why a lift solve ended infeasible: which constraints the returned iterate cannot meet, and
//! which actuator limits hold it where it is.
//!
//! The entry point here is [`InfeasibilityVerdict::at`], which [`super::solve_problem`] calls
//! when a solve ends away from feasibility: always when either solver ends
//! [`super::SolveStatus::LocallyInfeasible`], and for every other unconverged status whose
//! iterate violates the constraints. It evaluates the transcription's constraints at the
//! returned iterate and reads, by name:
//!
//! - the **unmet constraints**: per joint (dynamics: the generalized force the actuators, the
//!   loop forces and the motion cannot supply, N m or N; integration) or per loop-closure row,
//!   the largest residual above [`VIOLATION_TOL`] and the stages where it is;
//! - the **saturated limits**: every actuator effort (force or torque), joint speed and joint
//!   position (actuator stroke, serial joint range) within [`SATURATION_TOL`] (relative) of its
//!   bound, with the number of intervals or knots at it.
//!
//! Its `certificate` says what the solver proved, if anything: for `locally_infeasible` a
//! first-order stationary point of the constraint violation at a positive violation, i.e. no
//! feasible trajectory in a neighborhood of the returned one. That is a local proof (as IPOPT's
//! "locally infeasible"), not a global one, and the message says so. Without a certificate the
//! message says that infeasibility is not shown: the same names are then where the solver got
//! stuck.

use super::elimination::{row_of, var_of, Row, Var};
use super::transcription::EulerTranscription;
use crate::model::JointKind;
use crate::nlp::Nlp;
use crate::Error;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A constraint residual above this (unscaled: N m or N, rad or m, m) is reported as unmet.
pub const VIOLATION_TOL: f64 = 1e-6;

/// A variable within this fraction of its bound (`|x − b| ≤ tol · max(1, |b|)`) is at it.
pub const SATURATION_TOL: f64 = 1e-3;

/// How many unmet constraints and saturated limits the message lists (the JSON has all).
const LISTED: usize = 6;

/// One constraint (per joint or loop row, over all knots) that the returned iterate violates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnmetConstraint {
    /// `dynamics` (the joint's equation of motion), `integration` (its Euler steps) or `loop`.
    pub kind: String,
    /// The joint, or the loop-closure row's name.
    pub name: String,
    /// The largest residual: N m or N (dynamics: revolute or prismatic joint), rad, m, rad/s or
    /// m/s (integration), m (loop).
    pub max_residual: f64,
    /// Its unit.
    pub unit: String,
    /// Stages (intervals k = 0..N−1) with a residual above [`VIOLATION_TOL`].
    pub stages: usize,
    /// The first and last such stage.
    pub stage_range: [usize; 2],
}

/// Which bound of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitKind {
    /// Actuator force (linear actuator) or torque (serial motor, tree joint).
    Effort,
    /// Joint speed (actuator speed, motor speed).
    Speed,
    /// Joint position (actuator stroke, serial joint range).
    Position,
}

impl LimitKind {
    fn label(self) -> &'static str {
        match self {
            Self::Effort => "effort",
            Self::Speed => "speed",
            Self::Position => "position",
        }
    }
}

/// A limit the returned iterate is at.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SaturatedLimit {
    /// The actuator or joint.
    pub name: String,
    /// Which limit.
    pub limit: LimitKind,
    /// The bound (N m or N, rad/s or m/s, rad or m; signed: the lower or the upper one).
    pub bound: f64,
    /// Intervals (effort) or knots 1..N (speed, position) at the bound.
    pub count: usize,
    /// Of how many (N).
    pub of: usize,
}

/// The verdict on an infeasible iterate (`summary.json`: `solver.infeasibility`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InfeasibilityVerdict {
    /// What the solver proved (the stationarity test it passed, and at which violation); `None`
    /// when the solve stopped without proving anything (infeasibility not shown).
    pub certificate: Option<String>,
    /// The constraints the returned iterate violates, largest residual first.
    pub unmet: Vec<UnmetConstraint>,
    /// The limits it is at, most intervals first.
    pub saturated: Vec<SaturatedLimit>,
    /// One paragraph for the log and `solver.message`.
    pub message: String,
}

/// Largest residual of one named constraint so far.
#[derive(Default)]
struct Residuals {
    max: f64,
    stages: usize,
    first: usize,
    last: usize,
}

impl Residuals {
    fn add(&mut self, k: usize, r: f64) {
        if r <= VIOLATION_TOL {
            return;
        }
        if self.stages == 0 {
            self.first = k;
        }
        self.stages += 1;
        self.last = k;
        self.max = self.max.max(r);
    }
}

impl InfeasibilityVerdict {
    /// The verdict at `x` (the solver's returned iterate), with the solver's `certificate` if
    /// it proved local infeasibility.
    pub fn at(
        nlp: &mut EulerTranscription,
        x: &[f64],
        certificate: Option<String>,
    ) -> Result<Self, Error> {
        let unmet = unmet_constraints(nlp, x)?;
        let saturated = saturated_limits(nlp, x);
        let message = describe(certificate.as_deref(), &unmet, &saturated);
        Ok(Self { certificate, unmet, saturated, message })
    }
}

/// Unit of a joint's dynamics residual, and of its position.
fn joint_units(kind: JointKind) -> (&'static str, &'static str) {
    match kind {
        JointKind::Revolute => ("N m", "rad"),
        JointKind::Prismatic => ("N", "m"),
    }
}

/// The violated constraints at `x`, per joint or loop row, largest residual first.
fn unmet_constraints(
    nlp: &mut EulerTranscription,
    x: &[f64],
) -> Result<Vec<UnmetConstraint>, Error> {
    let m = nlp.num_constraints();
    let (mut c, mut cl, mut cu) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
    nlp.constraint_bounds(&mut cl, &mut cu);
    nlp.constraints(x, &mut c).map_err(crate::nlp::NlpError::Eval)?;
    let layout = nlp.layout().clone();
    let model = nlp.problem().model();
    let mut table: BTreeMap<(u8, usize), Residuals> = BTreeMap::new();
    for r in 0..m {
        let (Some(&ci), Some(&lo), Some(&hi)) = (c.get(r), cl.get(r), cu.get(r)) else { continue };
        let res = (lo - ci).max(ci - hi).max(0.0);
        let (key, k) = match row_of(&layout, r) {
            Row::D(k, j) => ((0, j), k),
            Row::Vi(k, j) | Row::Qi(k, j) => ((1, j), k),
            Row::L(k, i) => ((2, i), k),
        };
        table.entry(key).or_default().add(k, res);
    }
    let mut out: Vec<UnmetConstraint> = table
        .into_iter()
        .filter(|(_, r)| r.stages > 0)
        .map(|((kind, i), r)| {
            let joint = model.joints().get(i);
            let (name, unit) = match kind {
                0 => (
                    joint.map_or_else(|| format!("joint {i}"), |j| j.name.clone()),
                    joint.map_or("N m or N", |j| joint_units(j.kind).0),
                ),
                1 => (
                    joint.map_or_else(|| format!("joint {i}"), |j| j.name.clone()),
                    "rad, m, rad/s or m/s",
                ),
                _ => (
                    model
                        .constraint_names()
                        .get(i)
                        .cloned()
                        .unwrap_or_else(|| format!("loop row {i}")),
                    "m",
                ),
            };
            UnmetConstraint {
                kind: ["dynamics", "integration", "loop"][kind.min(2) as usize].to_string(),
                name,
                max_residual: r.max,
                unit: unit.to_string(),
                stages: r.stages,
                stage_range: [r.first, r.last],
            }
        })
        .collect();
    out.sort_by(|a, b| b.max_residual.total_cmp(&a.max_residual));
    Ok(out)
}

/// Is `v` within [`SATURATION_TOL`] of the finite bound `b`?
fn at_bound(v: f64, b: f64) -> bool {
    b.is_finite() && (v - b).abs() <= SATURATION_TOL * b.abs().max(1.0)
}

/// The bounds `x` is at, per actuator or joint, limit kind and side; most intervals first.
fn saturated_limits(nlp: &EulerTranscription, x: &[f64]) -> Vec<SaturatedLimit> {
    let n = nlp.num_variables();
    let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
    nlp.variable_bounds(&mut xl, &mut xu);
    let layout = nlp.layout();
    let model = nlp.problem().model();
    let joint_name =
        |j: usize| model.joints().get(j).map_or_else(|| format!("joint {j}"), |j| j.name.clone());
    // (name, kind, upper side) → (bound, count)
    let mut table: BTreeMap<(String, LimitKind, bool), (f64, usize)> = BTreeMap::new();
    for (j, ((&v, &lo), &hi)) in x.iter().zip(&xl).zip(&xu).enumerate() {
        let (name, kind) = match var_of(layout, j) {
            Var::U(_, a) => {
                let joint = model.active_joints().get(a).copied();
                (joint.map_or_else(|| format!("actuator {a}"), joint_name), LimitKind::Effort)
            }
            Var::V(_, i) => (joint_name(i), LimitKind::Speed),
            Var::Q(_, i) => (joint_name(i), LimitKind::Position),
            Var::A(..) | Var::L(..) => continue,
        };
        for (upper, b) in [(false, lo), (true, hi)] {
            if at_bound(v, b) {
                table.entry((name.clone(), kind, upper)).or_insert((b, 0)).1 += 1;
            }
        }
    }
    let of = layout.n;
    let mut out: Vec<SaturatedLimit> = table
        .into_iter()
        .map(|((name, limit, _), (bound, count))| SaturatedLimit { name, limit, bound, count, of })
        .collect();
    out.sort_by(|a, b| b.count.cmp(&a.count).then(a.limit.cmp(&b.limit)));
    out
}

/// The verdict in one paragraph: the proof, the unmet constraints, the limits at their bounds.
fn describe(
    certificate: Option<&str>,
    unmet: &[UnmetConstraint],
    saturated: &[SaturatedLimit],
) -> String {
    let more = |total: usize| {
        if total > LISTED {
            format!(" and {} more", total - LISTED)
        } else {
            String::new()
        }
    };
    let unmet_list: Vec<String> = unmet
        .iter()
        .take(LISTED)
        .map(|u| {
            format!(
                "{} of {} ({:.3e} {} max, on {} stages, {}-{})",
                u.kind,
                u.name,
                u.max_residual,
                u.unit,
                u.stages,
                u.stage_range[0],
                u.stage_range[1]
            )
        })
        .collect();
    let sat_list: Vec<String> = saturated
        .iter()
        .take(LISTED)
        .map(|s| format!("{} {} {:.4} on {}/{}", s.name, s.limit.label(), s.bound, s.count, s.of))
        .collect();
    let unmet_text = if unmet.is_empty() {
        format!("no residual above {VIOLATION_TOL:e}")
    } else {
        format!("{}{}", unmet_list.join(", "), more(unmet.len()))
    };
    let sat_text = if saturated.is_empty() {
        "none".to_string()
    } else {
        format!("{}{}", sat_list.join(", "), more(saturated.len()))
    };
    match certificate {
        Some(c) => format!(
            "locally infeasible: {c}. Unmet: {unmet_text}. Limits at their bounds there (the \
             conflicting ones): {sat_text}. This is a local certificate (no feasible trajectory \
             near the returned one), not a proof that none exists elsewhere"
        ),
        None => format!(
            "infeasibility is not shown (the solver stopped without a certificate); at the \
             returned iterate: unmet: {unmet_text}. Limits at their bounds: {sat_text}"
        ),
    }
}

/// The verdict of a solve that ended `status` at `x`: for `locally_infeasible` with the
/// solver's `certificate`, for another unconverged status when `x` violates the constraints by
/// more than [`VIOLATION_TOL`] without one; `None` otherwise. Logged to stderr with `log`.
pub(crate) fn verdict_for(
    nlp: &mut EulerTranscription,
    status: super::SolveStatus,
    x: &[f64],
    certificate: impl FnOnce() -> String,
    log: bool,
) -> Result<Option<InfeasibilityVerdict>, Error> {
    let proven = status == super::SolveStatus::LocallyInfeasible;
    if status.is_success() {
        return Ok(None);
    }
    let verdict = InfeasibilityVerdict::at(nlp, x, proven.then(certificate))?;
    if !proven && verdict.unmet.is_empty() {
        return Ok(None);
    }
    if log {
        eprintln!("{}", verdict.message);
    }
    Ok(Some(verdict))
}
