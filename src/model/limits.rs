//! Actuator limits and tree-abstraction limit sets, read from a TOML file.
//!
//! The entry point here is [`LimitsFile::from_file`]; [`LimitsFile::resolve`] checks the names
//! against a model and gives [`ActuatorLimits`].
//!
//! ```toml
//! # Linear actuators: actuator length = joint value + offset (m).
//! [[linear]]
//! joints = ["ALElbowAct", "ARElbowAct"]
//! offset = 0.29542
//! stroke = [0.1738, 0.29542]   # actuator length range (m)
//! force = 921.0                # max |force| (N)
//! speed = 0.266                # max |speed| (m/s)
//!
//! # Serial motors (revolute actuated joints).
//! [[motor]]
//! joints = ["ALShoulder1", "BodyYaw"]
//! effort = 400.0               # max |torque| (N m)
//! speed = 3.1415926            # max |speed| (rad/s), optional
//!
//! # Joint-space limits of the tree abstraction (paper's Table II): on independent joints,
//! # torque and speed as [lower, upper] bounds of the configuration-dependent range; the limit
//! # sets `lower`, `upper` and `middle` (their mean) are built from them.
//! [[tree]]
//! joints = ["ALElbow", "ARElbow"]
//! range_deg = [-105.0, 0.0]    # or `range` in rad (URDF sign convention)
//! torque = [18.98, 67.96]      # N m
//! speed_deg = [177.0, 633.0]   # or `speed` in rad/s
//! ```

use super::{Model, ModelError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A group of linear actuators sharing their limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearGroup {
    /// Prismatic actuated joints.
    pub joints: Vec<String>,
    /// Actuator length minus joint value (m).
    #[serde(default)]
    pub offset: f64,
    /// Actuator length range `[min, max]` (m).
    pub stroke: [f64; 2],
    /// Maximum |force| (N).
    pub force: f64,
    /// Maximum |speed| (m/s).
    pub speed: f64,
}

/// A group of serial motors sharing their limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorGroup {
    /// Actuated revolute joints.
    pub joints: Vec<String>,
    /// Maximum |torque| (N m).
    pub effort: f64,
    /// Maximum |speed| (rad/s). Default: the URDF's velocity limit.
    #[serde(default)]
    pub speed: Option<f64>,
}

/// Tree-abstraction limits of a group of independent joints (Table II style).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TreeGroup {
    /// Independent joints.
    pub joints: Vec<String>,
    /// Position range (rad), URDF sign convention.
    #[serde(default)]
    pub range: Option<[f64; 2]>,
    /// Position range (deg), URDF sign convention.
    #[serde(default)]
    pub range_deg: Option<[f64; 2]>,
    /// Torque capacity `[lower, upper]` over the range of motion (N m).
    pub torque: [f64; 2],
    /// Speed capacity `[lower, upper]` (rad/s).
    #[serde(default)]
    pub speed: Option<[f64; 2]>,
    /// Speed capacity `[lower, upper]` (deg/s).
    #[serde(default)]
    pub speed_deg: Option<[f64; 2]>,
}

/// The limits file.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsFile {
    /// Linear actuators.
    #[serde(default)]
    pub linear: Vec<LinearGroup>,
    /// Serial motors.
    #[serde(default)]
    pub motor: Vec<MotorGroup>,
    /// Tree-abstraction limits.
    #[serde(default)]
    pub tree: Vec<TreeGroup>,
}

/// Limits of one actuated joint, resolved against a model.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorLimit {
    /// Joint index.
    pub joint: usize,
    /// True for a linear actuator (prismatic), false for a motor.
    pub linear: bool,
    /// Actuator position minus joint value (m; 0 for motors).
    pub offset: f64,
    /// Actuator position range (m or rad): stroke for linear actuators, the URDF position limits
    /// of motors.
    pub position: [f64; 2],
    /// Maximum |effort| (N or N m).
    pub effort: f64,
    /// Maximum |speed| (m/s or rad/s).
    pub speed: f64,
}

