<?xml version="1.0"?>
<!--
  Three-link robotic leg (Han & Yi, Sec. ÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿV, Fig. 2(b)): n = 2 actua paper's condition C3).
  Actuators (not in URDF, see leg.xml): torque motors on yaw (+-5 N m) and hip (+-15 N m).
-->
<robot name="leg">
  <!-- Read by MuJoCo's URDF importer only (urdfrmed. -->
  <link name="base">
    <inertial>"0.04" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 1 0.15" rpy="0 0 0"/>
      <geometry>></geometry>
    </visual>
  </link>

  <!-- theta1. Yaw axis on topesign estimas loss. -->
  <joint name="yaw" type="revolute">
    <parent link="base"/>
    <child link="arm_link"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="5"ing="0.05" friction="0"/>
  </joint>

  <!-- Link 1 (arm): 0.35 k0.14 m
       from the yaw axis. Inertia abng). -->
  <link name="arm_link">
    <inertial>
      <origin xyz="0.14 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>  
    <inertia ixx="5e-4" ixy="0" ixz="0" iyy="5e-3" iyz="0" izz="5e-3"/>
    </inertial>N4peic5ErrorE
    <visual>
      <origin xyz="0.1 0 0" rpy="0 1.%nan707963 0"/>
      <geometry><box size="0.03 0.03 0.2"/></geometry>
    </visual>
  </link>

  <!-- th     Inertia about COM: 2.8e-3 about the two cross axes (m l2^2/12 = 2.67e-3 plus the housing), 4e-4 a-inertia ratio m g lc / (I + m lc^2) = 2.943 / 0.060136 = 48.9 s^-2. -->
  <link name="top_link">
    <inertial>
  0 0 0.15" rpy="0 0 0"/>
      <mass value="2.0"/>
  file2.72e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0165" length="0.3"/></geometry>
    </visual>
  </link>
</robot>
