//! The TOML problem file of `sqp-solve solve`: a thin adapter over the lift-problem builder
//! ([`crate::ocp::LiftProblemBuilder`]). The file's tables are the builder's typed sections
//! ([`crate::ocp::sections`]) plus `[model]`, which names the files the model is built from.
//!
//! The entry point here is [`ProblemFile::from_file`] (or `text.parse::<ProblemFile>()`), then
//! [`LiftProblem::from_file`]: it builds the model of `[model]` ([`resolve_model`]) and hands
//! the sections to the builder, so a file and a problem built in code go through the same
//! checks; errors of the sections name the file.
//!
//! Paths in the file are relative to the file (to the current directory for a file parsed from a
//! string). `${RH5V2_DIR}` stands for [`ProblemOptions::model_dir`]; it is the only variable.

use super::IoError;
pub use crate::model::glob_match;
use crate::model::{read_joint_position_limits, LimitsFile, Model, ModelOptions, Payload};
use crate::mpc::MpcSettings;
use crate::ocp::{validate, LiftProblem, LiftProblemBuilder, Origin, ProblemError};
pub use crate::ocp::{
    ControlCost, CostSection, FrameCost, HorizonSection, LimitsSection, PostureCost, StartSection,
    TranscriptionKind, VariantKind, VariantSection, VelocityCost,
};
use crate::sqp::SqpSettings;
use crate::study::{check_payload_mass, StudyError};
use crate::Error;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `[model]`: which robot, with which locks and payloads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// URDF spanning tree (required in a file; default empty).
    pub urdf: String,
    /// Loop description (`submechanisms.yml` or our TOML); none for a serial robot. Default none.
    #[serde(default)]
    pub loops: Option<String>,
    /// Gravity in the base frame (m/s²). Default `[0, 0, -9.81]`.
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// Joint names or shell-style patterns (`*`, `?`) of joints locked at 0. Default none.
    #[serde(default)]
    pub lock: Vec<String>,
    /// Joints locked at given values (rad or m). Default none.
    #[serde(default)]
    pub locked: BTreeMap<String, f64>,
    /// Payloads rigidly attached to frames. Default none.
    #[serde(default)]
    pub payloads: Vec<Payload>,
    /// Actuator limits file (see [`crate::model::LimitsFile`]). Default none.
    #[serde(default)]
    pub limits: Option<String>,
    /// Position limits of independent joints: the makers' `joint_limits.yml`; default the URDF's.
    #[serde(default)]
    pub joint_position_limits: Option<String>,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

impl Default for ModelSection {
    fn default() -> Self {
        Self {
            urdf: String::new(),
            loops: None,
            gravity: default_gravity(),
            lock: Vec::new(),
            locked: BTreeMap::new(),
            payloads: Vec::new(),
            limits: None,
            joint_position_limits: None,
        }
    }
}

/// A whole problem file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ProblemFile {
    /// Problem name (used in outputs).
    pub name: String,
    /// The robot.
    pub model: ModelSection,
    /// Full model or tree abstraction.
    #[serde(default)]
    pub variant: VariantSection,
    /// Horizon and discretisation.
    pub horizon: HorizonSection,
    /// Initial state.
    #[serde(default)]
    pub start: StartSection,
    /// Cost terms.
    #[serde(default)]
    pub cost: CostSection,
    /// Hard bounds.
    #[serde(default)]
    pub limits: LimitsSection,
    /// Solver settings: a partial `[solver]` table of [`SqpSettings`] fields over the defaults
    /// (kept as a table so that overrides can be layered over it; read by [`Self::settings`]).
    #[serde(default)]
    pub solver: Option<toml::Table>,
    /// Receding-horizon controller settings (a partial `[mpc]` table of
    /// [`crate::mpc::MpcSettings`]; read by `sqp-solve mpc`).
    #[serde(default)]
    pub mpc: Option<toml::Table>,
    /// Directory of the file, for relative paths (not in the file).
    #[serde(skip)]
    pub dir: PathBuf,
    /// The file's path (not in the file).
    #[serde(skip)]
    pub path: PathBuf,
}

