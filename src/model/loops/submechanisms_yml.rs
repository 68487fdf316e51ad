//! Reader for the robot makers' `submechanisms.yml` (the RH5v2 format, read as it is).
//!
//! Each `loop_constraints` entry names `cut_joint: C`, `predecessor_body`, `successor_body` and
//! `constraint_axes` (6-vectors `[angular; linear]`). The constrained point is the origin of link
//! `C_Link`, which must be one of the two listed bodies; the other body is the reference frame.
//! Only linear axes occur in practice; an angular axis is rejected with an error.
//! `baumgarte_stabilization_parameter` is read and ignored (position-level closure needs none).

use super::{LoopDescription, LoopSpec, SubmechanismSpec};
use crate::model::ModelError;
use nalgebra::Vector3;
use serde::Deserialize;

#[derive(Deserialize)]
struct YmlFile {
    submechanisms: Vec<YmlSubmechanism>,
}

#[derive(Deserialize)]
struct YmlSubmechanism {
    #[serde(default)]
    contextual_name: Option<String>,
    name: String,
    #[serde(default, rename = "type")]
    kind: Option<String>,
    #[serde(default)]
    jointnames: Vec<String>,
    #[serde(default)]
    jointnames_active: Vec<String>,
    #[serde(default)]
    jointnames_independent: Vec<String>,
    #[serde(default)]
    jointnames_spanningtree: Vec<String>,
    #[serde(default)]
    loop_constraints: Vec<YmlLoop>,
}

#[derive(Deserialize)]
struct YmlLoop {
    cut_joint: String,
    predecessor_body: String,
    successor_body: String,
    #[serde(default)]
    constraint_axes: Vec<YmlAxis>,
}

#[derive(Deserialize)]
struct YmlAxis {
    name: String,
    axis: Vec<f64>,
}

/// Parses the text of a `submechanisms.yml`; `source` names the file in errors.
pub(crate) fn parse(text: &str, source: &str) -> Result<LoopDescription, ModelError> {
    let file: YmlFile = serde_saphyr::from_str(text)
        .map_err(|e| ModelError::LoopFile { file: source.into(), reason: e.to_string() })?;
    let mut submechanisms = Vec::with_capacity(file.submechanisms.len());
    for sub in file.submechanisms {
        let name = sub.contextual_name.clone().unwrap_or_else(|| sub.name.clone());
        let mut loops = Vec::with_capacity(sub.loop_constraints.len());
        for l in sub.loop_constraints {
            loops.push(parse_loop(l, &name, source)?);
        }
        submechanisms.push(SubmechanismSpec {
            name,
            kind: sub.kind.unwrap_or_default(),
            joints: sub.jointnames_spanningtree,
            all_joints: sub.jointnames,
            active: sub.jointnames_active,
            independent: sub.jointnames_independent,
            loops,
        });
    }
    Ok(LoopDescription { source: source.into(), submechanisms })
}

fn parse_loop(l: YmlLoop, sub: &str, source: &str) -> Result<LoopSpec, ModelError> {
    let err = |reason: String| ModelError::LoopFile {
        file: source.into(),
        reason: format!("submechanism `{sub}`, loop with cut joint `{}`: {reason}", l.cut_joint),
    };
    let point_link = format!("{}_Link", l.cut_joint);
    let (point_frame, reference_frame) = if l.predecessor_body == point_link {
        (l.predecessor_body.clone(), l.successor_body.clone())
    } else if l.successor_body == point_link {
        (l.successor_body.clone(), l.predecessor_body.clone())
    } else {
        return Err(err(format!(
            "expected one of predecessor_body `{}` / successor_body `{}` to be `{point_link}` \
             (the cut joint's link, whose origin is the constrained point)",
            l.predecessor_body, l.successor_body
        )));
    };
    if l.constraint_axes.is_empty() {
        return Err(err("no constraint_axes".into()));
    }
    let mut axes = Vec::with_capacity(l.constraint_axes.len());
    for a in &l.constraint_axes {
        if a.axis.len() != 6 || a.axis.iter().any(|x| !x.is_finite()) {
            return Err(err(format!(
                "axis `{}`: expected 6 finite numbers [angular; linear], found {:?}",
                a.name, a.axis
            )));
        }
        let angular = Vector3::new(a.axis[0], a.axis[1], a.axis[2]);
        let linear = Vector3::new(a.axis[3], a.axis[4], a.axis[5]);
        if angular.norm() > 0.0 {
            return Err(err(format!(
                "axis `{}` is rotational ({:?}); only translational loop constraints are \
                 supported",
                a.name, a.axis
            )));
        }
        let n = linear.norm();
        if n == 0.0 {
            return Err(err(format!("axis `{}` is zero", a.name)));
        }
        axes.push((a.name.clone(), linear / n));
    }
    Ok(LoopSpec {
        name: l.cut_joint.clone(),
        cut_joint: Some(l.cut_joint),
        point_frame,
        point_offset: Vector3::zeros(),
        reference_frame,
        axes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = r#"
submechanisms:
- contextual_name: left_elbow_joint
  jointnames: [ALElbow, ALElbowB11, ALElbowAct]
  jointnames_active: [ALElbowAct]
  jointnames_independent: [ALElbow]
  jointnames_spanningtree: [ALElbow, ALElbowB11, ALElbowAct]
  name: lambda_mechanism
  type: "NUMERICAL"
  loop_constraints:
  - cut_joint: "ALElbowAct"
    predecessor_body: "ALElbow_Link"
    successor_body: "ALElbowAct_Link"
    constraint_axes:
    - name: "loopTY"
      axis: [0.,0.,0.,0.,1.,0.]
      baumgarte_stabilization_parameter: 0.01
"#;

    #[test]
    fn point_is_the_cut_joint_link_and_reference_the_other_body() {
        let d = parse(SAMPLE, "sample.yml").unwrap();
        let l = &d.submechanisms[0].loops[0];
        assert_eq!(d.submechanisms[0].name, "left_elbow_joint");
        assert_eq!(l.point_frame, "ALElbowAct_Link");
        assert_eq!(l.reference_frame, "ALElbow_Link");
        assert_eq!(l.axes[0].1, Vector3::y());
        assert_eq!(l.axes[0].0, "loopTY");
    }

    #[test]
    fn rotational_axes_are_rejected_with_the_loop_named() {
        let text = SAMPLE.replace("[0.,0.,0.,0.,1.,0.]", "[1.,0.,0.,0.,0.,0.]");
        let e = parse(&text, "sample.yml").unwrap_err().to_string();
        assert!(e.contains("ALElbowAct") && e.contains("rotational"), "{e}");
    }

    #[test]
    fn a_cut_joint_whose_link_is_not_listed_is_an_error() {
        let text = SAMPLE.replace("successor_body: \"ALElbowAct_Link\"", "successor_body: \"X\"");
        let e = parse(&text, "sample.yml").unwrap_err().to_string();
        assert!(e.contains("ALElbowAct_Link") && e.contains("sample.yml"), "{e}");
    }
}
