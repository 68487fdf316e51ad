//! Reader for our own loop-description format (TOML), used by the models in `models/`.
//!
//! ```toml
//! [[submechanism]]
//! name = "elbow"                      # unique
//! type = "RRPR"                       # free text
//! joints = ["elbow", "act_base", "act_slide"]
//! active = ["act_slide"]
//! independent = ["elbow"]
//!
//! [[submechanism.loop]]
//! name = "elbow_rod_end"              # unique in the model
//! point_frame = "act_rod"             # link whose origin (+ point_offset) is the point
//! point_offset = [0.0, 0.0, 0.0]      # optional, metres, in point_frame
//! reference_frame = "forearm"         # link in whose frame the point is held fixed
//! axes = ["x", "z"]                   # "x" | "y" | "z" | [ax, ay, az], in reference_frame
//! ```
//!
//! Unknown keys are errors. Constraint rows are named `<loop>/<axis>`, with `a0`, `a1`, ... for
//! axes given as vectors.

use super::{named_axis, LoopDescription, LoopSpec, SubmechanismSpec};
use crate::model::ModelError;
use nalgebra::Vector3;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlFile {
    #[serde(default)]
    submechanism: Vec<TomlSubmechanism>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlSubmechanism {
    name: String,
    #[serde(default, rename = "type")]
    kind: String,
    #[serde(default)]
    joints: Vec<String>,
    #[serde(default)]
    active: Vec<String>,
    #[serde(default)]
    independent: Vec<String>,
    #[serde(default, rename = "loop")]
    loops: Vec<TomlLoop>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlLoop {
    name: String,
    point_frame: String,
    #[serde(default)]
    point_offset: [f64; 3],
    reference_frame: String,
    axes: Vec<TomlAxis>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum TomlAxis {
    Named(String),
    Vector([f64; 3]),
}

/// Parses the text of a TOML loop description; `source` names the file in errors.
pub(crate) fn parse(text: &str, source: &str) -> Result<LoopDescription, ModelError> {
    let file: TomlFile = toml::from_str(text)
        .map_err(|e| ModelError::LoopFile { file: source.into(), reason: e.to_string() })?;
    let mut submechanisms = Vec::with_capacity(file.submechanism.len());
    for sub in file.submechanism {
        let mut loops = Vec::with_capacity(sub.loops.len());
        for l in sub.loops {
            let err = |reason: String| ModelError::LoopFile {
                file: source.into(),
                reason: format!("submechanism `{}`, loop `{}`: {reason}", sub.name, l.name),
            };
            if l.axes.is_empty() {
                return Err(err("no axes".into()));
            }
            let mut axes = Vec::with_capacity(l.axes.len());
            for (i, a) in l.axes.iter().enumerate() {
                match a {
                    TomlAxis::Named(n) => match named_axis(n) {
                        Some(v) => axes.push((n.clone(), v)),
                        None => {
                            return Err(err(format!(
                                "axis `{n}`: expected \"x\", \"y\", \"z\" or a 3-vector"
                            )))
                        }
                    },
                    TomlAxis::Vector(v) => {
                        let v = Vector3::from(*v);
                        let n = v.norm();
                        if !(n.is_finite() && n > 0.0) {
                            return Err(err(format!("axis {i} {v:?} is not a nonzero vector")));
                        }
                        axes.push((format!("a{i}"), v / n));
                    }
                }
            }
            if l.point_offset.iter().any(|x| !x.is_finite()) {
                return Err(err(format!("point_offset {:?} is not finite", l.point_offset)));
            }
            loops.push(LoopSpec {
                name: l.name.clone(),
                cut_joint: None,
                point_frame: l.point_frame,
                point_offset: Vector3::from(l.point_offset),
                reference_frame: l.reference_frame,
                axes,
            });
        }
        submechanisms.push(SubmechanismSpec {
            name: sub.name,
            kind: sub.kind,
            all_joints: sub.joints.clone(),
            joints: sub.joints,
            active: sub.active,
            independent: sub.independent,
            loops,
        });
    }
    Ok(LoopDescription { source: source.into(), submechanisms })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = r#"
[[submechanism]]
name = "elbow"
type = "RRPR"
joints = ["elbow", "act_base", "act_slide"]
active = ["act_slide"]
independent = ["elbow"]

[[submechanism.loop]]
name = "rod_end"
point_frame = "rod"
reference_frame = "forearm"
axes = ["x", [0.0, 0.0, 2.0]]
"#;

    #[test]
    fn parses_named_and_vector_axes() {
        let d = parse(SAMPLE, "s.toml").unwrap();
        let l = &d.submechanisms[0].loops[0];
        assert_eq!(l.axes[0], ("x".to_string(), Vector3::x()));
        assert_eq!(l.axes[1], ("a1".to_string(), Vector3::z()));
        assert_eq!(d.submechanisms[0].active, vec!["act_slide".to_string()]);
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let text = SAMPLE.replace("type = \"RRPR\"", "typo = \"RRPR\"");
        let e = parse(&text, "s.toml").unwrap_err().to_string();
        assert!(e.contains("typo") && e.contains("s.toml"), "{e}");
    }
}
