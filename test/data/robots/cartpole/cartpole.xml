<!--
  Cart-pole, the "true" plant for MuJoCo: the geometry, joint names and axes of cartpole.urdf, plus
  what the URDF leaves out or gets wrong (each parameter error at most 15 %):
    * cart: mass 0.88 kg (+10 %: the belt clamp and the encoder carriage), Coulomb friction 0.3 N on
      the rail (frictionloss), viscous damping 0.6 N s/m (+20 %);
    * pole: mass 0.165 kg (+10 %), pivot-COM distance 0.24 m (-4 %), bearing friction 0.002 N m;
  Input: the cart's motor FORCE (ctrl of actuator "cart"), +-15 N. Travel +-0.8 m.
  Numerics: timestep 0.001 s (5 substeps of a 200 Hz control period), Euler.
-->
<mujoco model="cartpole">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.7 1"/>
  </default>
  <worldbody>
    <light pos="0 -2 2" dir="0 1 -1"/>
    <geom name="rail" type="box" pos="0 0 0.1" size="0.9 0.01 0.01"/>
    <body name="cart_link" pos="0 0 0.1">
      <joint name="cart" type="slide" axis="1 0 0" limited="true" range="-0.8 0.8" damping="0.6"
             frictionloss="0.3"/>
      <inertial pos="0 0 0" mass="0.88" diaginertia="0.0022 0.0033 0.0044"/>
      <geom name="cart_geom" type="box" size="0.06 0.04 0.03"/>
      <body name="pole_link" pos="0 0 0.05">
        <joint name="pole" type="hinge" axis="0 1 0" damping="0.002" frictionloss="0.002"/>
        <inertial pos="0 0 0.24" mass="0.165" diaginertia="0.0033 0.0033 0.00001"/>
        <geom name="pole_geom" type="capsule" fromto="0 0 0 0 0 0.5" size="0.008"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="cart" joint="cart" gear="1" ctrllimited="true" ctrlrange="-15 15"/>
  </actuator>
</mujoco>
