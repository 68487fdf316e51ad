//! The TOML problem file of `sqp-solve solve` (format documented in the README and the
//! [`crate::ocp`] module).
//!
//! The entry point here is [`ProblemFile::from_file`]. Paths in the file are relative to the file;
//! `${NAME}` expands to the environment variable `NAME`, except `${RH5V2_DIR}`, which defaults to
//! the `--model-dir` option or `../shared/models/rh5v2` (relative to the current directory).

use super::IoError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `[model]`: which robot, with which locks and payloads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// URDF spanning tree.
    pub urdf: String,
    /// Loop description (`submechanisms.yml` or our TOML); none for a serial robot.
    #[serde(default)]
    pub loops: Option<String>,
    /// Gravity in the base frame (m/s²). Default `[0, 0, -9.81]`.
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// Joint names or shell-style patterns (`*`, `?`) of joints locked at 0.
    #[serde(default)]
    pub lock: Vec<String>,
    /// Joints locked at given values (rad or m).
    #[serde(default)]
    pub locked: BTreeMap<String, f64>,
    /// Payloads rigidly attached to frames.
    #[serde(default)]
    pub payloads: Vec<crate::model::Payload>,
    /// Actuator limits file (see [`crate::model::LimitsFile`]).
    #[serde(default)]
    pub limits: Option<String>,
    /// Position limits of independent joints: the makers' `joint_limits.yml`; default the URDF's.
    #[serde(default)]
    pub joint_position_limits: Option<String>,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// Which model the problem is solved on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum VariantKind {
    /// The full closed-loop model with actuator limits.
    #[default]
    Full,
    /// The tree abstraction with joint-space limits.
    Tree,
}

/// `[variant]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSection {
    /// `full` (default) or `tree`.
    #[serde(default)]
    pub kind: VariantKind,
    /// Tree limit set: `lower`, `middle` or `upper` (default).
    #[serde(default = "default_tree_limits")]
    pub tree_limits: crate::model::TreeLimitSet,
}

fn default_tree_limits() -> crate::model::TreeLimitSet {
    crate::model::TreeLimitSet::Upper
}

impl Default for VariantSection {
    fn default() -> Self {
        Self { kind: VariantKind::Full, tree_limits: default_tree_limits() }
    }
}

/// How the dynamics are discretised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum TranscriptionKind {
    /// Semi-implicit Euler multiple shooting: `v⁺ = v + dt a`, `q⁺ = q + dt v⁺`.
    #[default]
    Euler,
}

/// `[horizon]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HorizonSection {
    /// Duration T (s).
    pub duration: f64,
    /// Number of intervals N (dt = T / N).
    pub intervals: usize,
    /// Discretisation (default `euler`).
    #[serde(default)]
    pub transcription: TranscriptionKind,
}

/// `[start]`: the initial state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StartSection {
    /// Independent joint values (rad or m); others 0.
    #[serde(default)]
    pub independent: BTreeMap<String, f64>,
    /// Independent joint velocities; default zero.
    #[serde(default)]
    pub velocity: BTreeMap<String, f64>,
}

/// One `[[cost.frame]]` table: track a frame's position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameCost {
    /// Frame (URDF link) name.
    pub frame: String,
    /// Target position in the base frame (m).
    pub target: [f64; 3],
    /// Running weight (multiplied by dt).
    #[serde(default)]
    pub running: f64,
    /// Terminal weight.
    #[serde(default)]
    pub terminal: f64,
}

/// `[cost.control]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlCost {
    /// Running weight (multiplied by dt). Default 0.
    #[serde(default)]
    pub weight: f64,
    /// Residual scale W of linear actuators (per N). Default 1.
    #[serde(default = "one")]
    pub linear_scale: f64,
    /// Residual scale W of motors (per N m). Default 1.
    #[serde(default = "one")]
    pub motor_scale: f64,
    /// Residual scale W of tree-variant torques. Default 1.
    #[serde(default = "one")]
    pub tree_scale: f64,
    /// Per-actuator overrides (names or patterns).
    #[serde(default)]
    pub scales: BTreeMap<String, f64>,
}