/// Tree-abstraction limits of one independent joint (`[lower, upper]` capacities).
#[derive(Clone, Debug, PartialEq)]
pub struct TreeJointLimit {
    /// Joint index.
    pub joint: usize,
    /// Position range (rad), if given.
    pub range: Option<[f64; 2]>,
    /// Torque capacity `[lower, upper]` (N m).
    pub torque: [f64; 2],
    /// Speed capacity `[lower, upper]` (rad/s).
    pub speed: [f64; 2],
}

/// Limits resolved against a model.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ActuatorLimits {
    /// One entry per actuated joint listed in the file.
    pub actuators: Vec<ActuatorLimit>,
    /// One entry per independent joint listed under `[[tree]]`.
    pub tree: Vec<TreeJointLimit>,
}

/// Which joint-space limits the tree abstraction uses (the paper's three cases).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TreeLimitSet {
    /// The lowest torque and speed capacity over the range of motion (conservative).
    Lower,
    /// The mean of lower and upper.
    Middle,
    /// The highest capacity (ambitious: not executable everywhere).
    Upper,
}

impl TreeJointLimit {
    /// `(torque, speed)` of a limit set (N m, rad/s).
    pub fn capacity(&self, set: TreeLimitSet) -> (f64, f64) {
        match set {
            TreeLimitSet::Lower => (self.torque[0], self.speed[0]),
            TreeLimitSet::Upper => (self.torque[1], self.speed[1]),
            TreeLimitSet::Middle => {
                (0.5 * (self.torque[0] + self.torque[1]), 0.5 * (self.speed[0] + self.speed[1]))
            }
        }
    }
}

impl ActuatorLimits {
    /// The limit of actuated joint `joint`, if listed.
    pub fn actuator(&self, joint: usize) -> Option<&ActuatorLimit> {
        self.actuators.iter().find(|a| a.joint == joint)
    }

    /// The tree-abstraction limit of independent joint `joint`, if listed.
    pub fn tree_joint(&self, joint: usize) -> Option<&TreeJointLimit> {
        self.tree.iter().find(|a| a.joint == joint)
    }
}

impl LimitsFile {
    /// Reads a limits file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ModelError::Io { path: source.clone(), reason: e.to_string() })?;
        Self::from_str_named(&text, &source)
    }

    /// Parses limits from TOML text; `source` names it in errors.
    pub fn from_str_named(text: &str, source: &str) -> Result<Self, ModelError> {
        toml::from_str(text)
            .map_err(|e| ModelError::LimitsFile { file: source.into(), reason: e.to_string() })
    }

    /// Resolves joint names against `model`, checking that linear actuators are prismatic
    /// actuated joints, motors are actuated joints, tree joints are independent, and every
    /// number is finite and positive where it must be. `source` names the file in errors.
    pub fn resolve(&self, model: &Model, source: &str) -> Result<ActuatorLimits, ModelError> {
        let src = Source(source);
        let mut out = ActuatorLimits::default();
        for g in &self.linear {
            out.actuators.extend(g.resolve(model, src)?);
        }
        for g in &self.motor {
            out.actuators.extend(g.resolve(model, src)?);
        }
        for g in &self.tree {
            out.tree.extend(g.resolve(model, src)?);
        }
        let mut seen = std::collections::HashSet::new();
        for a in &out.actuators {
            if !seen.insert(a.joint) {
                return Err(
                    src.err(format!("joint `{}` is listed twice", model.joints()[a.joint].name))
                );
            }
        }
        Ok(out)
    }
}

/// The name of a limits file, for its errors.
#[derive(Clone, Copy)]
struct Source<'a>(&'a str);

impl Source<'_> {
    fn err(self, reason: String) -> ModelError {
        ModelError::LimitsFile { file: self.0.into(), reason }
    }

    /// `x` must be finite and > 0.
    fn positive(self, what: &str, x: f64) -> Result<(), ModelError> {
        if x.is_finite() && x > 0.0 {
            Ok(())
        } else {
            Err(self.err(format!("{what} must be a positive number, found {x}")))
        }
    }
}

