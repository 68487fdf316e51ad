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
    /// stalls or fails) until a solve's SQP run did not converge; the variant's later solves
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

/// Which limits decide whether a solved plan is liftable ([`super::judge`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CapacityJudge {
    /// Every variant's plan, the full model's included, must be executable by the actuators:
    /// every actuator of the limits file within its force, speed and stroke limits in actuator
    /// space (a tree plan mapped through the loop kinematics), imposed by the problem or not
    /// (as [`crate::ocp::compare::evaluate`] decides, the check `sqp-solve compare` prints). The
    /// default: all variants are judged alike. (The RH5 lift leaves the serial motors' speeds
    /// free, `motor_speed = false`: its full-model plans from about 78.7 kg per hand on turn
    /// the shoulder motors faster than their 3.14 rad/s, ALShoulder3 1.0004x at 78.73 kg.)
    #[default]
    Executable,
    /// Tree plans as with [`CapacityJudge::Executable`]; a full-model plan only on the limits
    /// its problem imposes (it meets them by construction: solved and the targets reached is
    /// liftable), so a limit the problem leaves free does not count. The full model's capacity
    /// is then the reach of the problem's constraints, not of the robot.
    Imposed,
}

impl CapacityJudge {
    /// `executable` or `imposed`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Executable => "executable",
            Self::Imposed => "imposed",
        }
    }

    /// Whether a solved plan of `variant` must be executable in actuator space to be liftable.
    pub fn checks_executability(self, variant: CapacityVariant) -> bool {
        self == Self::Executable || variant != CapacityVariant::Full
    }
}

/// How an interior-point solve starts from a neighbouring mass's solution: with its multipliers
/// ([`crate::ipm::WarmDuals`], from either solver), a small initial barrier and a small push off
/// the bounds, so that the start stays near that solution (active bounds stay nearly active);
/// and how far such a step may go: an interior-point solve farther than the current **reach**
/// from every solved mass is preceded by **ladder** solves, each that far from the last (a
/// continuation from the nearest solved plan instead of one long jump).
///
/// The reach adapts (as a fraction of the solved mass): it starts at [`WarmIpm::max_step`], grows
/// by [`WarmIpm::reach_growth`] (up to [`WarmIpm::max_reach`]) after a multiplier-started solve
/// that converged in at most [`WarmIpm::fast_iter`] iterations, and shrinks by the same factor
/// (down to [`WarmIpm::min_reach`]) after one that took more than twice as many or did not
/// converge.
///
/// Why: from a plan alone (the default `mu_init` 0.1) the interior point's first iteration raises
/// the barrier parameter to about 100 and leaves the neighbour's solution; on the full RH5 model
/// above 100 kg per hand such solves failed erratically (measured, from the 100 kg plan:
/// 101.5 kg solved in 35 iterations, 102 kg `restoration_failed` after 150, 103 kg
/// `restoration_failed` after 84; from the 110 kg plan, 110 kg itself `restoration_failed`),
/// while the same steps with the multipliers solve in 12-20 iterations each (101.5 to 110 kg in
/// steps of 0.5-2 kg).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WarmIpm {
    /// Initial barrier parameter of a warm-started solve. Default `1e-4`.
    pub mu_init: f64,
    /// `bound_push` and `bound_frac` of a warm-started solve. Default `1e-6`.
    pub bound_push: f64,
    /// First reach of an interior-point solve from a solved mass, as a fraction of that mass
    /// (at least the tolerance). Default 0.05 (measured from 101.5 kg up: steps of 1.4-2.7 %
    /// took 12-40 iterations, 3.4 % from 116 kg 72, 4 % from 120 kg did not converge in 150).
    pub max_step: f64,
    /// Largest reach (fraction of the solved mass). Default 0.25.
    pub max_reach: f64,
    /// Smallest reach (fraction of the solved mass; the reach is also at least the tolerance).
    /// Default 0.002.
    pub min_reach: f64,
    /// Factor by which the reach grows or shrinks. Default 1.5.
    pub reach_growth: f64,
    /// A multiplier-started solve that converges in at most this many iterations grows the
    /// reach; one that takes more than twice as many (or fails) shrinks it. Default 20.
    pub fast_iter: usize,
    /// Iteration limit of a solve started with the multipliers (at most
    /// [`CapacityOptions::max_iter`]). Default 150.
    pub max_iter: usize,
}

