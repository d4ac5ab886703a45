<?xml version="1.0"?>
<!--
  Furuta (rotary inverted) pendulum: Quanser SRV02 rotary servo (high gear) + ROTPEN pendulum.
  CATALOG / DESIGN model: what the paper's "physical model" (model-based EIC) knows.
  Parsed by peic::load_urdf_chain (urdfdom) and, as an independent cross-check, by MuJoCo's URDF importer.

  Coordinates (Han & Yi, eq. (1)-(2)): q = [theta1 theta2] = [arm pendulum], actuated first.
    arm       theta1: rotation of the arm about the vertical +z axis of the base.
    pendulum  theta2: rotation of the pendulum about +x of the arm frame, the axis ALONG the arm
              (pointing from the motor shaft to the arm tip); theta2 = 0 is upright.
  With the arm along +x and both axes as above, D12 = -mp*Lr*lp*cos(theta2) < 0 at upright:
  the same sign as the paper's nominal S^n1 (D12 = -0.02 c2), i.e. Quanser's workbook convention.

  Sources (models/README.md):
    [SRV02]  Quanser config_srv02.m (2010);  [ROTPEN] Quanser Rotary Pendulum workbook values;
    [MECA482] CSU Chico MECA 482 course file (arm mass and COM).

  NOT in this file: the DC motor + gearbox. The catalog motor model (Rm = 2.6 ohm, kt = km = 7.68e-3,
  Kg = 70, eta_g = 0.90, eta_m = 0.69, reflected inertia Jeq = 2.08e-3 kg m^2) belongs to the drive and
  lives in include/peic/dynamics/physical_model.hpp (peic::furuta_catalog). The arm link below holds
  only the arm's own inertia. Voltage limit +-10 V (VoltPAQ amplifier range), encoder 4096 counts/rev.
-->
<robot name="furuta">
  <!-- MuJoCo's URDF importer reads this element (urdfdom ignores it). Visual geoms are dropped, inertias
       come only from <inertial>, and balanceinertia stays off (its default) so MuJoCo sees the same
       numbers as urdfdom. -->
  <mujoco>
    <compiler discardvisual="true" inertiafromgeom="false" balanceinertia="false"/>
  </mujoco>

  <!-- Static base (SRV02 housing). Fixed to the world; its inertia never enters the dynamics.
       mass 1.2 kg: approximate SRV02 mass, only so the link is well formed. -->
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="2e-3" ixy="0" ixz="0" iyy="2e-3" iyz="0" izz="2e-3"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 0.1"/></geometry>
    </visual>
  </link>

  <!-- theta1. origin z = 0.1 m: height of the SRV02 output shaft (approximate; height does not enter the
       dynamics of a vertical axis). limits +-pi: wide; effort 1.28 N m = 10 V x 0.128 N m/V stall torque.
       damping Br = 2.4e-3 N m s/rad [ROTPEN]. Coulomb friction is unknown in the catalog: 0. -->
  <joint name="arm" type="revolute">
    <parent link="base"/>
    <child link="arm_link"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="1.28" velocity="20"/>
    <dynamics damping="2.4e-3" friction="0"/>
  </joint>

  <!-- Rotary arm. mass mr = 0.257 kg and COM lr = 0.0619 m from the pivot along the arm [MECA482].
       Jr = 9.98e-4 kg m^2 [ROTPEN] is the arm inertia about ITS CENTRE (it equals mr*Lr^2/12), so about the
       pivot Jr + mr*lr^2 = 1.98e-3 kg m^2, which matches the "2.0e-3 about the pivot" copy and the
       voltage-unit D11 = 0.077 of the reference. izz = iyy = 9.98e-4 (thin bar, vertical and horizontal
       bending axes), ixx = 2e-5 (about the bar's long axis; small, does not enter the dynamics). -->
  <link name="arm_link">
    <inertial>
      <origin xyz="0.0619 0 0" rpy="0 0 0"/>
      <mass value="0.257"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="9.98e-4" iyz="0" izz="9.98e-4"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.006" length="0.23"/></geometry>
    </visual>
  </link>

  <!-- theta2. origin x = Lr = 0.2159 m: arm length, pivot to pendulum axis [ROTPEN].
       axis +x (along the arm): gives D12 < 0 at upright (see header). limits +-pi/2 (model range; losing
       balance is the controller's matter). damping Bp = 2.4e-3 N m s/rad [ROTPEN]. -->
  <joint name="pendulum" type="revolute">
    <parent link="arm_link"/>
    <child link="pendulum_link"/>
    <origin xyz="0.2159 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5707963" upper="1.5707963" effort="0" velocity="50"/>
    <dynamics damping="2.4e-3" friction="0"/>
  </joint>

  <!-- Pendulum rod, full length Lp = 0.337 m, upright along +z at theta2 = 0.
       mass mp = 0.127 kg, pivot-COM lp = 0.156 m, Jp = 1.2e-3 kg m^2 about the COM [ROTPEN] about the
       swing axis (ixx) and, by symmetry of a rod, about y (iyy). izz = 1.4e-6 kg m^2 about the rod's long
       axis: mp*r^2/2 for a rod of radius 4.75 mm (3/8 in rod; assumed). -->
  <link name="pendulum_link">
    <inertial>
      <origin xyz="0 0 0.156" rpy="0 0 0"/>
      <mass value="0.127"/>
      <inertia ixx="1.2e-3" ixy="0" ixz="0" iyy="1.2e-3" iyz="0" izz="1.4e-6"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.156" rpy="0 0 0"/>
      <geometry><cylinder radius="0.00475" length="0.337"/></geometry>
    </visual>
  </link>
</robot>
