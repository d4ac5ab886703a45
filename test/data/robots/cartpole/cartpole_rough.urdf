<?xml version="1.0"?>
<!--
  A rough nominal model of the cart-pole (robot.yaml, nominal_models.rough): rounded numbers a
  user would weigh and measure in a minute -- cart 1.0 kg, pole 0.2 kg with its centre of mass at
  half its 0.5 m length (a uniform rod, I = m L^2 / 12 about the centre), no friction.
-->
<robot name="cartpole_rough">
  <!-- Read by MuJoCo's URDF importer only (urdfdom ignores it): same numbers as urdfdom sees. -->
  <mujoco>
    <compiler discardvisual="true" inertiafromgeom="false" balanceinertia="false"/>
  </mujoco>

  <link name="rail">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
  </link>

  <!-- q1: the cart along the rail (+x), +-0.8 m of travel; damping: the cart's viscous friction. -->
  <joint name="cart" type="prismatic">
    <parent link="rail"/>
    <child link="cart_link"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="20" velocity="5"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="cart_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/>
    </inertial>
  </link>

  <!-- q2: the pole about +y at the pivot; q2 = 0 upright. -->
  <joint name="pole" type="continuous">
    <parent link="cart_link"/>
    <child link="pole_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="pole_link">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.004167" ixy="0" ixz="0" iyy="0.004167" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
</robot>