/// Options that override or complete a problem file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProblemOptions {
    /// Solve this variant instead of the file's.
    pub variant: Option<VariantKind>,
    /// Use this tree limit set instead of the file's.
    pub tree_limits: Option<crate::model::TreeLimitSet>,
    /// Directory that `${RH5V2_DIR}` stands for (a file that uses it needs it).
    pub model_dir: Option<PathBuf>,
    /// Override the number of intervals (same duration).
    pub intervals: Option<usize>,
}

impl std::str::FromStr for ProblemFile {
    type Err = IoError;

    /// Parses and checks a problem file's text; relative paths in it are relative to the current
    /// directory.
    fn from_str(text: &str) -> Result<Self, IoError> {
        Self::from_text(text, Path::new(""))
    }
}

impl ProblemFile {
    /// Reads and checks a problem file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, IoError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| IoError::File {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::parse(&text, path, dir)
    }

    /// Parses and checks a problem file's text; relative paths in it are relative to `dir`.
    /// Messages name the file `(problem text)`.
    pub fn from_text(text: &str, dir: impl AsRef<Path>) -> Result<Self, IoError> {
        Self::parse(text, Path::new("(problem text)"), dir.as_ref().to_path_buf())
    }

    fn parse(text: &str, path: &Path, dir: PathBuf) -> Result<Self, IoError> {
        let format = |reason: String| IoError::Format { path: path.display().to_string(), reason };
        let mut file: ProblemFile = toml::from_str(text).map_err(|e| format(e.to_string()))?;
        file.path = path.to_path_buf();
        file.dir = dir;
        file.check().map_err(|e| format(reason_of(e)))?;
        Ok(file)
    }

    /// The checks of the sections that need no model (the builder's, run early), `[model]`'s
    /// numbers and the `[solver]` table's keys and types.
    fn check(&self) -> Result<(), ProblemError> {
        self.horizon.validate()?;
        self.start.validate()?;
        self.cost.validate()?;
        self.limits.validate()?;
        let m = &self.model;
        let model = validate::gravity(&m.gravity)
            .and_then(|()| validate::payloads(&m.payloads))
            .and_then(|()| validate::joint_values("[model] locked", &m.locked));
        model.map_err(crate::ocp::sections::invalid)?;
        self.settings().map(|_| ())
    }

    /// This file with every payload's mass set to `mass` (kg); an error if it has none.
    pub fn with_payload_mass(&self, mass: f64) -> Result<ProblemFile, StudyError> {
        check_payload_mass(mass)?;
        if self.model.payloads.is_empty() {
            return Err(StudyError::NoPayloads { problem: self.path.display().to_string() });
        }
        let mut f = self.clone();
        for p in &mut f.model.payloads {
            p.mass = mass;
        }
        Ok(f)
    }

    /// The `[mpc]` table over [`MpcSettings::default`], checked ([`MpcSettings::validate`]);
    /// a table that does not deserialize is an error naming the file.
    pub fn mpc_settings(&self) -> Result<MpcSettings, Error> {
        let settings: MpcSettings = match &self.mpc {
            None => MpcSettings::default(),
            Some(t) => t
                .clone()
                .try_into()
                .map_err(|e: toml::de::Error| self.format_error(format!("[mpc] table: {e}")))?,
        };
        settings.validate()?;
        Ok(settings)
    }

    /// The `[solver]` table deserialized over [`SqpSettings::default`] (unknown keys are errors).
    pub fn settings(&self) -> Result<SqpSettings, ProblemError> {
        match &self.solver {
            None => Ok(SqpSettings::default()),
            Some(table) => SqpSettings::deserialize(table.clone())
                .map_err(|e| crate::ocp::sections::invalid(format!("[solver]: {e}"))),
        }
    }

    /// Resolves a path of the file: `${RH5V2_DIR}` expansion, then relative to the file's
    /// directory.
    pub fn resolve_path(&self, raw: &str, model_dir: Option<&Path>) -> Result<PathBuf, IoError> {
        let expanded = expand_vars(raw, model_dir)
            .map_err(|reason| IoError::Format { path: self.path.display().to_string(), reason })?;
        let p = PathBuf::from(&expanded);
        let p = if p.is_absolute() || expanded.starts_with("${") { p } else { self.dir.join(p) };
        if raw.contains("${RH5V2_DIR}") && !p.exists() {
            return Err(IoError::File {
                path: p.display().to_string(),
                reason: format!(
                    "no such file; `{raw}` in `{}` uses `${{RH5V2_DIR}}`, the RH5v2 model \
                     directory (../shared/models/rh5v2 by default): give it with `--model-dir DIR` \
                     or the environment variable RH5V2_DIR",
                    self.path.display()
                ),
            });
        }
        Ok(p)
    }

    fn format_error(&self, reason: String) -> Error {
        IoError::Format { path: self.path.display().to_string(), reason }.into()
    }
}

