//! Actuators grouped by limb (torso, left arm, right arm): how the figures and the recording
//! arrange them.
//!
//! The entry point here is [`actuator_groups`]. A *unit* is a submechanism with actuated joints
//! (or an actuated joint outside every submechanism). The units form a tree: a unit's parent is the
//! unit of the nearest joint above its first joint. A group is a maximal chain of that tree: a unit
//! joins its parent's group when it is the parent's only child, and starts a new group where the
//! tree branches. On RH5v2 this gives the torso (`torso_joint`, `torso_yaw_joint`), the left arm
//! (shoulder, elbow, wrist roll, wrist) and the right arm.

use crate::model::Model;

/// A group of actuators on one chain of submechanisms.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorGroup {
    /// Short name: the common leading word of the units' names (`torso`, `left`, `right`), else
    /// `first … last` unit.
    pub name: String,
    /// Names of the units (submechanisms or joints), from the base outward.
    pub units: Vec<String>,
    /// Indices into [`Model::active_joints`], unit by unit from the base outward (each unit's in
    /// joint order).
    pub actuators: Vec<usize>,
}

/// One unit: its name, its joints (model indices) and its actuators (indices into
/// `active_joints`).
struct Unit {
    name: String,
    first_joint: usize,
    joints: Vec<usize>,
    actuators: Vec<usize>,
}

fn units(model: &Model) -> Vec<Unit> {
    let active = model.active_joints();
    let mut units: Vec<Unit> = Vec::new();
    let mut covered = vec![false; active.len()];
    for s in model.submechanisms() {
        let actuators: Vec<usize> =
            (0..active.len()).filter(|&a| s.active.contains(&active[a])).collect();
        if actuators.is_empty() {
            continue;
        }
        for &a in &actuators {
            covered[a] = true;
        }
        let first_joint = s.joints.iter().copied().min().unwrap_or(active[actuators[0]]);
        units.push(Unit { name: s.name.clone(), first_joint, joints: s.joints.clone(), actuators });
    }
    for (a, &j) in active.iter().enumerate() {
        if !covered[a] {
            let name = model.joints()[j].name.clone();
            units.push(Unit { name, first_joint: j, joints: vec![j], actuators: vec![a] });
        }
    }
    units.sort_by_key(|u| u.first_joint);
    units
}

/// The unit owning the nearest joint strictly above `joint`, if any.
fn parent_unit(model: &Model, units: &[Unit], joint: usize) -> Option<usize> {
    let mut j = model.joints()[joint].parent;
    while let Some(p) = j {
        if let Some(u) = units.iter().position(|u| u.joints.contains(&p)) {
            return Some(u);
        }
        j = model.joints()[p].parent;
    }
    None
}

/// The common leading word (up to `_`) of `names`, or `None`.
fn common_word(names: &[String]) -> Option<String> {
    let first = names.first()?.split('_').next()?;
    (names.len() > 1
        && !first.is_empty()
        && names.iter().all(|n| n.split('_').next() == Some(first) && n.contains('_')))
    .then(|| first.to_string())
}

/// Groups the model's actuators by limb (see the module doc). Every actuator is in exactly one
/// group; groups are ordered by their first joint.
pub fn actuator_groups(model: &Model) -> Vec<ActuatorGroup> {
    let units = units(model);
    let parents: Vec<Option<usize>> =
        units.iter().map(|u| parent_unit(model, &units, u.first_joint)).collect();
    let children = |p: usize| parents.iter().filter(|&&q| q == Some(p)).count();
    // Group index of each unit, assigned in order (parents come before their children because
    // joint indices are depth-first).
    let mut group_of: Vec<usize> = Vec::with_capacity(units.len());
    let mut members: Vec<Vec<usize>> = Vec::new();
    for (u, parent) in parents.iter().enumerate() {
        let continues = parent.filter(|&p| p < u && children(p) == 1).map(|p| group_of[p]);
        let g = continues.unwrap_or_else(|| {
            members.push(Vec::new());
            members.len() - 1
        });
        group_of.push(g);
        members[g].push(u);
    }
    members
        .into_iter()
        .map(|m| {
            let names: Vec<String> = m.iter().map(|&u| units[u].name.clone()).collect();
            let actuators: Vec<usize> =
                m.iter().flat_map(|&u| units[u].actuators.iter().copied()).collect();
            let name = common_word(&names).unwrap_or_else(|| match names.as_slice() {
                [one] => one.clone(),
                [first, .., last] => format!("{first} … {last}"),
                [] => String::new(),
            });
            ActuatorGroup { name, units: names, actuators }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn common_word_needs_a_shared_prefix_word() {
        let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
        assert_eq!(common_word(&s(&["left_elbow", "left_wrist"])), Some("left".into()));
        assert_eq!(common_word(&s(&["torso", "shoulder"])), None);
        assert_eq!(common_word(&s(&["left_elbow"])), None);
        assert_eq!(common_word(&s(&["leftelbow", "left_wrist"])), None);
    }
}