fn one() -> f64 {
    1.0
}

impl Default for ControlCost {
    fn default() -> Self {
        Self {
            weight: 0.0,
            linear_scale: 1.0,
            motor_scale: 1.0,
            tree_scale: 1.0,
            scales: BTreeMap::new(),
        }
    }
}

/// `[cost.posture]`: independent joints toward their start values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PostureCost {
    /// Running weight (multiplied by dt).
    #[serde(default)]
    pub running: f64,
    /// Terminal weight.
    #[serde(default)]
    pub terminal: f64,
    /// Per-joint weight factors on the squared residual (names or patterns); default 1.
    #[serde(default)]
    pub factors: BTreeMap<String, f64>,
}

/// `[cost.velocity]`: independent joint velocities toward zero.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct VelocityCost {
    /// Running weight (multiplied by dt).
    #[serde(default)]
    pub running: f64,
    /// Terminal weight.
    #[serde(default)]
    pub terminal: f64,
}

/// `[cost]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CostSection {
    /// Frame tracking terms.
    #[serde(default)]
    pub frame: Vec<FrameCost>,
    /// Control regularisation.
    #[serde(default)]
    pub control: ControlCost,
    /// Posture regularisation.
    #[serde(default)]
    pub posture: PostureCost,
    /// Velocity regularisation.
    #[serde(default)]
    pub velocity: VelocityCost,
}

/// `[limits]`: which hard bounds apply.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsSection {
    /// Full: linear actuator length within its stroke. Default true.
    pub stroke: bool,
    /// Full: |speed| of linear actuators. Default true.
    pub actuator_speed: bool,
    /// Full: |force| of linear actuators. Default true.
    pub actuator_force: bool,
    /// Full: |torque| of motors. Default true.
    pub motor_effort: bool,
    /// Full: |speed| of motors. Default false.
    pub motor_speed: bool,
    /// Full: serial independent joints within their position limits. Default true.
    pub serial_positions: bool,
    /// Tree: independent joints within position limits ∩ the limits file's ranges. Default true.
    pub tree_positions: bool,
    /// Tree: |torque| bound of joints with neither tree limits nor a motor (N m; a serial motor
    /// keeps its effort limit). Default 400.
    pub tree_default_torque: f64,
    /// Tree: |speed| bound of joints without tree limits (rad/s; a serial motor's own speed limit
    /// when `motor_speed`). Default 3.14.
    pub tree_default_speed: f64,
}

impl Default for LimitsSection {
    #[allow(clippy::approx_constant)] // 3.14 rad/s is the task's figure, not π
    fn default() -> Self {
        Self {
            stroke: true,
            actuator_speed: true,
            actuator_force: true,
            motor_effort: true,
            motor_speed: false,
            serial_positions: true,
            tree_positions: true,
            tree_default_torque: 400.0,
            tree_default_speed: 3.14,
        }
    }
}

/// A whole problem file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    /// Solver settings (a partial `[solver]` table of SQP settings).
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

