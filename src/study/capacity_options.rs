//! The options of a capacity study: which variants, which masses, which tolerances and budgets.
//!
//! The entry point here is [`CapacityOptions`] (with [`CapacityOptions::validate`]).

use super::StudyError;
use crate::ipm::IpmSettings;
use crate::model::TreeLimitSet;
use crate::ocp::{NlpSolver, VariantKind};
use crate::sqp::SqpSettings;
use serde::Serialize;

/// A model variant whose capacity is searched.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CapacityVariant {
    /// The full closed-loop model with actuator-space limits.
    Full,
    /// The tree abstraction with the lower limit set.
    TreeLower,
    /// The tree abstraction with the middle limit set.
    TreeMiddle,
    /// The tree abstraction with the upper limit set.
    TreeUpper,
}

impl CapacityVariant {
    /// All four, in the order of the reports.
    pub const ALL: [CapacityVariant; 4] =
        [Self::Full, Self::TreeLower, Self::TreeMiddle, Self::TreeUpper];

    /// `full`, `tree-lower`, `tree-middle` or `tree-upper`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Full => "full",
            Self::TreeLower => "tree-lower",
            Self::TreeMiddle => "tree-middle",
            Self::TreeUpper => "tree-upper",
        }
    }

    /// The variant named `name` (as [`CapacityVariant::name`] writes it).
    pub fn parse(name: &str) -> Result<Self, StudyError> {
        Self::ALL.into_iter().find(|v| v.name() == name).ok_or_else(|| StudyError::InvalidOption {
            option: "variants",
            reason: format!(
                "unknown variant `{name}`; expected one of {}",
                Self::ALL.map(|v| v.name()).join(", ")
            ),
        })
    }

    /// The problem variant and tree limit set.
    pub fn kind(self) -> (VariantKind, TreeLimitSet) {
        match self {
            Self::Full => (VariantKind::Full, TreeLimitSet::Upper),
            Self::TreeLower => (VariantKind::Tree, TreeLimitSet::Lower),
            Self::TreeMiddle => (VariantKind::Tree, TreeLimitSet::Middle),
            Self::TreeUpper => (VariantKind::Tree, TreeLimitSet::Upper),
        }
    }
}

/// The NLP solver of a study's solves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CapacitySolver {
    /// Every solve with the SQP ([`NlpSolver::Sqp`]).
    Sqp,
    /// Every solve with the interior-point solver ([`NlpSolver::Ipm`]).
    Ipm,
    /// [`NlpSolver::Auto`] (the SQP, and the interior point from its best iterate when the SQP
    /// stalls or fails) until the interior point took over once; the variant's later solves
    /// use the interior-point solver only. The default: the SQP is faster on light payloads, the
    /// interior-point solver converges where every actuator of the full model is at its limit.
    #[default]
    Auto,
}

impl CapacitySolver {
    /// `sqp`, `ipm` or `auto`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sqp => "sqp",
            Self::Ipm => "ipm",
            Self::Auto => "auto",
        }
    }

    /// The solver of a variant's first solve.
    pub fn first(self) -> NlpSolver {
        match self {
            Self::Ipm => NlpSolver::Ipm,
            Self::Sqp => NlpSolver::Sqp,
            Self::Auto => NlpSolver::Auto,
        }
    }
}

/// How an interior-point solve starts from a neighbouring mass's interior-point solution: with
/// its multipliers ([`crate::ipm::WarmDuals`]), a small initial barrier and a small push off the
/// bounds, so that the start stays near that solution (active bounds stay nearly active).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WarmIpm {
    /// Initial barrier parameter of a warm-started solve. Default `1e-4`.
    pub mu_init: f64,
    /// `bound_push` and `bound_frac` of a warm-started solve. Default `1e-6`.
    pub bound_push: f64,
}

impl Default for WarmIpm {
    fn default() -> Self {
        Self { mu_init: 1e-4, bound_push: 1e-6 }
    }
}

/// The payload masses searched (kg, the mass of every payload).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MassRange {
    /// Lowest mass. Default 0.
    pub from: f64,
    /// Highest mass; `None`: bracket upward until the variant fails (at most
    /// [`CapacityOptions::max_mass`]). Default `None`.
    pub to: Option<f64>,
}

impl Default for MassRange {
    fn default() -> Self {
        Self { from: 0.0, to: None }
    }
}

impl std::str::FromStr for MassRange {
    type Err = StudyError;

    /// `FROM:TO` or `FROM:` (kg).
    fn from_str(s: &str) -> Result<Self, StudyError> {
        let bad = |reason: String| StudyError::InvalidOption { option: "mass range", reason };
        let Some((from, to)) = s.split_once(':') else {
            return Err(bad(format!("expected FROM:TO in kg (or FROM: for no top), got `{s}`")));
        };
        let num = |t: &str| -> Result<f64, StudyError> {
            t.trim().parse::<f64>().map_err(|_| bad(format!("`{t}` in `{s}` is not a number")))
        };
        let range = MassRange {
            from: num(from)?,
            to: if to.trim().is_empty() { None } else { Some(num(to)?) },
        };
        range.validate()?;
        Ok(range)
    }
}

impl MassRange {
    /// Checks that the range is finite, starts at a mass ≥ 0 and is not empty.
    pub fn validate(&self) -> Result<(), StudyError> {
        let bad = |reason: String| StudyError::InvalidOption { option: "mass range", reason };
        if !(self.from.is_finite() && self.from >= 0.0) {
            return Err(bad(format!("FROM must be a finite mass >= 0 kg, got {}", self.from)));
        }
        match self.to {
            Some(to) if !to.is_finite() => Err(bad(format!("TO must be finite, got {to}"))),
            Some(to) if to <= self.from => {
                Err(bad(format!("TO ({to} kg) must be above FROM ({} kg)", self.from)))
            }
            _ => Ok(()),
        }
    }
}

