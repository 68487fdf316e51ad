//! URDF loading through `urdf-rs`.
//!
//! The entry point here is [`load_tree`] (or [`crate::model::Model::from_urdf`]).
//!
//! Supported: `revolute`, `continuous` (one coordinate, the angle; no position limits), `prismatic`
//! and `fixed` joints; link inertials. Limitations (fields ignored or rejected):
//! - `mimic` tags are rejected with an error naming the joint;
//! - `floating`, `planar` and `spherical` joints are rejected;
//! - visuals, collisions, materials, `dynamics` (damping, friction), `safety_controller` and
//!   `calibration` are ignored;
//! - a revolute or prismatic joint whose `<limit>` has `lower == upper` is read as having no
//!   position limit (URDF 1.0 gives 0, 0 when the limit is omitted).

use super::tree::{JointLimits, KinematicTree, TreeJoint, TreeJointKind, TreeLink};
use super::ModelError;
use crate::spatial::{Inertia, Se3};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

/// Reads a URDF file into a [`KinematicTree`], returning the raw `urdf_rs::Robot` as well.
pub fn load_tree_with_robot(
    path: impl AsRef<Path>,
) -> Result<(KinematicTree, urdf_rs::Robot), ModelError> {
    let path = path.as_ref();
    let source = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| ModelError::Io { path: source.clone(), reason: e.to_string() })?;
    tree_from_str(&text, &source)
}

/// Reads a URDF file into a [`KinematicTree`].
pub fn load_tree(path: impl AsRef<Path>) -> Result<KinematicTree, ModelError> {
    load_tree_with_robot(path).map(|(t, _)| t)
}

/// Parses URDF text; `source` names it in errors.
pub fn tree_from_str(
    text: &str,
    source: &str,
) -> Result<(KinematicTree, urdf_rs::Robot), ModelError> {
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| ModelError::Urdf { file: source.into(), reason: e.to_string() })?;
    let tree = tree_from_robot(&robot, source)?;
    Ok((tree, robot))
}

fn tree_from_robot(robot: &urdf_rs::Robot, source: &str) -> Result<KinematicTree, ModelError> {
    let mut links = Vec::with_capacity(robot.links.len());
    for l in &robot.links {
        if links.iter().any(|x: &TreeLink| x.name == l.name) {
            return Err(ModelError::Urdf {
                file: source.into(),
                reason: format!("link `{}` is declared twice", l.name),
            });
        }
        links.push(TreeLink { name: l.name.clone(), inertia: link_inertia(l, source)? });
    }
    let link_index = |name: &str, joint: &str| {
        links.iter().position(|l| l.name == name).ok_or_else(|| ModelError::Urdf {
            file: source.into(),
            reason: format!("joint `{joint}` refers to link `{name}`, which is not declared"),
        })
    };
    let mut joints = Vec::with_capacity(robot.joints.len());
    for j in &robot.joints {
        if joints.iter().any(|x: &TreeJoint| x.name == j.name) {
            return Err(ModelError::Urdf {
                file: source.into(),
                reason: format!("joint `{}` is declared twice", j.name),
            });
        }
        if let Some(m) = &j.mimic {
            return Err(ModelError::Unsupported {
                file: source.into(),
                reason: format!(
                    "joint `{}` mimics joint `{}`: mimic joints are not supported yet",
                    j.name, m.joint
                ),
            });
        }
        let parent = link_index(&j.parent.link, &j.name)?;
        let child = link_index(&j.child.link, &j.name)?;
        let origin = Se3::from_xyz_rpy(j.origin.xyz.0, j.origin.rpy.0);
        if !(origin.rotation.iter().all(|x| x.is_finite())
            && origin.translation.iter().all(|x| x.is_finite()))
        {
            return Err(ModelError::Urdf {
                file: source.into(),
                reason: format!("joint `{}` has a non-finite origin", j.name),
            });
        }
        let (kind, limits) = joint_kind(j, source)?;
        joints.push(TreeJoint { name: j.name.clone(), kind, parent, child, origin, limits });
    }
    KinematicTree::new(robot.name.clone(), source.into(), links, joints)
}