/// The reason of a problem error, for an error message that names the file instead.
fn reason_of(e: ProblemError) -> String {
    match e {
        ProblemError::Invalid { reason } => reason,
    }
}

/// Expands `${RH5V2_DIR}` to `model_dir`; any other `${NAME}`, or `${RH5V2_DIR}` without a
/// model directory, is an error naming it.
pub fn expand_vars(raw: &str, model_dir: Option<&Path>) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = raw;
    while let Some(start) = rest.find("${") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let Some(end) = after.find('}') else {
            return Err(format!("unterminated `${{` in path `{raw}`"));
        };
        let name = &after[..end];
        match (name, model_dir) {
            ("RH5V2_DIR", Some(d)) => out.push_str(&d.display().to_string()),
            ("RH5V2_DIR", None) => {
                return Err(format!(
                    "path `{raw}` uses `${{RH5V2_DIR}}`, but no model directory was given \
                     (ProblemOptions::model_dir; sqp-solve: --model-dir or RH5V2_DIR)"
                ))
            }
            _ => {
                return Err(format!(
                    "path `{raw}` uses `${{{name}}}`; the only variable is `${{RH5V2_DIR}}`"
                ))
            }
        }
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// The model of a problem file's `[model]` table and the files that go with it.
pub struct ResolvedModel {
    /// The full closed-loop model, locks and payloads applied.
    pub model: Model,
    /// The actuator limits file and its path, if any.
    pub limits: Option<(LimitsFile, String)>,
    /// Position limits of independent joints (rad) and their file's path, if a file gives them
    /// (checked against the model by [`LiftProblemBuilder::build`]).
    pub joint_position_limits: Option<(BTreeMap<String, [f64; 2]>, String)>,
}

/// Builds the model of `[model]`: paths resolved, lock patterns expanded over the URDF's
/// movable joints, loops, payloads and gravity; reads the limits files.
pub fn resolve_model(file: &ProblemFile, model_dir: Option<&Path>) -> Result<ResolvedModel, Error> {
    let m = &file.model;
    let urdf = file.resolve_path(&m.urdf, model_dir)?;
    let loops = m.loops.as_ref().map(|l| file.resolve_path(l, model_dir)).transpose()?;
    let tree = crate::model::urdf::load_tree(&urdf)?;
    let mut locked = m.locked.clone();
    for pattern in &m.lock {
        let hits: Vec<&str> = tree
            .joints
            .iter()
            .filter(|j| j.kind != crate::model::tree::TreeJointKind::Fixed)
            .map(|j| j.name.as_str())
            .filter(|n| glob_match(pattern, n))
            .collect();
        if hits.is_empty() {
            return Err(
                file.format_error(format!("[model] lock: `{pattern}` matches no movable joint"))
            );
        }
        for h in hits {
            locked.entry(h.to_string()).or_insert(0.0);
        }
    }
    let description = loops.as_ref().map(crate::model::LoopDescription::from_file).transpose()?;
    let options =
        ModelOptions { locked, payloads: m.payloads.clone(), gravity: m.gravity, keep_loops: true };
    let model = Model::build(tree, description, options)?;
    let limits = match &m.limits {
        Some(l) => {
            let p = file.resolve_path(l, model_dir)?;
            Some((LimitsFile::from_file(&p)?, p.display().to_string()))
        }
        None => None,
    };
    let joint_position_limits = match &m.joint_position_limits {
        Some(l) => {
            let path = file.resolve_path(l, model_dir)?;
            Some((read_joint_position_limits(&path)?, path.display().to_string()))
        }
        None => None,
    };
    Ok(ResolvedModel { model, limits, joint_position_limits })
}

