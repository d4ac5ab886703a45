<?xml version="1.0"?>
<!--
  Three-link robotic leg (Han & Yi, Sec. V, Fig. 2(b)): n = 2 actuated (yaw, hip), m = 1 unactuated (top).
  DESIGN model: the CAD/design values the physical (URDF) model knows. The paper gives no physical
  parameters for this robot; the values below are peic's own design, chosen so that
    (i)  the top link is an inverted pendulum with m3 g lc3 / (I3 + m3 lc3^2) = 48.9 s^-2 (about 50);
    (ii) the paper's nominal model D = [[0.15, 0.025c2, 0.025c3], [., 0.15, 0.05c23], [., ., 0.1]] is a fair but
         imperfect approximation: true diagonal of D at upright = 0.137, 0.271, 0.060 (within a factor 2 of
         0.15, 0.15, 0.1); the couplings differ in size and structure, and the nominal gravity terms are far
         below the real ones (the GP learns the difference).
  Layout:
    yaw  theta1: about the vertical +z axis at the base (no gravity torque).
    arm  (link 1) extends radially along +x of the yaw frame, r1 = 0.2 m.
    hip  theta2: at the arm tip, horizontal axis ALONG the arm; link 2 swings in the plane perpendicular to the
         arm; theta2 = 0: link 2 straight up.
    top  theta3: at link 2's tip, axis parallel to the hip axis, angle relative to link 2; theta3 = 0: top link
         aligned with link 2 (upright when theta2 = 0). Unactuated.
  Axis directions: hip and top point along -x (from the arm tip back toward the yaw axis). With yaw about +z this
  makes D12, D13, D23 POSITIVE near upright, the signs of the paper's nominal model (with +x they would be
  negative: the sign is a convention, the magnitudes are not bent to fit).
  This layout gives D13 = m3 r1 lc3 cos(theta2+theta3) and D23 = I3 + m3 lc3^2 + m3 l2 lc3 cos(theta3): both
  nonzero, so ker(D_ua) is not constant (the paper's condition C3).
  Actuators (not in URDF, see leg.xml): torque motors on yaw (+-5 N m) and hip (+-15 N m).
-->
<robot name="leg">
  <!-- Read by MuJoCo's URDF importer only (urdfdom ignores it): same numbers as urdfdom sees. -->
  <mujoco>
    <compiler discardvisual="true" inertiafromgeom="false" balanceinertia="false"/>
  </mujoco>

  <!-- Static base column, fixed to the world; mass only so the link is well formed. -->
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.3"/></geometry>
    </visual>
  </link>

  <!-- theta1. Yaw axis on top of a 0.3 m column (height does not matter for a vertical axis).
       range +-pi (document: cable wrap of a real yaw stage); effort 5 N m = yaw motor limit.
       damping 0.05 N m s/rad: design estimate for a geared motor's bearing + gear viscous loss. -->
  <joint name="yaw" type="revolute">
    <parent link="base"/>
    <child link="arm_link"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="5" velocity="10"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>

  <!-- Link 1 (arm): 0.35 kg aluminium beam (0.2 m) + 0.65 kg hip gear motor near its tip: 1.0 kg, COM 0.14 m
       from the yaw axis. Inertia about its COM: 5e-3 kg m^2 about the vertical and the horizontal cross axes,
       5e-4 about the beam axis (motor housing). -->
  <link name="arm_link">
    <inertial>
      <origin xyz="0.14 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="5e-4" ixy="0" ixz="0" iyy="5e-3" iyz="0" izz="5e-3"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0" rpy="0 1.5707963 0"/>
      <geometry><box size="0.03 0.03 0.2"/></geometry>
    </visual>
  </link>

  <!-- theta2. At the arm tip, r1 = 0.2 m. Axis -x (along the arm, pointing back to the yaw axis, see header).
       range +-1.2 rad: mechanical stops keep link 2 above horizontal with margin.
       effort 15 N m: about 2x the worst static hip load (7.3 N m with link 2 at 1.2 rad and the top link
       horizontal). damping 0.05 N m s/rad: design estimate as for yaw. -->
  <joint name="hip" type="revolute">
    <parent link="arm_link"/>
    <child link="link2"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.2" upper="1.2" effort="15" velocity="10"/>
    <dynamics damping="0.05" friction="0"/>
  </joint>

  <!-- Link 2: aluminium link l2 = 0.2 m with the top bearing housing, 0.8 kg, COM at 0.1 m (mid-length).
       Inertia about COM: 2.8e-3 about the two cross axes (m l2^2/12 = 2.67e-3 plus the housing), 4e-4 about
       its long axis. -->
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="2.8e-3" ixy="0" ixz="0" iyy="2.8e-3" iyz="0" izz="4e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.2"/></geometry>
    </visual>
  </link>

  <!-- theta3. At link 2's tip (0.2 m), axis parallel to the hip axis (-x), relative angle. Unactuated.
       range +-1.2 rad: soft stops (model range; the balance-loss limit is a controller matter).
       damping 2e-3 N m s/rad: a ball bearing, design estimate. -->
  <joint name="top" type="revolute">
    <parent link="link2"/>
    <child link="top_link"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="20"/>
    <dynamics damping="2e-3" friction="0"/>
  </joint>

  <!-- Top link: the inverted pendulum. Steel rod, length 0.3 m, diameter 33 mm: 2.0 kg, COM 0.15 m.
       Inertia about COM: m (3 r^2 + L^2)/12 = 0.015136 about the cross axes, m r^2/2 = 2.72e-4 about the rod.
       Gravity-to-inertia ratio m g lc / (I + m lc^2) = 2.943 / 0.060136 = 48.9 s^-2. -->
  <link name="top_link">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.015136" ixy="0" ixz="0" iyy="0.015136" iyz="0" izz="2.72e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0165" length="0.3"/></geometry>
    </visual>
  </link>
</robot>