/// The kind (with its unit axis) and limits of a URDF joint: finite limits, lower not above
/// upper (equal limits mean none), positive velocity and effort limits (else none).
fn joint_kind(
    j: &urdf_rs::Joint,
    source: &str,
) -> Result<(TreeJointKind, JointLimits), ModelError> {
    let axis = || -> Result<Vector3<f64>, ModelError> {
        let a = Vector3::from(j.axis.xyz.0);
        let n = a.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(ModelError::Urdf {
                file: source.into(),
                reason: format!("joint `{}` has axis {:?}, not a nonzero vector", j.name, a),
            });
        }
        Ok(a / n)
    };
    let mut limits = JointLimits::default();
    let kind = match j.joint_type {
        urdf_rs::JointType::Fixed => TreeJointKind::Fixed,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic => {
            let l = &j.limit;
            let numbers = [("lower", l.lower), ("upper", l.upper)]
                .into_iter()
                .chain([("velocity", l.velocity), ("effort", l.effort)]);
            for (what, x) in numbers {
                if !x.is_finite() {
                    return Err(ModelError::Urdf {
                        file: source.into(),
                        reason: format!(
                            "joint `{}` has limit {what} = {x}, not a finite number",
                            j.name
                        ),
                    });
                }
            }
            if l.lower < l.upper {
                limits.lower = l.lower;
                limits.upper = l.upper;
            } else if l.lower > l.upper {
                return Err(ModelError::Urdf {
                    file: source.into(),
                    reason: format!(
                        "joint `{}` has lower limit {} above its upper limit {}",
                        j.name, l.lower, l.upper
                    ),
                });
            }
            if l.velocity > 0.0 {
                limits.velocity = l.velocity;
            }
            if l.effort > 0.0 {
                limits.effort = l.effort;
            }
            if j.joint_type == urdf_rs::JointType::Revolute {
                TreeJointKind::Revolute { axis: axis()? }
            } else {
                TreeJointKind::Prismatic { axis: axis()? }
            }
        }
        urdf_rs::JointType::Continuous => {
            if j.limit.velocity > 0.0 {
                limits.velocity = j.limit.velocity;
            }
            if j.limit.effort > 0.0 {
                limits.effort = j.limit.effort;
            }
            TreeJointKind::Revolute { axis: axis()? }
        }
        ref other => {
            return Err(ModelError::Unsupported {
                file: source.into(),
                reason: format!(
                    "joint `{}` has type {other:?}; supported: revolute, continuous, \
                     prismatic, fixed",
                    j.name
                ),
            })
        }
    };
    Ok((kind, limits))
}

fn link_inertia(l: &urdf_rs::Link, source: &str) -> Result<Inertia, ModelError> {
    let i = &l.inertial;
    let m = i.mass.value;
    let t = &i.inertia;
    let tensor = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    check_inertia(&format!("link `{}` in {source}", l.name), m, &tensor)?;
    // The inertial frame: centre of mass at `origin.xyz`, tensor axes rotated by `origin.rpy`.
    let (xyz, rpy) = (i.origin.xyz.0, i.origin.rpy.0);
    if !xyz.iter().chain(rpy.iter()).all(|x| x.is_finite()) {
        return Err(ModelError::InvalidInertia {
            what: format!("link `{}` in {source}", l.name),
            reason: format!("inertial origin xyz {xyz:?} m, rpy {rpy:?} rad is not finite"),
        });
    }
    let frame = Se3::from_xyz_rpy(xyz, rpy);
    Ok(Inertia::new(m, Vector3::zeros(), tensor).transformed(&frame))
}

/// Checks that a mass and a rotational inertia (about the centre of mass) are physical: finite,
/// mass ≥ 0, tensor symmetric and positive semi-definite (a zero tensor is a point mass).
pub(crate) fn check_inertia(
    what: &str,
    mass: f64,
    tensor: &Matrix3<f64>,
) -> Result<(), ModelError> {
    let err = |reason: String| ModelError::InvalidInertia { what: what.into(), reason };
    if !mass.is_finite() || mass < 0.0 {
        return Err(err(format!("mass {mass} kg: expected a finite mass >= 0")));
    }
    if tensor.iter().any(|x| !x.is_finite()) {
        return Err(err("inertia tensor has non-finite entries".into()));
    }
    let scale = tensor.amax().max(f64::MIN_POSITIVE);
    if (tensor - tensor.transpose()).amax() > 1e-12 * scale {
        return Err(err("inertia tensor is not symmetric".into()));
    }
    let eig = tensor.symmetric_eigenvalues();
    let min = eig.min();
    if min < -1e-12 * scale {
        return Err(err(format!(
            "inertia tensor is not positive definite (eigenvalues {:.3e}, {:.3e}, {:.3e} kg m²)",
            eig[0], eig[1], eig[2]
        )));
    }
    Ok(())
}
