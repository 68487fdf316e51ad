//! What `sqp-solve mpc` writes: the closed-loop and open-loop runs, their summary and figures.
//!
//! The entry point here is [`write_mpc_outputs`].

use super::IoError;
use crate::mpc::{MpcSettings, Run, RunSummary};
use crate::ocp::{LiftProblem, Trajectory};
use serde::Serialize;
use std::path::Path;

/// How the plant differs from the controller's model, and what pushes it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlantDescription {
    /// Payload masses of the plant over the controller's.
    pub payload_factor: f64,
    /// Actuator delay (ticks).
    pub actuator_delay: usize,
    /// Effort noise: standard deviation per actuator over the plan's largest |effort|.
    pub effort_noise: f64,
    /// Force pulses: frame, force (N, world), start (s), duration (s).
    pub pushes: Vec<(String, [f64; 3], f64, f64)>,
    /// Integration step (s).
    pub dt: f64,
}

/// `summary.json` of `sqp-solve mpc`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MpcReport {
    /// Problem name.
    pub problem: String,
    /// The controller's settings.
    pub settings: MpcSettings,
    /// The plant.
    pub plant: PlantDescription,
    /// The offline plan: status, SQP iterations, wall time (s).
    pub plan: serde_json::Value,
    /// The closed loop.
    pub mpc: RunSummary,
    /// The plan played open loop on the same plant.
    pub open_loop: RunSummary,
    /// Per frame: final target error open loop over closed loop.
    pub open_over_closed: Vec<(String, f64)>,
}

impl MpcReport {
    /// The report of two runs.
    pub fn new(
        problem: &LiftProblem,
        settings: &MpcSettings,
        plant: PlantDescription,
        plan: serde_json::Value,
        (closed, open): (&Run, &Run),
    ) -> Self {
        let (mpc, open_loop) = (closed.summary(problem), open.summary(problem));
        let open_over_closed = mpc
            .final_target_error
            .iter()
            .zip(&open_loop.final_target_error)
            .map(|((name, c), (_, o))| (name.clone(), o / c.max(f64::MIN_POSITIVE)))
            .collect();
        Self {
            problem: problem.name.clone(),
            settings: settings.clone(),
            plant,
            plan,
            mpc,
            open_loop,
            open_over_closed,
        }
    }
}

fn write(dir: &Path, name: &str, text: String) -> Result<(), IoError> {
    let path = dir.join(name);
    std::fs::write(&path, text)
        .map_err(|e| IoError::File { path: path.display().to_string(), reason: e.to_string() })
}

fn json<T: Serialize>(what: &str, value: &T) -> Result<String, IoError> {
    serde_json::to_string(value)
        .map_err(|e| IoError::Format { path: what.into(), reason: e.to_string() })
}

/// Writes into `dir` (created; a staging directory of [`super::output::OutputDir`] in the CLI):
/// `summary.json` (the report), `closed_loop.json` and
/// `open_loop.json` (every tick: time, plant state, command, applied efforts, controller time
/// and iterations, tracking errors, loop residual), `plan.json` (the offline plan, a
/// `trajectory.json`) and the figures of [`super::mpc_plots::write_mpc_plots`].
pub fn write_mpc_outputs(
    dir: &Path,
    problem: &LiftProblem,
    plan: &Trajectory,
    report: &MpcReport,
    (closed, open): (&Run, &Run),
) -> Result<(), IoError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| IoError::File { path: dir.display().to_string(), reason: e.to_string() })?;
    let pretty = serde_json::to_string_pretty(report)
        .map_err(|e| IoError::Format { path: "summary.json".into(), reason: e.to_string() })?;
    write(dir, "summary.json", pretty)?;
    write(dir, "closed_loop.json", json("closed_loop.json", closed)?)?;
    write(dir, "open_loop.json", json("open_loop.json", open)?)?;
    write(dir, "plan.json", json("plan.json", plan)?)?;
    super::mpc_plots::write_mpc_plots(dir, problem, closed, open)
        .map_err(|e| IoError::File { path: dir.display().to_string(), reason: e.to_string() })
}
