//! `sqp-solve model --urdf U [--loops L]`: the model's structure, assembly, a joint sweep or the
//! limits table.

use super::args::ModelArgs;
use anyhow::{bail, Context, Result};
use clap::Args;
use hybrid_trajopt::io::{
    assembly_report, limits_table, limits_table_markdown, model_report, sweep_report,
};
use hybrid_trajopt::model::{ActuatorLimits, LimitsFile, Model};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

/// `model`'s arguments.
#[derive(Args)]
pub struct ModelCommand {
    #[command(flatten)]
    model: ModelArgs,
    /// Assemble at independent-joint values `{"ALElbow": -1.0, ...}` (others 0) and add
    /// `assembly` (q, loop residual, actuator positions and Jacobian) to the output.
    #[arg(long)]
    assemble: Option<String>,
    /// Sweep an independent joint `JOINT:FROM:TO:STEPS` (rad or m; STEPS intervals), the
    /// others at 0: actuator positions, lever arms, implied torque and speed limits.
    #[arg(long, allow_hyphen_values = true)]
    sweep: Option<String>,
    /// Actuator limits file (TOML; see problems/rh5v2_limits.toml).
    #[arg(long)]
    actuator_limits: Option<PathBuf>,
    /// Print, for every independent joint of a closed-loop submechanism, the implied torque
    /// and speed ranges next to the limits file's values (Markdown). Needs --actuator-limits.
    #[arg(long)]
    table: bool,
}

impl ModelCommand {
    /// Prints the report the flags ask for.
    pub fn run(self) -> Result<ExitCode> {
        let m = self.model.load()?;
        let limits = match &self.actuator_limits {
            Some(p) => {
                let file = LimitsFile::from_file(p)?;
                Some(file.resolve(&m, &p.display().to_string())?)
            }
            None => None,
        };
        if self.table {
            let Some(limits) = &limits else {
                bail!("--table needs --actuator-limits FILE");
            };
            let rows = limits_table(&m, limits, 90)?;
            print!("{}", limits_table_markdown(&rows));
        } else if let Some(spec) = &self.sweep {
            sweep(&m, spec, limits.as_ref())?;
        } else {
            let mut report = serde_json::to_value(model_report(&m))?;
            if let Some(text) = &self.assemble {
                let values: BTreeMap<String, f64> =
                    serde_json::from_str(text).with_context(|| {
                        format!("--assemble expects a JSON object of joint values, got `{text}`")
                    })?;
                let a = assembly_report(&m, &values, limits.as_ref())?;
                report["assembly"] = serde_json::to_value(a)?;
            }
            println!("{}", serde_json::to_string_pretty(&report)?);
        }
        Ok(ExitCode::SUCCESS)
    }
}

/// `--sweep JOINT:FROM:TO:STEPS`.
fn sweep(m: &Model, spec: &str, limits: Option<&ActuatorLimits>) -> Result<()> {
    let parts: Vec<&str> = spec.split(':').collect();
    let [joint, from, to, steps] = parts.as_slice() else {
        bail!("--sweep expects JOINT:FROM:TO:STEPS, got `{spec}`");
    };
    let num = |s: &str| -> Result<f64> {
        s.parse().with_context(|| format!("--sweep: `{s}` is not a number"))
    };
    let steps: usize =
        steps.parse().with_context(|| format!("--sweep: STEPS `{steps}` is not a count"))?;
    let r = sweep_report(m, joint, num(from)?, num(to)?, steps, limits)?;
    println!("{}", serde_json::to_string_pretty(&r)?);
    Ok(())
}
