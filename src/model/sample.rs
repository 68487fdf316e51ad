//! Sample models and seeded random states, for tests, examples and benchmarks.
//!
//! The entry point here is [`branched_tree`], a small tree with every feature the URDF reader
//! supports (revolute joints about skew axes, a prismatic joint, fixed joints carrying inertia,
//! two branches), and [`random_state`].

use super::{Model, ModelError, ModelOptions};
use nalgebra::DVector;

const BRANCHED_TREE: &str = r#"<?xml version="1.0"?>
<robot name="branched_tree">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.02 0.1 -0.03" rpy="0.1 0.2 0.3"/><mass value="1.2"/>
    <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.015" iyz="0.0015" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0.0 0.02" rpy="0 0 0"/><mass value="0.8"/>
    <inertia ixx="0.004" ixy="0" ixz="0.0005" iyy="0.01" iyz="0" izz="0.011"/></inertial></link>
  <link name="l2_tool"><inertial><origin xyz="0.0 0.03 0.0" rpy="0 0.4 0"/><mass value="0.3"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0006"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.0 0.0 -0.12" rpy="0 0 0"/><mass value="0.5"/>
    <inertia ixx="0.003" ixy="0.0002" ixz="0" iyy="0.003" iyz="0" izz="0.0004"/></inertial></link>
  <link name="l4"><inertial><origin xyz="0.05 -0.02 0.01" rpy="0.3 0 -0.2"/><mass value="0.4"/>
    <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.0011"/></inertial></link>
  <link name="l5"><inertial><origin xyz="-0.04 0.06 0.0" rpy="0 0 0"/><mass value="0.7"/>
    <inertia ixx="0.002" ixy="-0.0003" ixz="0" iyy="0.0025" iyz="0.0001" izz="0.0018"/></inertial></link>
  <link name="l6"><inertial><origin xyz="0.0 0.08 0.02" rpy="0 0 0"/><mass value="0.35"/>
    <inertia ixx="0.0007" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0006"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><origin xyz="0 0 0.3" rpy="0 0 0.2"/><parent link="base"/>
    <child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <joint name="j2" type="revolute"><origin xyz="0.05 0.2 0.0" rpy="0.3 -0.1 0"/><parent link="l1"/>
    <child link="l2"/><axis xyz="0.3 1 -0.2"/><limit lower="-2" upper="2" effort="30" velocity="3"/></joint>
  <joint name="tool_mount" type="fixed"><origin xyz="0.3 0 0" rpy="0 0.5 0"/><parent link="l2"/>
    <child link="l2_tool"/></joint>
  <joint name="j3" type="prismatic"><origin xyz="0.0 0.05 0.0" rpy="0 0 0"/><parent link="l2_tool"/>
    <child link="l3"/><axis xyz="0 0.6 0.8"/><limit lower="-0.1" upper="0.2" effort="200" velocity="0.5"/></joint>
  <joint name="j4" type="revolute"><origin xyz="0 0 -0.25" rpy="0 0 0"/><parent link="l3"/>
    <child link="l4"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="10" velocity="4"/></joint>
  <joint name="j5" type="revolute"><origin xyz="-0.1 -0.1 0.05" rpy="0.4 0.3 0.2"/><parent link="l1"/>
    <child link="l5"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="20" velocity="3"/></joint>
  <joint name="j6" type="continuous"><origin xyz="0 0.12 0" rpy="0 0 0"/><parent link="l5"/>
    <child link="l6"/><axis xyz="0 0 -1"/></joint>
  <joint name="tip_mount" type="fixed"><origin xyz="0.02 0.15 0.01" rpy="0.1 0 0"/><parent link="l6"/>
    <child link="tip"/></joint>
</robot>
"#;

/// The URDF text of [`branched_tree`].
pub fn branched_tree_urdf() -> &'static str {
    BRANCHED_TREE
}

/// A 6-joint tree with two branches, skew axes, a prismatic joint, a continuous joint and fixed
/// joints carrying inertia.
pub fn branched_tree() -> Result<Model, ModelError> {
    let (tree, _) = super::urdf::tree_from_str(BRANCHED_TREE, "sample::branched_tree")?;
    Model::build(tree, None, ModelOptions::default())
}

/// Loop description for [`branched_tree_with_loop`]: the point `tip` (on branch j5-j6) held in the
/// frame of `l4` (branch j2-j3-j4) along x, y and z, and a second point held along two axes.
pub const BRANCHED_TREE_LOOPS: &str = r#"
[[submechanism]]
name = "closed_branches"
type = "test"
joints = ["j2", "j3", "j4", "j5", "j6"]
active = ["j3"]
independent = ["j2"]

[[submechanism.loop]]
name = "tip_in_l4"
point_frame = "tip"
point_offset = [0.01, -0.02, 0.03]
reference_frame = "l4"
axes = ["x", "y", "z"]

[[submechanism.loop]]
name = "l5_in_l2_tool"
point_frame = "l5"
reference_frame = "l2_tool"
axes = [[1.0, 1.0, 0.0], "z"]
"#;

/// [`branched_tree`] with two loop closures between its branches ([`BRANCHED_TREE_LOOPS`]); at
/// q = 0 the loops are closed by construction. For derivative tests (the loops are not a
/// physically meaningful mechanism).
pub fn branched_tree_with_loop() -> Result<Model, ModelError> {
    let (tree, _) = super::urdf::tree_from_str(BRANCHED_TREE, "sample::branched_tree")?;
    let loops = super::loops::parse_toml(BRANCHED_TREE_LOOPS, "sample::BRANCHED_TREE_LOOPS")?;
    Model::build(tree, Some(loops), ModelOptions::default())
}

/// A small seeded pseudo-random generator (SplitMix64), enough for reproducible test states.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_add(0x9E37_79B9_7F4A_7C15))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
}

/// A seeded random state `(q, v, a)`: q uniform within the joint limits (within [-π, π] where a
/// joint has none), v and a uniform in [-2, 2].
pub fn random_state(model: &Model, seed: u64) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let mut rng = SplitMix64::new(seed);
    let n = model.nv();
    let mut q = DVector::zeros(n);
    for (i, j) in model.joints().iter().enumerate() {
        let lo = if j.limits.lower.is_finite() { j.limits.lower } else { -std::f64::consts::PI };
        let hi = if j.limits.upper.is_finite() { j.limits.upper } else { std::f64::consts::PI };
        q[i] = rng.uniform(lo, hi);
    }
    let v = DVector::from_fn(n, |_, _| rng.uniform(-2.0, 2.0));
    let a = DVector::from_fn(n, |_, _| rng.uniform(-2.0, 2.0));
    (q, v, a)
}
