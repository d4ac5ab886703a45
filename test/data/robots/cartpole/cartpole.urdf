<?xml version="1.0"?>
<!--
  Cart-pole: an actuated prismatic cart (q1, metres along the rail) carrying an unactuated pole
  (q2, radians from upright). n = 1 actuated, m = 1 unactuated; force input on the cart.
  Proportions of a bench-top cart-pole: 0.8 kg cart, 0.15 kg pole of 0.5 m, pivot 5 cm above the
  cart's centre.
-->
<robot name="cartpole">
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
    <dynamics damping="0.5" friction="0"/>
  </joint>

  <link name="cart_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/>
    </inertial>
  </link>

  <!-- q2: the pole about +y at the pivot; q2 = 0 upright. -->
  <joint name="pole" type="continuous">
    <parent link="cart_link"/>
    <child link="pole_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.002" friction="0"/>
  </joint>

  <link name="pole_link">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.003125" ixy="0" ixz="0" iyy="0.003125" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
</robot>
