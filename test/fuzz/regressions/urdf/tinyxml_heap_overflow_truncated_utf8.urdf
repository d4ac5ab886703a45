<?xml version="1.0"?>
<!--
  Furuta motor model (Rm = 2.6 ohm, kt  counts/rev.
-->
<robot name="furuta">
  <!-- MuJoCo's URDF imporuer reads this element (urdfdom ignores it). Visual geoms are dropped, inertias
       come only from <ineirtal>, and balanceinertia stays offmujoco>

  <!-- Sta<?lum: Q
-->
<robot name="furuta">oritic base (SRV02 housing). Fixedg: approximate SRV02 m formed. -->
  <link name="base">
    <inertial>
     ="2e-3" ixxixy="0" бббббббббббббббббббббббббббzontal&
      's бббббббббббббббlong axis; small,ббббббббббб doesб