<?xml version="1.0"?>
<!--
  hybrid_arm: the default lift model. A 2SPU+1U parallel torso (as RH5's torso) carrying a left
  arm: 3-joint serial shoulder, upper arm, RRPR elbow driven by a linear actuator (as RH5's
  elbow), forearm and a `hand` frame. Spanning tree of the closed chains; the loops are closed by
  models/hybrid_arm.loops.toml.

  Frames (REP 103: x forward, y left, z up; gravity (0, 0, -9.81) m/s^2 along -z of `base`)
  - `base`: fixed root (pelvis). At q = 0 every link frame is parallel to `base`, the torso is
    upright, both torso actuators are vertical and the arm hangs straight down along -z.
  - Torso universal joint centre U = (0, 0, 0.30) in `base`: torso_pitch (axis +y, first) then
    torso_roll (axis +x); the axes intersect at U. Positive pitch leans the torso FORWARD (+z turns
    towards +x); positive roll turns +y towards +z, so the torso's +z axis tilts towards -y: the
    torso leans to the RIGHT (away from the arm) for positive roll.
  - Shoulder on the torso's left side: shoulder_pitch (axis +y) at (0, 0.19, 0.36) in `torso`;
    shoulder_roll (axis +x) 0.04 further out; shoulder_yaw (axis +z, along the hanging upper arm)
    0.06 below the roll axis. Raising the arm forward is negative shoulder_pitch; positive
    shoulder_roll swings the hanging arm out to +y (abduction); positive yaw turns the elbow plane
    so the forearm (flexed) points to +y.
  - elbow (axis +y) at E = (0, 0, -0.26) in `upper_arm` (shoulder-elbow 0.32 m); flexion
    (forearm forward) is negative, range [-1.8, 0] rad, q = 0 = straight arm.
  - hand: fixed frame at (0, 0, -0.30) in `forearm` (grasp point, where a payload attaches).
    At q = 0 the hand is at (0, 0.23, 0.30 + 0.36 - 0.06 - 0.26 - 0.30) = (0, 0.23, 0.04) in `base`.

  2SPU+1U torso (symmetric about the sagittal x-z plane: left = +y, right = -y)
  - Actuator base universal joints (U) on `base` at P_left = (-0.04, 0.05, 0.08) and
    P_right = (-0.04, -0.05, 0.08): torso_act_*_u1 (axis +x) then torso_act_*_u2 (axis +y), both
    passive, axes intersecting at P.
  - Slide torso_act_* (active, prismatic along the actuator frame's +z) with URDF origin offset
    (0, 0, 0.22): actuator length = torso_act_* + 0.22 m. At q = 0 the actuator is vertical.
  - Rod end (cut spherical joint) S_left = (-0.04, 0.05, 0.30), S_right = (-0.04, -0.05, 0.30) in
    `base`, i.e. (-0.04, +-0.05, 0) in `torso`: 40 mm behind and 50 mm beside the torso U centre,
    at its height. Pitch lever 40 mm, roll lever 50 mm per actuator at q = 0.
  - Why q = 0 is assembled: P + (0, 0, 0.22) = (-0.04, +-0.05, 0.30) = U + (-0.04, +-0.05, 0): the
    rod end and the torso attachment point coincide by construction.
  - Cut joints: spherical, 3 translational constraints each (x, y, z of `torso`).
  - Stroke [0.19, 0.25] m (torso_act_* in [-0.03, 0.03]). Torso pitch [-0.35, 0.52] rad and roll
    [-0.44, 0.44] rad are the joint-space box; the stroke removes its corners (e.g. full forward
    pitch with full roll), as on RH5.

  RRPR elbow (in the arm's x-z plane, coordinates (x, z) relative to the elbow axis E)
  - Actuator base pivot C (elbow_act_base, passive, axis +y): C - E = (0.028, 0.22), i.e.
    C = (0.028, 0, -0.04) in `upper_arm`.
  - Rod end R (cut revolute, axis +y, 2 in-plane constraints x, z of `forearm`): R - E =
    (0.028, -0.085) at q = 0, i.e. (0.028, 0, -0.085) in `forearm`.
  - R - C = (0, -0.305) at q = 0: the actuator frame is the upper-arm frame turned by pi about y
    (its +z points from C down to R); elbow_act (active) has URDF origin offset (0, 0, 0.305):
    actuator length = elbow_act + 0.305 m. Assembled at q = 0 because C + Ry(pi) (0, 0, 0.305) =
    (0.028, 0, -0.345) = E + (0.028, 0, -0.085).
  - L(0) = 0.305 m, L(-1.8) = 0.18005 m; stroke [0.178, 0.307] m (elbow_act in [-0.127, 0.002]).
    Lever arm dL/d(elbow): 28.00 mm at elbow = 0, maximum r = |R - E| = 89.49 mm at elbow =
    -1.541 rad, 86.13 mm at elbow = -1.8.

  Masses (total 12.09 kg: torso 6.0, U cross 0.25, torso actuators 2 x 0.67, arm 4.5) and
  inertias: each link
  is built from uniform boxes/cylinders listed in the comment above it; inertias are about the
  link's centre of mass in link-frame axes (parallel-axis theorem for composites), rounded to 10
  significant digits.
    box m, sides (lx, ly, lz): diag(m (ly^2 + lz^2), m (lx^2 + lz^2), m (lx^2 + ly^2)) / 12
    solid cylinder m, radius r, length h along z: diag(m (3 r^2 + h^2) / 12, same, m r^2 / 2)
  Limits: `effort` is a motor torque (Nm) or actuator force (N) limit, `velocity` rad/s or m/s;
  passive joints have effort 0. The torso and elbow joints are independent but not motorized;
  their effort/velocity are only tree-abstraction limits (see models/README.md): torso pitch
  2 x 750 N x 0.04 m = 60 Nm and 0.15 / 0.04 = 3.75 rad/s, roll 2 x 750 N x 0.05 m = 75 Nm and
  0.15 / 0.05 = 3.0 rad/s, elbow 450 N x 0.0895 m = 40.3 Nm and 0.25 / 0.02806 = 8.9 rad/s.
-->
<robot name="hybrid_arm">
  <link name="base"/>

  <!-- ===================== torso universal joint ===================== -->
  <joint name="torso_pitch" type="revolute">
    <origin xyz="0 0 0.30" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="base"/>
    <child link="torso_cross"/>
    <limit lower="-0.35" upper="0.52" effort="60.0" velocity="3.75"/>
  </joint>
  <!-- U-joint cross: box 0.05 x 0.05 x 0.05, 0.25 kg, centred on U. -->
  <link name="torso_cross">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0001041666667" ixy="0" ixz="0" iyy="0.0001041666667" iyz="0" izz="0.0001041666667"/>
    </inertial>
  </link>

  <joint name="torso_roll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="torso_cross"/>
    <child link="torso"/>
    <limit lower="-0.44" upper="0.44" effort="75.0" velocity="3.0"/>
  </joint>
  <!-- Torso: box 0.16 x 0.24 x 0.36, 5.0 kg, centred (0, 0, 0.20), plus the left shoulder housing
       box 0.08 x 0.08 x 0.08, 1.0 kg, centred (0, 0.15, 0.36). Total 6.0 kg, CoM
       (0, 0.025, 0.2266667); the housing gives the product of inertia iyz. -->
  <link name="torso">
    <inertial>
      <origin xyz="0 0.025 0.2266666667" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.11915" ixy="0" ixz="0" iyy="0.08706666667" iyz="-0.02" izz="0.05448333333"/>
    </inertial>
  </link>

  <!-- ===================== left torso actuator ===================== -->
  <joint name="torso_act_left_u1" type="revolute">
    <origin xyz="-0.04 0.05 0.08" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="base"/>
    <child link="torso_act_left_yoke"/>
    <limit lower="-0.35" upper="0.35" effort="0" velocity="10.0"/>
  </joint>
  <!-- U-joint yoke: box 0.03 x 0.03 x 0.03, 0.05 kg, centred on P. -->
  <link name="torso_act_left_yoke">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="7.5e-06" ixy="0" ixz="0" iyy="7.5e-06" iyz="0" izz="7.5e-06"/>
    </inertial>
  </link>
  <joint name="torso_act_left_u2" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso_act_left_yoke"/>
    <child link="torso_act_left_cyl"/>
    <limit lower="-0.35" upper="0.35" effort="0" velocity="10.0"/>
  </joint>
  <!-- Actuator body: solid cylinder r = 0.025, h = 0.16, 0.5 kg, centred 0.08 above P. -->
  <link name="torso_act_left_cyl">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001144791667" ixy="0" ixz="0" iyy="0.001144791667" iyz="0" izz="0.00015625"/>
    </inertial>
  </link>
  <!-- Slide (active): actuator length = torso_act_left + 0.22 m. Stroke [0.19, 0.25] m, force
       750 N, speed 0.15 m/s. -->
  <joint name="torso_act_left" type="prismatic">
    <origin xyz="0 0 0.22" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="torso_act_left_cyl"/>
    <child link="torso_act_left_rod"/>
    <limit lower="-0.03" upper="0.03" effort="750.0" velocity="0.15"/>
  </joint>
  <!-- Rod: solid cylinder r = 0.008, h = 0.12, 0.12 kg; frame origin at the rod end S, CoM 0.06
       below it. -->
  <link name="torso_act_left_rod">
    <inertial>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="0.00014592" ixy="0" ixz="0" iyy="0.00014592" iyz="0" izz="3.84e-06"/>
    </inertial>
  </link>

  <!-- ===================== right torso actuator (mirror image, y -> -y) ===================== -->
  <joint name="torso_act_right_u1" type="revolute">
    <origin xyz="-0.04 -0.05 0.08" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="base"/>
    <child link="torso_act_right_yoke"/>
    <limit lower="-0.35" upper="0.35" effort="0" velocity="10.0"/>
  </joint>
  <link name="torso_act_right_yoke">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="7.5e-06" ixy="0" ixz="0" iyy="7.5e-06" iyz="0" izz="7.5e-06"/>
    </inertial>
  </link>
  <joint name="torso_act_right_u2" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso_act_right_yoke"/>
    <child link="torso_act_right_cyl"/>
    <limit lower="-0.35" upper="0.35" effort="0" velocity="10.0"/>
  </joint>
  <link name="torso_act_right_cyl">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001144791667" ixy="0" ixz="0" iyy="0.001144791667" iyz="0" izz="0.00015625"/>
    </inertial>
  </link>
  <joint name="torso_act_right" type="prismatic">
    <origin xyz="0 0 0.22" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="torso_act_right_cyl"/>
    <child link="torso_act_right_rod"/>
    <limit lower="-0.03" upper="0.03" effort="750.0" velocity="0.15"/>
  </joint>
  <link name="torso_act_right_rod">
    <inertial>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="0.00014592" ixy="0" ixz="0" iyy="0.00014592" iyz="0" izz="3.84e-06"/>
    </inertial>
  </link>

  <!-- ===================== serial shoulder (left arm) ===================== -->
  <joint name="shoulder_pitch" type="revolute">
    <origin xyz="0 0.19 0.36" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="torso"/>
    <child link="shoulder_pitch_link"/>
    <limit lower="-2.6" upper="0.8" effort="40.0" velocity="3.0"/>
  </joint>
  <!-- Pitch housing: box 0.07 x 0.06 x 0.07, 0.5 kg, centred (0, 0.03, 0). -->
  <link name="shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0.03 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0003541666667" ixy="0" ixz="0" iyy="0.0004083333333" iyz="0" izz="0.0003541666667"/>
    </inertial>
  </link>
  <joint name="shoulder_roll" type="revolute">
    <origin xyz="0 0.04 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="shoulder_pitch_link"/>
    <child link="shoulder_roll_link"/>
    <limit lower="-0.3" upper="1.6" effort="30.0" velocity="3.0"/>
  </joint>
  <!-- Roll housing: box 0.07 x 0.07 x 0.06, 0.5 kg, centred (0, 0, -0.03). -->
  <link name="shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0003541666667" ixy="0" ixz="0" iyy="0.0003541666667" iyz="0" izz="0.0004083333333"/>
    </inertial>
  </link>
  <joint name="shoulder_yaw" type="revolute">
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="shoulder_roll_link"/>
    <child link="upper_arm"/>
    <limit lower="-1.6" upper="1.6" effort="15.0" velocity="4.0"/>
  </joint>
  <!-- Upper arm: tube box 0.055 x 0.055 x 0.30, 1.35 kg, centred (0, 0, -0.12), plus the actuator
       bracket box 0.04 x 0.05 x 0.04, 0.25 kg, centred (0.033, 0, -0.04) around C.
       Total 1.6 kg, CoM (0.00515625, 0, -0.1075). -->
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.00515625 0 -0.1075" rpy="0 0 0"/>
      <mass value="1.6"/>
      <inertia ixx="0.01190072917" ixy="0" ixz="-0.000556875" iyy="0.0121116901" iyz="0" izz="0.0009957526042"/>
    </inertial>
  </link>

  <!-- ===================== RRPR elbow ===================== -->
  <joint name="elbow" type="revolute">
    <origin xyz="0 0 -0.26" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <limit lower="-1.8" upper="0.0" effort="40.3" velocity="8.9"/>
  </joint>
  <!-- Forearm: tube box 0.05 x 0.05 x 0.30, 0.85 kg, centred (0, 0, -0.14), plus the lever horn box
       0.03 x 0.04 x 0.03, 0.15 kg, centred (0.018, 0, -0.075) carrying the rod-end pin R.
       Total 1.0 kg, CoM (0.0027, 0, -0.13025). -->
  <link name="forearm">
    <inertial>
      <origin xyz="0.0027 0 -0.13025" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.007122020833" ixy="0" ixz="-0.000149175" iyy="0.007154580833" iyz="0" izz="0.0004267266667"/>
    </inertial>
  </link>
  <joint name="hand_mount" type="fixed">
    <origin xyz="0 0 -0.30" rpy="0 0 0"/>
    <parent link="forearm"/>
    <child link="hand"/>
  </joint>
  <!-- Gripper: box 0.06 x 0.09 x 0.08, 0.4 kg, centred 30 mm above the grasp point. -->
  <link name="hand">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004833333333" ixy="0" ixz="0" iyy="0.0003333333333" iyz="0" izz="0.00039"/>
    </inertial>
  </link>

  <!-- Actuator base pivot C on the upper arm (passive); rpy "0 pi 0" points the actuator frame's
       +z from C down to R at q = 0. Swing over the elbow range: [-0.289, 0] rad. -->
  <joint name="elbow_act_base" type="revolute">
    <origin xyz="0.028 0 -0.04" rpy="0 3.141592653589793 0"/>
    <axis xyz="0 1 0"/>
    <parent link="upper_arm"/>
    <child link="elbow_act_cyl"/>
    <limit lower="-0.6" upper="0.3" effort="0" velocity="10.0"/>
  </joint>
  <!-- Actuator body: solid cylinder r = 0.02, h = 0.18, 0.40 kg, centred 0.09 from C. -->
  <link name="elbow_act_cyl">
    <inertial>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <mass value="0.40"/>
      <inertia ixx="0.00112" ixy="0" ixz="0" iyy="0.00112" iyz="0" izz="8e-05"/>
    </inertial>
  </link>
  <!-- Slide (active): actuator length = elbow_act + 0.305 m. Stroke [0.178, 0.307] m, force
       450 N, speed 0.25 m/s. -->
  <joint name="elbow_act" type="prismatic">
    <origin xyz="0 0 0.305" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="elbow_act_cyl"/>
    <child link="elbow_act_rod"/>
    <limit lower="-0.127" upper="0.002" effort="450.0" velocity="0.25"/>
  </joint>
  <!-- Rod: solid cylinder r = 0.007, h = 0.14, 0.10 kg; frame origin at the rod end R, CoM 0.07
       from R towards C. -->
  <link name="elbow_act_rod">
    <inertial>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <mass value="0.10"/>
      <inertia ixx="0.0001645583333" ixy="0" ixz="0" iyy="0.0001645583333" iyz="0" izz="2.45e-06"/>
    </inertial>
  </link>
</robot>