impl ProblemFile {
    /// Reads and checks a problem file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, IoError> {
        let path = path.as_ref();
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| IoError::File { path: p.clone(), reason: e.to_string() })?;
        let mut file: ProblemFile = toml::from_str(&text)
            .map_err(|e| IoError::Format { path: p.clone(), reason: e.to_string() })?;
        file.path = path.to_path_buf();
        file.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        file.check().map_err(|reason| IoError::Format { path: p, reason })?;
        Ok(file)
    }

    fn check(&self) -> Result<(), String> {
        let h = &self.horizon;
        if !(h.duration.is_finite() && h.duration > 0.0) {
            return Err(format!("[horizon] duration must be > 0 s, found {}", h.duration));
        }
        if h.intervals == 0 {
            return Err("[horizon] intervals must be >= 1".into());
        }
        let finite = |what: &str, x: f64| {
            if x.is_finite() && x >= 0.0 {
                Ok(())
            } else {
                Err(format!("{what} must be a finite number >= 0, found {x}"))
            }
        };
        for f in &self.cost.frame {
            finite(&format!("[[cost.frame]] `{}` running", f.frame), f.running)?;
            finite(&format!("[[cost.frame]] `{}` terminal", f.frame), f.terminal)?;
            if f.target.iter().any(|x| !x.is_finite()) {
                return Err(format!(
                    "[[cost.frame]] `{}` target {:?} is not finite",
                    f.frame, f.target
                ));
            }
        }
        let c = &self.cost;
        finite("[cost.control] weight", c.control.weight)?;
        finite("[cost.posture] running", c.posture.running)?;
        finite("[cost.posture] terminal", c.posture.terminal)?;
        finite("[cost.velocity] running", c.velocity.running)?;
        finite("[cost.velocity] terminal", c.velocity.terminal)?;
        use crate::ocp::validate;
        validate::control_scales(
            c.control.linear_scale,
            c.control.motor_scale,
            c.control.tree_scale,
        )?;
        validate::tree_defaults(self.limits.tree_default_torque, self.limits.tree_default_speed)?;
        validate::gravity(&self.model.gravity)?;
        validate::payloads(&self.model.payloads)?;
        validate::joint_values("[model] locked", &self.model.locked)?;
        validate::joint_values("[start] independent", &self.start.independent)?;
        validate::joint_values("[start] velocity", &self.start.velocity)?;
        Ok(())
    }

    /// Resolves a path of the file: `${VAR}` expansion, then relative to the file's directory.
    /// `model_dir` replaces `${RH5V2_DIR}` when given.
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
}

/// Expands `${NAME}` with environment variables; `${RH5V2_DIR}` defaults to `model_dir`, then the
/// environment, then `../shared/models/rh5v2` (relative to the current directory, made absolute).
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
        let value = if name == "RH5V2_DIR" {
            match (model_dir, std::env::var(name)) {
                (Some(d), _) => d.display().to_string(),
                (None, Ok(v)) => v,
                (None, Err(_)) => std::env::current_dir()
                    .map(|c| c.join("../shared/models/rh5v2").display().to_string())
                    .unwrap_or_else(|_| "../shared/models/rh5v2".into()),
            }
        } else {
            std::env::var(name).map_err(|_| {
                format!("path `{raw}` uses `${{{name}}}`, but the environment variable {name} is not set")
            })?
        };
        out.push_str(&value);
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Shell-style pattern match with `*` (any run) and `?` (one character).
pub fn glob_match(pattern: &str, name: &str) -> bool {
    fn rec(p: &[u8], n: &[u8]) -> bool {
        match (p.first(), n.first()) {
            (None, None) => true,
            (Some(b'*'), _) => rec(&p[1..], n) || (!n.is_empty() && rec(p, &n[1..])),
            (Some(b'?'), Some(_)) => rec(&p[1..], &n[1..]),
            (Some(a), Some(b)) if a == b => rec(&p[1..], &n[1..]),
            _ => false,
        }
    }
    rec(pattern.as_bytes(), name.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glob_patterns() {
        assert!(glob_match("Head*", "HeadActC"));
        assert!(glob_match("Body*", "BodyPitch"));
        assert!(!glob_match("Body*", "ALBody"));
        assert!(glob_match("A?Elbow", "ALElbow"));
        assert!(glob_match("exact", "exact"));
        assert!(!glob_match("exact", "exactly"));
    }

    #[test]
    fn variables_expand_and_unknown_ones_are_errors() {
        let d = Path::new("/models/rh5");
        assert_eq!(
            expand_vars("${RH5V2_DIR}/RH5v2.urdf", Some(d)).unwrap(),
            "/models/rh5/RH5v2.urdf"
        );
        let e = expand_vars("${NO_SUCH_VARIABLE_XYZ}/a.urdf", None).unwrap_err();
        assert!(e.contains("NO_SUCH_VARIABLE_XYZ"), "{e}");
    }
}
