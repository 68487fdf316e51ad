//! The command line's choices as [`clap::ValueEnum`]s, and their translation into the library's
//! problem and solve options ([`SolveArgs::options`], [`SolveArgs::solve_options`]).

use super::args::SolveArgs;
use anyhow::{bail, Context, Result};
use clap::ValueEnum;
use hybrid_trajopt::io::multipliers::MultipliersFile;
use hybrid_trajopt::io::problem_file::{ProblemFile, ProblemOptions, VariantKind};
use hybrid_trajopt::ipm::IpmSettings;
use hybrid_trajopt::model::TreeLimitSet;
use hybrid_trajopt::ocp::check_warm_start;
use hybrid_trajopt::ocp::{LiftProblem, NlpSolver, OcpHessian, SolveOptions, Trajectory};
use hybrid_trajopt::qp::QpBackend;
use std::path::PathBuf;

/// `../shared/models/rh5v2` (relative to the current directory, made absolute): what
/// `${RH5V2_DIR}` stands for when neither `--model-dir` nor RH5V2_DIR says.
pub fn default_model_dir() -> PathBuf {
    let default = PathBuf::from("../shared/models/rh5v2");
    std::env::current_dir().map_or_else(|_| default.clone(), |c| c.join(&default))
}

/// `--variant`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum VariantArg {
    /// The full closed-loop model with actuator limits.
    Full,
    /// The tree abstraction with joint-space limits.
    Tree,
}

impl From<VariantArg> for VariantKind {
    fn from(v: VariantArg) -> Self {
        match v {
            VariantArg::Full => Self::Full,
            VariantArg::Tree => Self::Tree,
        }
    }
}

/// `--tree-limits`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum TreeLimitsArg {
    /// The lowest capacity over the range of motion.
    Lower,
    /// The mean of lower and upper.
    Middle,
    /// The highest capacity.
    Upper,
}

impl From<TreeLimitsArg> for TreeLimitSet {
    fn from(v: TreeLimitsArg) -> Self {
        match v {
            TreeLimitsArg::Lower => Self::Lower,
            TreeLimitsArg::Middle => Self::Middle,
            TreeLimitsArg::Upper => Self::Upper,
        }
    }
}

/// `--qp`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum QpArg {
    /// Exact elimination to stage coordinates and a Riccati interior point.
    Structured,
    /// The unreduced QP, by the sparse backend.
    Sparse,
}

/// `--backend`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BackendArg {
    /// Clarabel interior point.
    Clarabel,
    /// OSQP ADMM (cargo feature `osqp`).
    Osqp,
}

impl From<BackendArg> for QpBackend {
    fn from(v: BackendArg) -> Self {
        match v {
            BackendArg::Clarabel => Self::Clarabel,
            BackendArg::Osqp => Self::Osqp,
        }
    }
}

/// `--hessian`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum HessianArg {
    /// Gauss-Newton Hessian of the cost residuals.
    GaussNewton,
    /// Gauss-Newton plus the projected curvature of the loop closures.
    LoopCurvature,
}

impl From<HessianArg> for OcpHessian {
    fn from(v: HessianArg) -> Self {
        match v {
            HessianArg::GaussNewton => Self::GaussNewton,
            HessianArg::LoopCurvature => Self::LoopCurvature,
        }
    }
}

/// `--solver`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// Gauss-Newton SQP with structured QPs.
    Sqp,
    /// Interior point with the exact Hessian and the structured KKT backend.
    Ipm,
    /// The SQP, and the interior point when the SQP stalls or fails (the default).
    Auto,
}

impl From<SolverArg> for NlpSolver {
    fn from(v: SolverArg) -> Self {
        match v {
            SolverArg::Sqp => Self::Sqp,
            SolverArg::Ipm => Self::Ipm,
            SolverArg::Auto => Self::Auto,
        }
    }
}

impl SolveArgs {
    /// The interior-point settings: defaults, `--max-iter`, `--print-level`, then every
    /// The interior-point settings: [`IpmSettings::default`], the `--ipm KEY=VALUE` overrides
    /// ([`ipm_overrides`]), then `--max-iter` and `--print-level`.
    fn ipm_settings(&self) -> Result<IpmSettings> {
        let mut settings = match self.ipm_options.as_slice() {
            [] => IpmSettings::default(),
            items => ipm_overrides(items)?,
        };
        if let Some(m) = self.max_iter {
            settings.max_iter = m;
        }
        if let Some(p) = self.print_level {
            settings.print_level = p;
        }
        Ok(settings)
    }

    /// The problem options given on the command line (variant, limit set, model directory,
    /// intervals).
    pub fn options(&self) -> ProblemOptions {
        ProblemOptions {
            variant: self.variant.map(Into::into),
            tree_limits: self.tree_limits.map(Into::into),
            model_dir: Some(self.model_dir()),
            intervals: self.intervals,
        }
    }

    /// What `${RH5V2_DIR}` stands for: `--model-dir` (or the environment variable RH5V2_DIR,
    /// read by clap), else [`default_model_dir`].
    pub fn model_dir(&self) -> PathBuf {
        self.model_dir.clone().unwrap_or_else(default_model_dir)
    }

    /// Reads the problem file, with every payload at `--payload-mass` if given.
    pub fn file(&self) -> Result<ProblemFile> {
        let file = ProblemFile::from_file(&self.problem)?;
        Ok(match self.payload_mass {
            Some(m) => file.with_payload_mass(m).context("--payload-mass")?,
            None => file,
        })
    }

    /// Reads the problem file ([`Self::file`]) and resolves it with [`Self::options`].
    pub fn load(&self) -> Result<(ProblemFile, LiftProblem)> {
        let file = self.file()?;
        let problem = LiftProblem::from_file(&file, &self.options())?;
        Ok((file, problem))
    }