impl LinearGroup {
    /// The group's actuators: prismatic active joints of a closed loop, with a positive force
    /// and speed and a finite stroke.
    fn resolve(&self, model: &Model, src: Source) -> Result<Vec<ActuatorLimit>, ModelError> {
        src.positive("linear actuator force", self.force)?;
        src.positive("linear actuator speed", self.speed)?;
        let [lo, hi] = self.stroke;
        if !(lo.is_finite() && hi.is_finite() && lo < hi && self.offset.is_finite()) {
            return Err(src.err(format!("bad stroke {:?} or offset {}", self.stroke, self.offset)));
        }
        let mut out = Vec::with_capacity(self.joints.len());
        for name in &self.joints {
            let j = model.joint_index(name)?;
            if model.joints()[j].kind != super::JointKind::Prismatic {
                return Err(src.err(format!("linear actuator `{name}` is not a prismatic joint")));
            }
            if !model.active_joints().contains(&j) {
                return Err(src.err(format!("linear actuator `{name}` is not an active joint")));
            }
            if !in_closed_loop(model, j) {
                let loops = match model.loop_description() {
                    Some(d) => format!("the loop file `{}`", d.source),
                    None => "the model (no loop file given)".to_string(),
                };
                return Err(src.err(format!(
                    "linear actuator `{name}` is in no closed loop of {loops}: a linear \
                     actuator drives a joint through a loop, and without one it would be a \
                     free slide; is the loop file empty, truncated or missing its \
                     submechanism?"
                )));
            }
            out.push(ActuatorLimit {
                joint: j,
                linear: true,
                offset: self.offset,
                position: self.stroke,
                effort: self.force,
                speed: self.speed,
            });
        }
        Ok(out)
    }
}

impl MotorGroup {
    /// The group's motors: active joints with a positive effort and speed (the URDF's velocity
    /// limit unless given); their position range is the URDF's.
    fn resolve(&self, model: &Model, src: Source) -> Result<Vec<ActuatorLimit>, ModelError> {
        src.positive("motor effort", self.effort)?;
        let mut out = Vec::with_capacity(self.joints.len());
        for name in &self.joints {
            let j = model.joint_index(name)?;
            if !model.active_joints().contains(&j) {
                return Err(src.err(format!("motor `{name}` is not an active joint")));
            }
            let lim = model.joints()[j].limits;
            let speed = self.speed.unwrap_or(lim.velocity);
            src.positive(&format!("speed of motor `{name}`"), speed)?;
            out.push(ActuatorLimit {
                joint: j,
                linear: false,
                offset: 0.0,
                position: [lim.lower, lim.upper],
                effort: self.effort,
                speed,
            });
        }
        Ok(out)
    }
}

impl TreeGroup {
    /// The group's range (rad) and speed capacity (rad/s), each given in exactly one unit, and
    /// checked: positive capacities, upper not below lower, a finite increasing range.
    fn range_and_speed(&self, src: Source) -> Result<(Option<[f64; 2]>, [f64; 2]), ModelError> {
        let range = match (self.range, self.range_deg) {
            (Some(r), None) => Some(r),
            (None, Some(d)) => Some([d[0].to_radians(), d[1].to_radians()]),
            (None, None) => None,
            (Some(_), Some(_)) => {
                return Err(src.err("give `range` or `range_deg`, not both".into()))
            }
        };
        let speed = match (self.speed, self.speed_deg) {
            (Some(s), None) => s,
            (None, Some(d)) => [d[0].to_radians(), d[1].to_radians()],
            _ => {
                return Err(src.err(format!(
                    "tree group {:?}: give exactly one of `speed` (rad/s) or `speed_deg`",
                    self.joints
                )))
            }
        };
        src.positive("tree torque (lower)", self.torque[0])?;
        src.positive("tree speed (lower)", speed[0])?;
        src.positive("tree torque (upper)", self.torque[1])?;
        src.positive("tree speed (upper)", speed[1])?;
        if self.torque[1] < self.torque[0] || speed[1] < speed[0] {
            return Err(src.err(format!("tree group {:?}: upper below lower", self.joints)));
        }
        if let Some(r) = range {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]) {
                return Err(src.err(format!(
                    "tree group {:?}: range [{}, {}] rad must be two finite numbers, lower \
                     below upper",
                    self.joints, r[0], r[1]
                )));
            }
        }
        Ok((range, speed))
    }

    /// The group's joints: independent joints whose URDF limits overlap the range.
    fn resolve(&self, model: &Model, src: Source) -> Result<Vec<TreeJointLimit>, ModelError> {
        let (range, speed) = self.range_and_speed(src)?;
        let mut out = Vec::with_capacity(self.joints.len());
        for name in &self.joints {
            let j = model.joint_index(name)?;
            if !model.independent_joints().contains(&j) {
                return Err(src.err(format!("tree limits name `{name}`, not an independent joint")));
            }
            let urdf = model.joints()[j].limits;
            if let Some(r) = range.filter(|r| r[1] < urdf.lower || r[0] > urdf.upper) {
                return Err(src.err(format!(
                    "tree range [{}, {}] rad of `{name}` does not overlap its URDF limits \
                     [{}, {}] rad",
                    r[0], r[1], urdf.lower, urdf.upper
                )));
            }
            out.push(TreeJointLimit { joint: j, range, torque: self.torque, speed });
        }
        Ok(out)
    }
}

