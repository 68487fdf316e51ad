<?xml version="1.0"?>
<!--
  rrpr_arm: one arm on a fixed mount: 2-joint serial shoulder (pitch, roll), upper arm, an RRPR
  elbow driven by a linear actuator (same principle as RH5's elbow), forearm and a `hand` frame.
  Spanning tree of the closed chain; the elbow loop is closed by models/rrpr_arm.loops.toml.

  Frames (REP 103: x forward, y left, z up; gravity (0, 0, -9.81) m/s^2 along -z of `base`)
  - `base`: fixed root, origin at the shoulder centre. At q = 0 every link frame except the two
    actuator links is parallel to `base`; the arm hangs straight down along -z.
  - shoulder_pitch: axis +y at the base origin. Positive turns +z towards +x, so the hanging arm
    swings BACKWARDS for positive values; raising the arm forward is negative.
  - shoulder_roll: axis +x at the same point (axes intersect). Positive swings the hanging arm
    towards +y (abduction of a left arm).
  - elbow: axis +y at E = (0, 0, -0.30) in `upper_arm`. Flexion (forearm forward) is negative;
    range [-1.8, 0] rad, q = 0 = straight arm (as RH5's ALElbow).
  - hand: fixed frame at (0, 0, -0.28) in `forearm` (grasp point, where a payload attaches).

  RRPR elbow (all in the arm's x-z plane; coordinates (x, z) relative to the elbow axis E)
  - Actuator base pivot C (joint `elbow_act_base`, passive, axis +y) on the upper arm:
    C - E = (0.025, 0.21), i.e. C = (0.025, 0, -0.09) in `upper_arm`.
  - Rod end R on the forearm (the cut revolute joint, axis +y), at q = 0:
    R - E = (0.025, -0.085), i.e. R = (0.025, 0, -0.385) in `upper_arm`, (0.025, 0, -0.085) in
    `forearm`.
  - So at q = 0 the actuator is parallel to the upper arm, 25 mm in front of the elbow axis, and
    R - C = (0, -0.295): the actuator frame is the upper-arm frame turned by pi about y (rpy
    "0 pi 0", so its +z points from C down to R), and the prismatic joint `elbow_act` (active,
    axis +z of the actuator frame) sits at (0, 0, 0.295) in that frame.
  - Actuator length L = elbow_act + 0.295 (the length of the URDF origin offset of `elbow_act`).
    L(0) = 0.295 m (straight arm), L(-1.8) = 0.17431 m; stroke limits [0.172, 0.297] m, so
    `elbow_act` in [-0.123, 0.002] m.
  - Lever arm dL/d(elbow) (closed form: models/README.md): 25.00 mm at elbow = 0 (the actuator
    line runs 25 mm from E), maximum r = |R - E| = 88.60 mm at elbow = -1.599 rad (actuator
    perpendicular to E-R), 86.62 mm at elbow = -1.8.
  - Why q = 0 is assembled: the rod end is reached by C + Ry(pi) (0, 0, 0.295) = (0.025, 0, -0.385)
    and by E + (0.025, 0, -0.085) = (0.025, 0, -0.385): the same point by construction.
  Cut joint: revolute rod end - forearm, axis +y; only its 2 in-plane translations (x, z of the
  forearm frame) are constrained (planar loop, as RH5's `ALElbowAct` cut).

  Masses (total 3.53 kg) and inertias: each link is built from uniform boxes/cylinders, listed in
  the comment above it; inertias are about the link's centre of mass in link-frame axes (parallel
  axis theorem for composites), values rounded to 10 significant digits.
    box m, sides (lx, ly, lz): diag(m (ly^2 + lz^2), m (lx^2 + lz^2), m (lx^2 + ly^2)) / 12
    solid cylinder m, radius r, length h along z: diag(m (3 r^2 + h^2) / 12, same, m r^2 / 2)
  Limits: `effort` is a motor torque (Nm) or actuator force (N) limit, `velocity` rad/s or m/s.
  Passive joints have effort 0. The elbow is passive in the closed chain; its effort is the
  tree-abstraction torque limit = F_max * max lever arm = 450 N * 0.0886 m (see models/README.md).
-->
<robot name="rrpr_arm">
  <link name="base"/>

  <joint name="shoulder_pitch" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="base"/>
    <child link="shoulder_link"/>
    <limit lower="-2.6" upper="0.8" effort="40.0" velocity="3.0"/>
  </joint>
  <!-- Shoulder yoke between the pitch and roll axes: box 0.07 x 0.08 x 0.06, 0.5 kg, centred
       (0, 0, -0.02). -->
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0004166666667" ixy="0" ixz="0" iyy="0.0003541666667" iyz="0" izz="0.0004708333333"/>
    </inertial>
  </link>

  <joint name="shoulder_roll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="shoulder_link"/>
    <child link="upper_arm"/>
    <limit lower="-0.4" upper="1.6" effort="30.0" velocity="3.0"/>
  </joint>
  <!-- Upper arm: tube box 0.05 x 0.05 x 0.32, 1.2 kg, centred (0, 0, -0.15), plus the actuator
       bracket box 0.04 x 0.05 x 0.04, 0.2 kg, centred (0.03, 0, -0.09) around C.
       Total 1.4 kg, CoM (0.0042857, 0, -0.1414286). -->
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.004285714286 0 -0.1414285714" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.01117547619" ixy="0" ixz="-0.0003085714286" iyy="0.0113147619" iyz="0" izz="0.0007226190476"/>
    </inertial>
  </link>

  <!-- Elbow: independent, no motor of its own (driven through the RRPR loop). -->
  <joint name="elbow" type="revolute">
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <limit lower="-1.8" upper="0.0" effort="39.9" velocity="10.0"/>
  </joint>
  <!-- Forearm: tube box 0.045 x 0.045 x 0.28, 0.75 kg, centred (0, 0, -0.13), plus the lever horn
       box 0.03 x 0.04 x 0.03, 0.15 kg, centred (0.015, 0, -0.075) that carries the rod-end pin R
       at (0.025, 0, -0.085). Total 0.9 kg, CoM (0.0025, 0, -0.1208333). -->
  <link name="forearm">
    <inertial>
      <origin xyz="0.0025 0 -0.1208333333" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0054359375" ixy="0" ixz="-0.000103125" iyy="0.0054553125" iyz="0" izz="0.0003125"/>
    </inertial>
  </link>

  <joint name="hand_mount" type="fixed">
    <origin xyz="0 0 -0.28" rpy="0 0 0"/>
    <parent link="forearm"/>
    <child link="hand"/>
  </joint>
  <!-- Gripper: box 0.06 x 0.08 x 0.08, 0.3 kg, centred 30 mm above the grasp point. -->
  <link name="hand">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00025"/>
    </inertial>
  </link>

  <!-- Actuator base pivot C on the upper arm (passive). rpy "0 pi 0": the actuator frame's +z
       points from C to the rod end R at q = 0 (straight down); its y axis is the upper arm's y,
       so positive values turn the actuator the same way as a positive elbow angle.
       Swing over the elbow range: [-0.314, 0] rad. -->
  <joint name="elbow_act_base" type="revolute">
    <origin xyz="0.025 0 -0.09" rpy="0 3.141592653589793 0"/>
    <axis xyz="0 1 0"/>
    <parent link="upper_arm"/>
    <child link="elbow_act_cyl"/>
    <limit lower="-0.6" upper="0.3" effort="0" velocity="10.0"/>
  </joint>
  <!-- Actuator body (motor + screw housing): solid cylinder r = 0.02, h = 0.18, 0.35 kg, centred
       0.09 from C along the actuator. -->
  <link name="elbow_act_cyl">
    <inertial>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.00098" ixy="0" ixz="0" iyy="0.00098" iyz="0" izz="7e-05"/>
    </inertial>
  </link>

  <!-- Linear actuator slide (active). Origin offset 0.295 m = actuator length at q = 0;
       actuator length = elbow_act + 0.295. Stroke [0.172, 0.297] m; force 450 N; speed 0.25 m/s. -->
  <joint name="elbow_act" type="prismatic">
    <origin xyz="0 0 0.295" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="elbow_act_cyl"/>
    <child link="elbow_act_rod"/>
    <limit lower="-0.123" upper="0.002" effort="450.0" velocity="0.25"/>
  </joint>
  <!-- Rod: solid cylinder r = 0.006, h = 0.14, 0.08 kg; frame origin at the rod-end pin R, the rod
       reaches back into the body, CoM 0.07 from R towards C. -->
  <link name="elbow_act_rod">
    <inertial>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="0.0001313866667" ixy="0" ixz="0" iyy="0.0001313866667" iyz="0" izz="1.44e-06"/>
    </inertial>
  </link>
</robot>