impl LiftProblem {
    /// Resolves a problem file: builds its model ([`resolve_model`]), hands its sections (with
    /// `options`' overrides) to [`LiftProblem::builder`] and builds. Errors of the sections name
    /// the file.
    pub fn from_file(file: &ProblemFile, options: &ProblemOptions) -> Result<Self, Error> {
        Self::builder_from_file(file, options)?.build().map_err(|e| match e {
            Error::Problem(p) => file.format_error(reason_of(p)),
            other => other,
        })
    }

    /// The builder of a problem file (see [`LiftProblem::from_file`]), to change it in code
    /// before building.
    pub fn builder_from_file(
        file: &ProblemFile,
        options: &ProblemOptions,
    ) -> Result<LiftProblemBuilder, Error> {
        let resolved = resolve_model(file, options.model_dir.as_deref())?;
        let abs = |p: &Path| {
            std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf()).display().to_string()
        };
        let origin = Origin {
            // A file parsed from a string has no path on disk.
            problem_file: std::fs::canonicalize(&file.path).ok().map(|p| p.display().to_string()),
            model_dir: options.model_dir.as_deref().map(abs),
        };
        let mut b = LiftProblem::builder(resolved.model).name(&file.name).origin(origin);
        if let Some((limits, source)) = resolved.limits {
            b = b.actuator_limits(limits, &source);
        }
        if let Some((limits, source)) = resolved.joint_position_limits {
            b = b.joint_position_limits(limits, &source);
        }
        b.variant = VariantSection {
            kind: options.variant.unwrap_or(file.variant.kind),
            tree_limits: options.tree_limits.unwrap_or(file.variant.tree_limits),
        };
        b.horizon = file.horizon.clone();
        if let Some(n) = options.intervals {
            b.horizon.intervals = n;
        }
        b.start = file.start.clone();
        b.cost = file.cost.clone();
        b.limits = file.limits.clone();
        b.settings = file.settings().map_err(|e| file.format_error(reason_of(e)))?;
        Ok(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ocp::builder::tests::arm_builder;
    use crate::ocp::ModelSource;

    /// Independent reference: `problems/hybrid_arm_lift.toml` resolved by the file path gives
    /// the same numbers as the same problem written in code.
    #[test]
    fn the_builder_and_the_file_give_the_same_problem() {
        let built = arm_builder().build().unwrap();
        let root = env!("CARGO_MANIFEST_DIR");
        let file = ProblemFile::from_file(format!("{root}/problems/hybrid_arm_lift.toml")).unwrap();
        let file = LiftProblem::from_file(&file, &ProblemOptions::default()).unwrap();
        assert_eq!(built.name(), file.name());
        assert_eq!(built.q0(), file.q0());
        assert_eq!(built.v0(), file.v0());
        assert_eq!(built.bounds(), file.bounds());
        assert_eq!(built.frames(), file.frames());
        assert_eq!(built.control_scale(), file.control_scale());
        assert_eq!(built.posture_factor(), file.posture_factor());
        assert_eq!(built.posture_reference(), file.posture_reference());
        assert_eq!(built.dt(), file.dt());
        // The file's problem also records where it came from.
        let origin = Origin { problem_file: file.source().problem_file.clone(), model_dir: None };
        assert_eq!(&ModelSource { problem_file: None, ..file.source().clone() }, built.source());
        assert!(origin.problem_file.is_some_and(|p| p.ends_with("hybrid_arm_lift.toml")));
        assert_eq!(built.model().inertias(), file.model().inertias());
    }

    #[test]
    fn only_the_model_directory_expands() {
        let d = Path::new("/models/rh5");
        assert_eq!(
            expand_vars("${RH5V2_DIR}/RH5v2.urdf", Some(d)).unwrap(),
            "/models/rh5/RH5v2.urdf"
        );
        let e = expand_vars("${RH5V2_DIR}/RH5v2.urdf", None).unwrap_err();
        assert!(e.contains("RH5V2_DIR") && e.contains("model directory"), "{e}");
        let e = expand_vars("${NO_SUCH_VARIABLE_XYZ}/a.urdf", Some(d)).unwrap_err();
        assert!(e.contains("NO_SUCH_VARIABLE_XYZ"), "{e}");
    }
}
