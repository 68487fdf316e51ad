<?xml version="1.0"?>
<!--
  four_bar: planar crank-rocker four-bar linkage in a vertical plane, crank driven by a motor.
  Spanning tree of the closed chain; the loop is closed by models/four_bar.loops.toml.

  Frames and plane
  - `ground` is the fixed root. World axes = ground axes, gravity = (0, 0, -9.81) m/s^2 along -z.
  - The mechanism moves in the vertical y-z plane (x = 0). Every joint axis is +x, so a positive
    joint angle turns +y towards +z (counter-clockwise seen from +x). Planar angles below are
    measured the same way: phi = atan2(z, y).
  - At q = 0 every link frame is parallel to `ground` (all joint origins have rpy = 0), so each
    joint origin is just the vector between two pivots, written exactly in millimetres.

  Geometry (pivot points in ground coordinates (y, z) at q = 0, metres)
    O2 = (0.00, 0.00)  crank pivot on ground     (joint `crank`)
    O4 = (0.30, 0.00)  rocker pivot on ground    (joint `rocker`)
    A  = (0.06, 0.08)  crank - coupler pivot     (joint `coupler`, child of the crank)
    B  = (0.30, 0.26)  coupler - rocker pivot    (CUT joint, not in this file)
  Link lengths (pivot to pivot), all exact because the vectors are 3-4-5 triangles:
    ground d = |O4 - O2| = 0.30, crank a = |A - O2| = 0.10 (A - O2 = 0.1 (0.6, 0.8)),
    coupler b = |B - A| = 0.30 (B - A = 0.3 (0.8, 0.6)), rocker c = |B - O4| = 0.26 (straight up).
  Grashof: shortest + longest = a + d = 0.40 < b + c = 0.56, and the shortest link (crank) is
  next to the ground, so this is a crank-rocker: the crank turns fully, the rocker oscillates.
  Diagonal f = |A - O4| stays in [d - a, d + a] = [0.20, 0.40], strictly inside (|b - c|, b + c) =
  (0.04, 0.56), so the linkage never reaches a singular (folded/stretched) pose and stays on the
  assembly branch of q = 0 for every crank angle. Transmission angle 41.1 deg to 90.9 deg.
  Rocker swing over a full crank turn: rocker joint in [-0.0154, 0.8539] rad (-0.88 to 48.9 deg).
  Coupler absolute angle changes by -5.9 to +36.9 deg relative to q = 0.

  Why q = 0 is assembled: the cut point B is reached two ways with exact decimal vectors,
    ground -> crank (0, 0, 0) -> coupler (0, 0.06, 0.08) -> point offset (0, 0.24, 0.18) = (0, 0.30, 0.26)
    ground -> rocker (0, 0.30, 0) -> (0, 0, 0.26) in the rocker frame               = (0, 0.30, 0.26)
  so the coupler point and the rocker tip coincide at q = 0 (up to floating-point rounding).

  Cut joint: revolute coupler-rocker at B, axis +x. Only its 2 in-plane translations are
  constrained (y and z in the rocker frame); the out-of-plane translation and the two
  out-of-plane rotations are left free, as in RH5's planar elbow cuts, so the planar loop is not
  over-constrained.

  Masses and inertias: uniform aluminium bars (about 2700 kg/m^3), rectangular cross-section
  w (in-plane) x t (along x), overall length = pivot distance + 20 mm past each pivot, so the
  centre of mass is the midpoint between the two pivots (not at a joint). For a bar of mass m,
  length L along the in-plane unit vector u = (uy, uz), width w along v = (-uz, uy), thickness t:
    I_long = m (w^2 + t^2) / 12,  I_v = m (L^2 + t^2) / 12,  I_x = m (L^2 + w^2) / 12
    ixx = I_x, iyy = I_long uy^2 + I_v uz^2, izz = I_long uz^2 + I_v uy^2,
    iyz = (I_long - I_v) uy uz, ixy = ixz = 0   (about the centre of mass, link-frame axes).
  The motor and the ground bracket are not modelled (ground is fixed).
-->
<robot name="four_bar">
  <link name="ground"/>

  <!-- Motor-driven crank at O2. Active and independent. Continuous: the crank turns fully.
       effort: motor torque limit (Nm), velocity: motor speed limit (rad/s). -->
  <joint name="crank" type="continuous">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="ground"/>
    <child link="crank_link"/>
    <limit effort="2.0" velocity="12.0"/>
  </joint>
  <!-- Crank: a = 0.10 m along u = (0.6, 0.8); bar L = 0.14, w = 0.04, t = 0.02, m = 0.30 kg
       (0.14 * 0.04 * 0.02 m^3 * 2679 kg/m^3). CoM at A / 2 = (0, 0.03, 0.04).
       I_long = 5.0e-5, I_v = 5.0e-4, I_x = 5.3e-4 kg m^2. -->
  <link name="crank_link">
    <inertial>
      <origin xyz="0 0.03 0.04" rpy="0 0 0"/>
      <mass value="0.30"/>
      <inertia ixx="0.00053" ixy="0" ixz="0" iyy="0.000338" iyz="-0.000216" izz="0.000212"/>
    </inertial>
  </link>

  <!-- Passive pin between crank and coupler at A = (0.06, 0.08). Continuous: in a crank-rocker
       the coupler turns a full revolution relative to the crank. -->
  <joint name="coupler" type="continuous">
    <origin xyz="0 0.06 0.08" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="crank_link"/>
    <child link="coupler_link"/>
    <limit effort="0" velocity="30.0"/>
  </joint>
  <!-- Coupler: b = 0.30 m along u = (0.8, 0.6); bar L = 0.34, w = 0.03, t = 0.015, m = 0.41 kg
       (1.53e-4 m^3 * 2680 kg/m^3). CoM at (B - A) / 2 = (0, 0.12, 0.09) in the coupler frame.
       I_long = 3.84375e-5, I_v = 3.957354e-3, I_x = 3.980417e-3 kg m^2.
       The cut point B is the coupler frame point (0, 0.24, 0.18) (point_offset in the loop file). -->
  <link name="coupler_link">
    <inertial>
      <origin xyz="0 0.12 0.09" rpy="0 0 0"/>
      <mass value="0.41"/>
      <inertia ixx="0.003980416667" ixy="0" ixz="0" iyy="0.0014492475" iyz="-0.00188108" izz="0.002546544167"/>
    </inertial>
  </link>

  <!-- Passive rocker pivot at O4 = (0.30, 0). Limits: swing [-0.0154, 0.8539] rad plus margin. -->
  <joint name="rocker" type="revolute">
    <origin xyz="0 0.30 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <parent link="ground"/>
    <child link="rocker_link"/>
    <limit lower="-0.2" upper="1.05" effort="0" velocity="30.0"/>
  </joint>
  <!-- Rocker: c = 0.26 m straight up at q = 0, u = (0, 1); bar L = 0.30, w = 0.03, t = 0.015,
       m = 0.36 kg (1.35e-4 m^3 * 2667 kg/m^3). CoM at (0, 0, 0.13); the cut point B is the rocker
       frame point (0, 0, 0.26). I_long = 3.375e-5, I_v = 2.70675e-3, I_x = 2.727e-3 kg m^2. -->
  <link name="rocker_link">
    <inertial>
      <origin xyz="0 0 0.13" rpy="0 0 0"/>
      <mass value="0.36"/>
      <inertia ixx="0.002727" ixy="0" ixz="0" iyy="0.00270675" iyz="0" izz="3.375e-05"/>
    </inertial>
  </link>
</robot>
