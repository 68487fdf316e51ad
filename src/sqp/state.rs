//! The SQP solver's state, shared by the iteration (`solver.rs`) and its steps (`step.rs`,
//! `merit.rs`, `filter.rs`), which each add `impl Solver` blocks: this file imports none of them,
//! so the modules form no cycle.
//!
//! The entry point here is [`Solver`] (built by `Solver::new` in `solver.rs`).

use super::assemble::{ElasticQp, QpAssembly};
use super::eval::Evaluator;
use super::hessian::QpHessian;
use super::log::IterationLog;
use super::settings::SqpSettings;
use super::status::{IterationStats, Timing};
use super::work::Work;
use crate::qp::QpSolver;
use std::ops::ControlFlow;
use std::time::Instant;

/// Progress callback: called with every iteration's statistics; `ControlFlow::Break(())`
/// stops the solve with [`SqpStatus::UserStop`](super::SqpStatus::UserStop).
pub type ProgressCallback = Box<dyn FnMut(&IterationStats) -> ControlFlow<()> + Send>;

/// Builds the backend of the main QP from its first instance (e.g. a structure-exploiting
/// solver that knows the problem's stages); the elastic QP keeps the settings' backend.
pub type QpFactory = Box<
    dyn Fn(&crate::qp::SparseQp) -> Result<Box<dyn crate::qp::QpSolver>, crate::qp::QpError> + Send,
>;

/// Work counted over one iteration's step: QP iterations (all its QP solves) and line-search
/// trial points.
#[derive(Default, Clone, Copy)]
pub(crate) struct StepWork {
    pub(crate) qp_iterations: u32,
    pub(crate) trials: u32,
    /// Iterations of the step's own QP (the last QP solved before its second-order
    /// corrections), which bound theirs ([`super::LineSearchSettings::soc_qp_iterations`]).
    pub(crate) step_qp_iterations: u32,
}

/// The filter and its bookkeeping.
#[derive(Debug, Clone, Default)]
pub(crate) struct Filter {
    /// Entries `((1 − γ_θ) θ, f − γ_φ θ)`, none dominating another.
    pub(super) entries: Vec<(f64, f64)>,
    /// Largest violation of any one constraint (max-norm) a trial point may have.
    pub(crate) theta_max: f64,
    pub(crate) theta_min: f64,
    /// In the restoration phase.
    pub(crate) restoration: bool,
    /// Consecutive iterations whose first trial point only the filter rejected.
    pub(super) rejections: u32,
    pub(super) resets: u32,
}

/// SQP solver for an [`Nlp`](crate::nlp::Nlp); see the [module documentation](crate::sqp).
pub struct Solver {
    pub(crate) settings: SqpSettings,
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) hess: QpHessian,
    pub(crate) asm: QpAssembly,
    pub(crate) qp: Option<Box<dyn QpSolver>>,
    pub(crate) elastic: Option<ElasticQp>,
    pub(crate) ev: Evaluator,
    pub(crate) w: Work,
    pub(crate) tmp_n: Vec<f64>,
    pub(crate) tmp_m: Vec<f64>,
    pub(crate) zero_n: Vec<f64>,
    pub(crate) nu: f64,
    /// Current relative step box `r` (`|d_j| ≤ r max(1, |x_j|)`), at most `step_bound`.
    pub(crate) radius: f64,
    pub(crate) filter: Filter,
    pub(crate) timing: Timing,
    pub(crate) log: IterationLog,
    /// Work of the current iteration's step (reset at its start).
    pub(crate) step_work: StepWork,
    pub(super) callback: Option<ProgressCallback>,
    pub(crate) qp_factory: Option<QpFactory>,
    /// Name of the factory's backend (for the log).
    pub(super) qp_factory_name: Option<&'static str>,
    /// With a factory: may the elastic QP go to the settings' (unstructured) backend?
    pub(crate) unstructured_elastic: bool,
    pub(super) start: Instant,
    pub(super) finite_kinds: Vec<(bool, bool)>,
}

impl Solver {
    /// Seconds since the solve started.
    pub(crate) fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}
