<!--
  Three-link robotic leg: the "TRUE" PLANT for MuJoCo. Same geometry, joint names and axes as
  models/leg/leg.urdf (the design model), plus what the design leaves out. Every deviation is marked [DEV];
  each mass/COM/inertia error is at most 15 % (checked by peic::sim::check_matches_urdf).
  Joints: yaw (theta1, +z), hip (theta2, -x along the arm), top (theta3, -x, relative, unactuated).
  Inputs: joint torques of actuators "yaw" (+-5 N m) and "hip" (+-15 N m). The top link has no actuator.

  Unmodelled effects in this plant (the URDF/physical model has none of them):
    * Coulomb friction (frictionloss): yaw 0.05, hip 0.08 N m (gearboxes), top 0.003 N m (bearing).
    * 40 % more viscous damping than the design values on every joint.
    * Actuator armature (reflected rotor inertia, not in the design model): yaw 4e-3, hip 3e-3 kg m^2.
    * Mass/COM errors: arm mass and inertia +12 %; link 2 mass -10 %, COM -5 %, inertia -10 %;
      top link mass +8 %, COM -6 %, inertia +8 %. Lengths (joint placements) are as designed.
  Numerics: timestep 0.001 s = 5 substeps per 200 Hz control period; Euler.
-->
<mujoco model="leg">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.7 1"/>
  </default>

  <worldbody>
    <light pos="0 0 2" dir="0 0 -1"/>
    <geom name="base_geom" type="cylinder" pos="0 0 0.15" size="0.04 0.15"/>

    <body name="arm_link" pos="0 0 0.3">
      <!-- damping 0.07 = 0.05 x 1.4 [DEV]; frictionloss 0.05 [DEV]; armature 4e-3 [DEV]; range +-pi. -->
      <joint name="yaw" type="hinge" axis="0 0 1" limited="true" range="-3.14159265 3.14159265"
             damping="0.07" frictionloss="0.05" armature="4e-3"/>
      <!-- mass 1.12 = 1.0 x 1.12 [DEV +12 %: heavier motor]; COM 0.14 as designed; inertia x 1.12. -->
      <inertial pos="0.14 0 0" mass="1.12" diaginertia="5.6e-4 5.6e-3 5.6e-3"/>
      <geom name="arm_geom" type="box" pos="0.1 0 0" size="0.1 0.015 0.015"/>

      <body name="link2" pos="0.2 0 0">
        <!-- damping 0.07 = 0.05 x 1.4 [DEV]; frictionloss 0.08 [DEV]; armature 3e-3 [DEV]; range +-1.2. -->
        <joint name="hip" type="hinge" axis="-1 0 0" limited="true" range="-1.2 1.2"
               damping="0.07" frictionloss="0.08" armature="3e-3"/>
        <!-- mass 0.72 = 0.8 x 0.90 [DEV -10 %]; COM 0.095 = 0.1 x 0.95 [DEV -5 %]; inertia x 0.90. -->
        <inertial pos="0 0 0.095" mass="0.72" diaginertia="2.52e-3 2.52e-3 3.6e-4"/>
        <geom name="link2_geom" type="box" pos="0 0 0.1" size="0.015 0.015 0.1"/>

        <body name="top_link" pos="0 0 0.2">
          <!-- damping 2.8e-3 = 2e-3 x 1.4 [DEV]; frictionloss 0.003 [DEV]; no armature (no motor);
               range +-1.2 (hard stop far outside the balance region). -->
          <joint name="top" type="hinge" axis="-1 0 0" limited="true" range="-1.2 1.2"
                 damping="2.8e-3" frictionloss="0.003"/>
          <!-- mass 2.16 = 2.0 x 1.08 [DEV +8 %]; COM 0.141 = 0.15 x 0.94 [DEV -6 %]; inertia x 1.08.
               True gravity-to-inertia ratio 2.16 g 0.141 / (0.016347 + 2.16 x 0.141^2) = 50.4 s^-2. -->
          <inertial pos="0 0 0.141" mass="2.16" diaginertia="0.016347 0.016347 2.9376e-4"/>
          <geom name="top_geom" type="cylinder" pos="0 0 0.15" size="0.0165 0.15" rgba="0.8 0.3 0.2 1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- Torque motors, ctrl in N m. yaw +-5 N m; hip +-15 N m (2x the worst static hip load, 7.6 N m in this
         plant with link 2 at 1.2 rad and the top link horizontal). -->
    <motor name="yaw" joint="yaw" gear="1" ctrllimited="true" ctrlrange="-5 5"/>
    <motor name="hip" joint="hip" gear="1" ctrllimited="true" ctrlrange="-15 15"/>
  </actuator>
</mujoco>
