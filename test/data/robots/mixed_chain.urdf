<?xml version="1.0"?>
<!--
  A test chain only (not a robot to control): revolute, prismatic along a tilted axis in a rotated
  frame, revolute, prismatic; principal inertias in rotated inertial frames (full tensors in the
  body frames) and offset centres of mass, so that every term of the rigid-body algorithms for
  both joint types is exercised against MuJoCo. (Non-diagonal <inertia> entries would make
  MuJoCo diagonalize them iteratively, to about 1e-10.)
-->
<robot name="mixed_chain">
  <mujoco>
    <compiler discardvisual="true" inertiafromgeom="false" balanceinertia="false"/>
  </mujoco>
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.05 -0.02 0.3" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="5"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.1 0.02 -0.01" rpy="0.2 0.1 0"/><mass value="0.7"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.003"/></inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0.05" rpy="0.3 0.4 -0.5"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-0.3" upper="0.4" effort="50" velocity="2"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0.03 -0.05 0.08" rpy="-0.1 0.3 0.2"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.0025"/></inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.1 0.15" rpy="-0.2 0.1 0.6"/>
    <axis xyz="1 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="5"/>
  </joint>
  <link name="l3">
    <inertial><origin xyz="0 0.04 0.2" rpy="0 0 0.3"/><mass value="0.3"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.0035" iyz="0" izz="0.0006"/></inertial>
  </link>
  <joint name="j4" type="prismatic">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0 0 0.3" rpy="0 0.5 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.2" effort="50" velocity="2"/>
  </joint>
  <link name="l4">
    <inertial><origin xyz="0.02 0 0.05" rpy="0 0 0"/><mass value="0.2"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0002"/></inertial>
  </link>
</robot>
