//! Arguments shared by several subcommands: how a model ([`ModelArgs`]) and a problem
//! ([`SolveArgs`]) are named on the command line.

use super::options::{BackendArg, HessianArg, QpArg, SolverArg, TreeLimitsArg, VariantArg};
use anyhow::{bail, Context, Result};
use clap::Args;
use hybrid_trajopt::model::{Model, ModelOptions};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// How to load a model.
#[derive(Args)]
pub struct ModelArgs {
    /// URDF spanning tree.
    #[arg(long)]
    pub urdf: PathBuf,
    /// Loop-closure description: the makers' submechanisms.yml or our .toml format.
    #[arg(long)]
    pub loops: Option<PathBuf>,
    /// Joints to lock, `NAME=VALUE,...` (rad or m).
    #[arg(long, value_delimiter = ',')]
    pub lock: Vec<String>,
}

impl ModelArgs {
    /// Loads the model with the locked joints.
    pub fn load(&self) -> Result<Model> {
        let mut locked = BTreeMap::new();
        for item in &self.lock {
            let Some((name, value)) = item.split_once('=') else {
                bail!("--lock expects NAME=VALUE, got `{item}`");
            };
            let value: f64 = value
                .trim()
                .parse()
                .with_context(|| format!("--lock {name}: bad value `{value}`"))?;
            locked.insert(name.trim().to_string(), value);
        }
        let options = ModelOptions { locked, ..ModelOptions::default() };
        Ok(Model::from_files(&self.urdf, self.loops.as_deref(), options)?)
    }
}

/// Which problem to solve and how.
#[derive(Args)]
pub struct SolveArgs {
    /// Problem file (TOML).
    pub problem: PathBuf,
    /// Directory that `${RH5V2_DIR}` in the problem file stands for (default: the environment
    /// variable RH5V2_DIR, else ../shared/models/rh5v2).
    #[arg(long, env = "RH5V2_DIR")]
    pub model_dir: Option<PathBuf>,
    /// Solve this variant instead of the file's.
    #[arg(long, value_enum)]
    pub variant: Option<VariantArg>,
    /// Tree limit set instead of the file's.
    #[arg(long, value_enum)]
    pub tree_limits: Option<TreeLimitsArg>,
    /// Number of intervals instead of the file's (same duration).
    #[arg(long)]
    pub intervals: Option<usize>,
    /// Start from a previous solution (trajectory.json).
    #[arg(long)]
    pub warm_start: Option<PathBuf>,
    /// With `--warm-start` and `--solver ipm`: also start from that solution's multipliers
    /// (the `multipliers.json` that `capacity` writes beside each plan it keeps), as the
    /// capacity study's interior-point solves do; give a small barrier and bound push too
    /// (`--ipm mu_init=1e-4 --ipm bound_push=1e-6 --ipm bound_frac=1e-6`).
    #[arg(long)]
    pub warm_multipliers: Option<PathBuf>,
    /// SQP iteration limit instead of the file's.
    #[arg(long)]
    pub max_iter: Option<usize>,
    /// Stop at the acceptable tolerances after this many consecutive acceptable iterates
    /// instead of the file's (default 10; above --max-iter: only `solved` ends the solve early,
    /// as in `capacity`).
    #[arg(long)]
    pub acceptable_iter: Option<usize>,
    /// How the QP subproblems are solved: `structured` (default: exact elimination to stage
    /// coordinates and a Riccati interior point) or `sparse` (the unreduced QP, by the file's
    /// `[solver] backend` or `--backend`).
    #[arg(long, value_enum)]
    pub qp: Option<QpArg>,
    /// Sparse QP backend instead of the file's (implies `--qp sparse`).
    #[arg(long, value_enum)]
    pub backend: Option<BackendArg>,
    /// QP Hessian: `gauss-newton` (default) or `loop-curvature` (plus the projected curvature of
    /// the loop closures; slower on the problems measured).
    #[arg(long, value_enum)]
    pub hessian: Option<HessianArg>,
    /// Give every payload of the problem this mass (kg) instead of the file's.
    #[arg(long)]
    pub payload_mass: Option<f64>,
    /// NLP solver: `auto` (default: the Gauss-Newton SQP, and the interior point from its best
    /// iterate when the SQP stalls or fails), `sqp` or `ipm` (interior point with the exact
    /// Hessian).
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// Wall-time limit of the solve in seconds; the best iterate and all outputs are written
    /// (status `time_limit`, exit code 2).
    #[arg(long)]
    pub max_time: Option<f64>,

    /// Start from the default guess even when the actuators cannot hold the start still with
    /// the payloads (by default such a lift is first solved at lighter payloads, and that plan
    /// is its start: payload continuation)
    #[arg(long)]
    pub no_continuation: bool,
    /// Interior-point log detail: 1 the iteration log (default), 2 also line-search trials and
    /// inertia corrections.
    #[arg(long)]
    pub print_level: Option<u8>,
    /// Any interior-point setting as `KEY=VALUE` in TOML syntax (repeatable), e.g.
    /// `--ipm mu_strategy='"adaptive"' --ipm line_search.max_soc=2`.
    #[arg(long = "ipm", value_name = "KEY=VALUE")]
    pub ipm_options: Vec<String>,
    /// No iteration log.
    #[arg(long)]
    pub quiet: bool,
    /// Refuse a problem whose estimated memory exceeds this many GB (the estimate is printed
    /// before large solves).
    #[arg(long, default_value_t = 4.0)]
    pub max_memory: f64,
    /// Warn ("target not reached", in the log and in summary.json) when a tracked frame ends
    /// farther than this from its target (m).
    #[arg(long, default_value_t = 0.005)]
    pub target_tolerance: f64,
}