/// Whether joint `j` belongs to a submechanism with at least one loop closure.
fn in_closed_loop(model: &Model, j: usize) -> bool {
    model.submechanisms().iter().any(|s| s.joints.contains(&j) && !s.loops.is_empty())
}

#[derive(Deserialize)]
struct JointLimitsYml {
    limits: JointLimitsYmlBody,
}

#[derive(Deserialize)]
struct JointLimitsYmlBody {
    names: Vec<String>,
    elements: Vec<JointLimitsYmlElement>,
}

#[derive(Deserialize)]
struct JointLimitsYmlElement {
    max: JointLimitsYmlBound,
    min: JointLimitsYmlBound,
}

#[derive(Deserialize)]
struct JointLimitsYmlBound {
    position: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointLimitsToml {
    positions: std::collections::BTreeMap<String, [f64; 2]>,
}

/// Checks that every joint named by joint position limits (read from `file` by
/// [`read_joint_position_limits`]) is a movable joint of `model`'s URDF (locked joints count: a
/// shared limits file may name them).
pub fn check_joint_position_limits(
    limits: &std::collections::BTreeMap<String, [f64; 2]>,
    model: &Model,
    file: &str,
) -> Result<(), ModelError> {
    let tree = model.tree();
    for name in limits.keys() {
        let movable = tree
            .joint_index(name)
            .is_some_and(|j| tree.joints[j].kind != super::tree::TreeJointKind::Fixed);
        if !movable {
            return Err(ModelError::LimitsFile {
                file: file.into(),
                reason: format!(
                    "joint position limits name `{name}`, which is not a movable joint of the \
                     URDF `{}`",
                    tree.source
                ),
            });
        }
    }
    Ok(())
}

/// Reads joint position limits `{joint: [lower, upper]}` (rad or m): the makers'
/// `joint_limits.yml` (`limits.names` with `limits.elements[i].min/max.position`) or a TOML file
/// with a `[positions]` table `NAME = [lower, upper]`.
pub fn read_joint_position_limits(
    path: impl AsRef<Path>,
) -> Result<std::collections::BTreeMap<String, [f64; 2]>, ModelError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| ModelError::Io { path: file.clone(), reason: e.to_string() })?;
    let err = |reason: String| ModelError::LimitsFile { file: file.clone(), reason };
    let out = if path.extension().and_then(|e| e.to_str()) == Some("toml") {
        toml::from_str::<JointLimitsToml>(&text).map_err(|e| err(e.to_string()))?.positions
    } else {
        let y: JointLimitsYml = serde_saphyr::from_str(&text).map_err(|e| err(e.to_string()))?;
        if y.limits.names.len() != y.limits.elements.len() {
            return Err(err(format!(
                "{} names but {} elements",
                y.limits.names.len(),
                y.limits.elements.len()
            )));
        }
        y.limits
            .names
            .into_iter()
            .zip(y.limits.elements)
            .map(|(n, e)| (n, [e.min.position, e.max.position]))
            .collect()
    };
    for (name, r) in &out {
        if !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]) {
            return Err(err(format!("joint `{name}`: bad range {r:?}")));
        }
    }
    Ok(out)
}