/// Options of [`super::capacity()`].
#[derive(Clone, Debug, PartialEq)]
pub struct CapacityOptions {
    /// Variants to study, each once. Default: all four ([`CapacityVariant::ALL`]).
    pub variants: Vec<CapacityVariant>,
    /// Masses searched (kg per payload). Default 0 kg, no top.
    pub mass_range: MassRange,
    /// Width of the final bracket (kg per payload). Default 0.25.
    pub tolerance: f64,
    /// Largest final distance of a tracked frame from its target for a liftable plan (m).
    /// Default 0.005.
    pub target_tolerance: f64,
    /// Variants solved at the same time; 0: as many as cores, at most one per variant.
    /// Default 0.
    pub jobs: usize,
    /// Iteration limit of every solve (either solver). Default 150.
    pub max_iter: usize,
    /// Which solver. Default [`CapacitySolver::Auto`].
    pub solver: CapacitySolver,
    /// Interior-point settings (before the budgets above are applied); `None`: the defaults.
    /// Default `None`.
    pub ipm_settings: Option<IpmSettings>,
    /// Interior-point solves warm-started from an interior-point solution start with its
    /// multipliers ([`WarmIpm`]); `None`: from its plan only, with `ipm_settings`' start.
    /// Default `None`: measured on the hybrid arm (`capacity --variants full --solver ipm`),
    /// the multipliers cut 1-1.5 kg steps from 19-22 to 4-7 iterations, but steps of 2.5 kg
    /// and more that the plan alone solves in 53-82 iterations no longer converge in 150, and
    /// the search ends at 12.25 kg instead of 29.31 kg.
    pub warm_ipm: Option<WarmIpm>,
    /// Wall-time limit of every solve (s). Default 120.
    pub max_time: f64,
    /// At most this many solves per variant. Default 40.
    pub max_solves: usize,
    /// First upward step of the bracket (kg); `None`: a third of the start mass, at least four
    /// times the tolerance. Default `None`.
    pub step: Option<f64>,
    /// Factor on the upward step after each liftable step. Default 1.5.
    pub step_growth: f64,
    /// Top of an open mass range (kg). Default 1000.
    pub max_mass: f64,
    /// Solver settings of every solve (before the budgets above are applied); `None`: the
    /// problem file's `[solver]` table over the defaults. Default `None`.
    pub settings: Option<SqpSettings>,
}

impl Default for CapacityOptions {
    fn default() -> Self {
        Self {
            variants: CapacityVariant::ALL.to_vec(),
            mass_range: MassRange::default(),
            tolerance: 0.25,
            target_tolerance: 0.005,
            jobs: 0,
            max_iter: 150,
            solver: CapacitySolver::Auto,
            ipm_settings: None,
            warm_ipm: None,
            max_time: 120.0,
            max_solves: 40,
            step: None,
            step_growth: 1.5,
            max_mass: 1000.0,
            settings: None,
        }
    }
}

impl CapacityOptions {
    /// Checks every option; the error names the option and what is wrong.
    pub fn validate(&self) -> Result<(), StudyError> {
        let bad =
            |option: &'static str, reason: String| StudyError::InvalidOption { option, reason };
        if self.variants.is_empty() {
            return Err(bad("variants", "no variant given".into()));
        }
        for (i, v) in self.variants.iter().enumerate() {
            if self.variants[..i].contains(v) {
                return Err(bad("variants", format!("`{}` is listed twice", v.name())));
            }
        }
        self.mass_range.validate()?;
        let positive = |option: &'static str, x: f64, unit: &str| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(bad(option, format!("must be a finite number > 0 {unit}, got {x}")))
            }
        };
        positive("tolerance", self.tolerance, "kg")?;
        positive("target tolerance", self.target_tolerance, "m")?;
        positive("max time", self.max_time, "s")?;
        positive("max mass", self.max_mass, "kg")?;
        let top = self.top();
        if self.mass_range.from >= top {
            return Err(bad(
                "mass range",
                format!("FROM ({} kg) must be below the max mass ({top} kg)", self.mass_range.from),
            ));
        }
        let width = top - self.mass_range.from;
        if self.tolerance >= width {
            return Err(bad(
                "tolerance",
                format!(
                    "{} kg is not smaller than the mass range searched ({} to {top} kg)",
                    self.tolerance, self.mass_range.from
                ),
            ));
        }
        if let Some(step) = self.step {
            positive("step", step, "kg")?;
        }
        if !(self.step_growth.is_finite() && self.step_growth >= 1.0) {
            return Err(bad("step growth", format!("must be >= 1, got {}", self.step_growth)));
        }
        if let Some(w) = self.warm_ipm {
            positive("warm ipm mu_init", w.mu_init, "")?;
            positive("warm ipm bound_push", w.bound_push, "")?;
        }
        if self.max_iter == 0 {
            return Err(bad("max iter", "must be >= 1".into()));
        }
        if self.max_solves == 0 {
            return Err(bad("max solves", "must be >= 1".into()));
        }
        Ok(())
    }

    /// The top of the masses searched: `mass_range.to`, else `max_mass` (kg).
    pub fn top(&self) -> f64 {
        self.mass_range.to.unwrap_or(self.max_mass)
    }
}
