<mujoco model="m">
  <size nstack="2000000000"/>
  <worldbody><body><joint type="hinge"/><geom size="0.1"/></body></worldbody>
</mujoco>
