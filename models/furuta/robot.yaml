# The Furuta pendulum (Quanser SRV02 + rotary pendulum) as data: the same robot
# as the built-in `robot: furuta` (RobotFile.PaperRobotsAsDataAreTheBuiltIns).
# Catalog values: Quanser SRV02 and ROTPEN user manuals (see models/README.md).
name: furuta
urdf: furuta.urdf
mjcf: furuta.xml
joints:
  - name: arm
    actuated: true
    # SRV02: 2.6 ohm armature, k_t = k_m = 7.68e-3, gears 70:1 at 90 %, motor 69 %,
    # Jeq 2.08e-3 kg m^2 at the load; the input is the amplifier voltage [V]
    drive: {type: dc_motor, resistance: 2.6, torque_constant: 7.68e-3, back_emf_constant: 7.68e-3,
            gear_ratio: 70, gear_efficiency: 0.9, motor_efficiency: 0.69, armature: 2.08e-3}
    input_limit: 10          # V, the amplifier range (= MJCF ctrlrange)
    encoder: {counts_per_rev: 4096}   # 1024 lines, quadrature
  - name: pendulum           # rad from upright
    encoder: {counts_per_rev: 4096}
velocity_cutoff_hz: 50       # Quanser derivative filter 2 pi 50 rad/s
balance_loss_limit: 0.3      # rad: |theta2| beyond this ends a run as "fell"