    /// The solve options: the problem's `[solver]` settings with the command line's overrides,
    /// the warm start, the QP path and the Hessian.
    pub fn solve_options(&self, problem: &LiftProblem) -> Result<SolveOptions> {
        let mut settings = problem.settings().clone();
        if let Some(m) = self.max_iter {
            settings.max_iter = m;
        }
        if let Some(k) = self.acceptable_iter {
            settings.acceptable_iter = k;
        }
        if let Some(b) = self.backend {
            settings.backend = b.into();
        }
        let warm_start = match &self.warm_start {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("cannot read {}", p.display()))?;
                let t = serde_json::from_str::<Trajectory>(&text)
                    .with_context(|| format!("{} is not a trajectory.json", p.display()))?;
                check_warm_start(&t).with_context(|| format!("{}", p.display()))?;
                Some(t)
            }
            None => None,
        };
        let solver = self.solver.map_or(NlpSolver::default(), Into::into);
        let warm_duals = match &self.warm_multipliers {
            Some(_) if warm_start.is_none() => {
                bail!("--warm-multipliers needs --warm-start (the plan they belong to)")
            }
            Some(_) if solver != NlpSolver::Ipm => {
                bail!("--warm-multipliers starts the interior point: use it with --solver ipm")
            }
            Some(p) => Some(MultipliersFile::read(p)?),
            None => None,
        };
        let structured_qp = match (self.qp, self.backend) {
            (None | Some(QpArg::Structured), None) => true,
            (None | Some(QpArg::Sparse), _) => false,
            (Some(QpArg::Structured), Some(b)) => {
                let name = QpBackend::from(b).name();
                bail!("--backend {name} applies to the sparse QP: use it with --qp sparse")
            }
        };
        Ok(SolveOptions {
            settings: Some(settings),
            warm_start,
            log: !self.quiet,
            structured_qp,
            hessian: self.hessian.map_or(OcpHessian::GaussNewton, Into::into),
            max_memory: self.max_memory_bytes()?,
            target_tolerance: self.target_tolerance()?,
            solver,
            stall: Default::default(),
            ipm_settings: Some(self.ipm_settings()?),
            max_time: self.max_time,
            payload_continuation: !self.no_continuation,
            warm_duals,
        })
    }

    /// `--max-memory` in bytes.
    fn max_memory_bytes(&self) -> Result<f64> {
        let gb = self.max_memory;
        if gb.is_nan() || gb <= 0.0 {
            bail!("--max-memory: expected a positive number of GB, got {gb}");
        }
        Ok(gb * 1e9)
    }

    /// `--target-tolerance` (m).
    fn target_tolerance(&self) -> Result<f64> {
        let t = self.target_tolerance;
        if !(t.is_finite() && t >= 0.0) {
            bail!("--target-tolerance: expected a distance >= 0 in m, got {t}");
        }
        Ok(t)
    }
}

/// `--ipm KEY=VALUE` items over [`IpmSettings::default`]: KEY is a field (`mu_init`) or a
/// section's field (`line_search.max_soc`), VALUE a TOML value (`1e-2`, `'"monotone"'`); an
/// unknown key or a value of the wrong type is an error naming it.
fn ipm_overrides(items: &[String]) -> Result<IpmSettings> {
    let mut table = toml::Table::new();
    for item in items {
        let Some((key, value)) = item.split_once('=') else {
            bail!("--ipm expects KEY=VALUE, got `{item}`");
        };
        let value: toml::Value =
            value.trim().parse().with_context(|| format!("--ipm {item}: not a TOML value"))?;
        let (section, field) = match key.trim().rsplit_once('.') {
            Some((section, field)) => (Some(section), field),
            None => (None, key.trim()),
        };
        let into = match section {
            None => &mut table,
            Some(section) => {
                match table.entry(section).or_insert_with(|| toml::Value::Table(toml::Table::new()))
                {
                    toml::Value::Table(t) => t,
                    _ => bail!("--ipm {item}: `{section}` is a setting, not a section"),
                }
            }
        };
        into.insert(field.to_string(), value);
    }
    toml::Value::Table(table)
        .try_into()
        .with_context(|| format!("--ipm options: cannot read `{}`", items.join(" ")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hybrid_trajopt::ipm::MuStrategy;

    fn items(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    /// Overrides of fields and of sections' fields land in the struct; the rest keep their
    /// defaults; unknown keys, bad values and a missing `=` are errors naming them.
    #[test]
    fn ipm_overrides_set_fields_over_the_defaults() {
        let s = ipm_overrides(&items(&[
            "mu_init = 0.5",
            "mu_strategy='monotone'",
            "line_search.max_soc=2",
        ]))
        .unwrap();
        let mut expected = IpmSettings {
            mu_init: 0.5,
            mu_strategy: MuStrategy::Monotone,
            ..IpmSettings::default()
        };
        expected.line_search.max_soc = 2;
        assert_eq!(s, expected);
        let e = format!("{:#}", ipm_overrides(&items(&["mu_inti=0.5"])).unwrap_err());
        assert!(e.contains("mu_inti"), "{e}");
        let e = format!("{:#}", ipm_overrides(&items(&["line_search.max_sco=2"])).unwrap_err());
        assert!(e.contains("max_sco"), "{e}");
        let e = format!("{:#}", ipm_overrides(&items(&["mu_init"])).unwrap_err());
        assert!(e.contains("KEY=VALUE"), "{e}");
        let e = format!("{:#}", ipm_overrides(&items(&["mu_init=fast"])).unwrap_err());
        assert!(e.contains("mu_init=fast"), "{e}");
    }
}