impl Default for WarmIpm {
    fn default() -> Self {
        Self {
            mu_init: 1e-4,
            bound_push: 1e-6,
            max_step: 0.05,
            max_reach: 0.25,
            min_reach: 0.002,
            reach_growth: 1.5,
            fast_iter: 20,
            max_iter: 150,
        }
    }
}

impl WarmIpm {
    /// The reach (fraction of the solved mass) after a multiplier-started solve that took
    /// `iterations` and ended `solved` or not (see the type's documentation).
    pub fn adapt(&self, reach: f64, iterations: usize, solved: bool) -> f64 {
        if solved && iterations <= self.fast_iter {
            (reach * self.reach_growth).min(self.max_reach)
        } else if !solved || iterations > 2 * self.fast_iter {
            (reach / self.reach_growth).max(self.min_reach)
        } else {
            reach
        }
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
    /// Which limits decide liftability. Default [`CapacityJudge::Executable`] (every variant's
    /// plan executable in actuator space).
    pub judge: CapacityJudge,
    /// Variants solved at the same time; 0: as many as cores, at most one per variant.
    /// Default 0.
    pub jobs: usize,
    /// Iteration limit of every solve (either solver). Default 150.
    pub max_iter: usize,
    /// Which solver. Default [`CapacitySolver::Auto`].
    pub solver: CapacitySolver,
    /// With [`CapacitySolver::Auto`]: the SQP hands a solve over to the interior point after
    /// this many iterations ([`crate::ocp::StallSettings::max_iter`]). Default 30: on the full
    /// RH5 model the SQP solves 7.5-27.8 kg per hand in 7-23 iterations, and at 34-40 kg it
    /// took 35-42 iterations to reach the 120 s limit without converging (at load 7).
    pub sqp_watch_iter: usize,
    /// Interior-point settings (before the budgets above are applied); `None`: the defaults.
    /// Default `None`.
    pub ipm_settings: Option<IpmSettings>,
    /// Interior-point solves warm-started from a solution start with its multipliers, in
    /// steps of at most [`WarmIpm::max_step`] ([`WarmIpm`]); `None`: from its plan only, with
    /// `ipm_settings`' start, in steps of any length. Default `Some(WarmIpm::default())`.
    pub warm_ipm: Option<WarmIpm>,
    /// Wall-time limit of every solve (s). Default 120.
    pub max_time: f64,
    /// At most this many solves per variant. Default 100 (the full RH5 model climbs from 19.4 to
    /// 79.5 kg per hand in 29 ladder solves of 5 %).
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
            judge: CapacityJudge::Executable,
            jobs: 0,
            max_iter: 150,
            solver: CapacitySolver::Auto,
            sqp_watch_iter: 30,
            ipm_settings: None,
            warm_ipm: Some(WarmIpm::default()),
            max_time: 120.0,
            max_solves: 100,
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
            positive("warm ipm max_step", w.max_step, "")?;
            positive("warm ipm min_reach", w.min_reach, "")?;
            if !(w.min_reach <= w.max_step && w.max_step <= w.max_reach) {
                return Err(bad(
                    "warm ipm reach",
                    format!(
                        "must have min_reach <= max_step <= max_reach, got {} <= {} <= {}",
                        w.min_reach, w.max_step, w.max_reach
                    ),
                ));
            }
            if !(w.reach_growth.is_finite() && w.reach_growth >= 1.0) {
                return Err(bad(
                    "warm ipm reach_growth",
                    format!("must be >= 1, got {}", w.reach_growth),
                ));
            }
            if w.max_iter == 0 {
                return Err(bad("warm ipm max_iter", "must be >= 1".into()));
            }
        }
        if self.max_iter == 0 {
            return Err(bad("max iter", "must be >= 1".into()));
        }
        if self.sqp_watch_iter == 0 {
            return Err(bad("sqp watch iter", "must be >= 1".into()));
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
