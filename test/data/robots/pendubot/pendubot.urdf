<?xml version="1.0"?>
<!--
  Pendubot: a planar two-link arm in a vertical plane (gravity in the plane of motion), an
  actuated shoulder and an UNACTUATED elbow, balanced with both links upright.
  Shoulder: theta1 about +y, 0 = link 1 upright. Elbow: theta2 about +y, relative to link 1.
  Link 1: 0.25 m, 0.4 kg (uniform rod plus the elbow bearing). Link 2: 0.4 m, 0.15 kg rod.
-->
<robot name="pendubot">
  <mujoco>
    <compiler discardvisual="true" inertiafromgeom="false" balanceinertia="false"/>
  </mujoco>

  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
  </link>

  <joint name="shoulder" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.01" friction="0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.14" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0001"/>
    </inertial>
  </link>

  <joint name="elbow" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.001" friction="0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
</robot>
