<!--
  Pendubot, the "true" plant for MuJoCo: the geometry, joint names and axes of pendubot.urdf, plus
  what the URDF leaves out or gets wrong (each parameter error at most 15 %):
    * link 1: mass 0.44 kg (+10 %: the elbow encoder), shoulder damping 0.012 N m s (+20 %),
      Coulomb friction 0.01 N m in the shoulder gearbox (frictionloss);
    * link 2: mass 0.165 kg (+10 %), centre of mass 0.19 m from the elbow (-5 %), bearing
      friction 0.001 N m;
  Input: the shoulder TORQUE (actuator "shoulder"), +-4 N m.
  Numerics: timestep 0.0005 s (5 substeps of a 400 Hz control period), Euler.
-->
<mujoco model="pendubot">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.0005" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.7 1"/>
  </default>
  <worldbody>
    <light pos="0 -2 2" dir="0 1 -1"/>
    <geom name="base" type="box" pos="0 0.05 0" size="0.05 0.02 0.05"/>
    <body name="link1" pos="0 0 0">
      <joint name="shoulder" type="hinge" axis="0 1 0" damping="0.012" frictionloss="0.01"/>
      <inertial pos="0 0 0.14" mass="0.44" diaginertia="0.00275 0.00275 0.00011"/>
      <geom name="link1_geom" type="capsule" fromto="0 0 0 0 0 0.25" size="0.012"/>
      <body name="link2" pos="0 0 0.25">
        <joint name="elbow" type="hinge" axis="0 1 0" damping="0.001" frictionloss="0.001"/>
        <inertial pos="0 0 0.19" mass="0.165" diaginertia="0.0022 0.0022 0.00001"/>
        <geom name="link2_geom" type="capsule" fromto="0 0 0 0 0 0.4" size="0.008"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder" joint="shoulder" gear="1" ctrllimited="true" ctrlrange="-4 4"/>
  </actuator>
</mujoco>
