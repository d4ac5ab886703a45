<!--
  Furuta (rotary inverted) pendulum, Quanser SRV02 (high gear) + ROTPEN: the "TRUE" PLANT for MuJoCo.
  Same geometry, joint names and axis conventions as models/furuta/furuta.urdf (the catalog model), plus
  what the catalog leaves out. Every deviation from the catalog is marked [DEV] with its size; each
  parameter error is at most 15 % (peic::sim::check_matches_urdf checks masses and lengths against the
  URDF with that tolerance).

  theta1 = joint "arm" about +z; theta2 = joint "pendulum" about +x along the arm, 0 = upright.
  Input: motor VOLTAGE (ctrl of actuator "arm"), +-10 V.

  Unmodelled effects in this plant (the catalog/physical model has none of them):
    * Coulomb friction: frictionloss 0.1 N m at the arm (gearbox + brushes; SRV02 needs roughly 0.1 N m,
      about 0.8 V, to break away), 0.002 N m at the pendulum bearing.
    * 40 % more viscous damping than the catalog's 2.4e-3 N m s/rad on both joints (Quanser's own Beq for the
      SRV02 is 15e-3, so the catalog figure is optimistic).
    * Parameter errors: pendulum mass +10 %, pivot-COM distance -8 %, pendulum inertia about its COM +10 %,
      arm inertia about its COM +12 %, reflected motor inertia (armature) +12 %, motor gain -10 %.
  Numerics: timestep 0.0005 s = 5 physics substeps per 400 Hz control period; Euler (joint damping is
  integrated implicitly by MuJoCo's Euler; the back-EMF term is explicit but its time constant,
  about 0.01/0.062 = 0.16 s, is far above the step).
-->
<mujoco model="furuta">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.0005" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.7 1"/>
  </default>

  <worldbody>
    <light pos="0 0 2" dir="0 0 -1"/>
    <!-- Static SRV02 housing (visual only). -->
    <geom name="base_geom" type="box" pos="0 0 0.05" size="0.05 0.05 0.05"/>

    <!-- Output shaft height 0.1 m, as in the URDF. -->
    <body name="arm_link" pos="0 0 0.1">
      <!-- damping 3.36e-3 = 2.4e-3 [ROTPEN] x 1.4 [DEV +40 %].
           frictionloss 0.1 N m [DEV, not in catalog].
           armature 2.3296e-3 = Jeq 2.08e-3 [SRV02, computed] x 1.12 [DEV +12 %]: reflected rotor + gear
           inertia, the motor part of the catalog model (in peic it is in the drive, not the URDF link).
           range +-pi as in the URDF. -->
      <joint name="arm" type="hinge" axis="0 0 1" limited="true" range="-3.14159265 3.14159265"
             damping="3.36e-3" frictionloss="0.1" armature="2.3296e-3"/>
      <!-- mass 0.257 kg, COM 0.0619 m [MECA482] (unchanged: weighed and measured).
           inertia about COM 1.11776e-3 = 9.98e-4 [ROTPEN] x 1.12 [DEV +12 %]; long-axis 2e-5 as URDF. -->
      <inertial pos="0.0619 0 0" mass="0.257" diaginertia="2e-5 1.11776e-3 1.11776e-3"/>
      <geom name="arm_geom" type="capsule" fromto="-0.01 0 0 0.2159 0 0" size="0.006"/>

      <!-- Pendulum axis at the arm tip, Lr = 0.2159 m [ROTPEN] (geometry is accurate: unchanged). -->
      <body name="pendulum_link" pos="0.2159 0 0">
        <!-- damping 3.36e-3 = 2.4e-3 [ROTPEN] x 1.4 [DEV +40 %]; frictionloss 0.002 N m [DEV].
             range +-pi/2 as in the URDF (a hard stop far outside the balance region). -->
        <joint name="pendulum" type="hinge" axis="1 0 0" limited="true" range="-1.5707963 1.5707963"
               damping="3.36e-3" frictionloss="0.002"/>
        <!-- mass 0.1397 = 0.127 [ROTPEN] x 1.10 [DEV +10 %: e.g. the encoder coupling and set screw].
             COM 0.14352 = 0.156 [ROTPEN] x 0.92 [DEV -8 %].
             inertia about COM 1.32e-3 = 1.2e-3 x 1.10 [DEV +10 %, scales with the mass]; long axis
             1.54e-6 = 1.4e-6 x 1.10. -->
        <inertial pos="0 0 0.14352" mass="0.1397" diaginertia="1.32e-3 1.32e-3 1.54e-6"/>
        <geom name="pendulum_geom" type="capsule" fromto="0 0 -0.0125 0 0 0.3245" size="0.00475"
              rgba="0.8 0.3 0.2 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- SRV02 DC motor, voltage input:  tau = eta_g Kg eta_m kt (V - Kg km qdot1) / Rm  [SRV02].
         Catalog K_v = 0.90 x 70 x 0.69 x 7.68e-3 / 2.6 = 0.12840 N m/V.
         gainprm 0.11556332 = K_v x 0.90 [DEV -10 % motor gain: efficiency/torque constant below catalog].
         biasprm[2] = -0.062126842 = -(0.11556332 x Kg km) with Kg km = 70 x 7.68e-3 = 0.5376 V s/rad (back-EMF).
         biastype="affine" is required, otherwise MuJoCo 2.2 ignores biasprm.
         ctrlrange +-10 V: the amplifier's output range (VoltPAQ, gain 1); MuJoCo clamps ctrl to it. -->
    <general name="arm" joint="arm" gear="1" ctrllimited="true" ctrlrange="-10 10"
             gaintype="fixed" gainprm="0.11556332" biastype="affine" biasprm="0 0 -0.062126842"/>
  </actuator>
</mujoco>
