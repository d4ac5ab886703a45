# Cart-pole, described as data (schema: docs/new-robot.md). No source file names it.
# Model order: the actuated cart first, then the unactuated pole; q = theta (no map).
name: cartpole
urdf: cartpole.urdf          # the physical model (the paper's "model-based" controller's)
mjcf: cartpole.xml           # the plant MuJoCo simulates: masses +10 %, rail friction
joints:
  - name: cart               # prismatic, metres along the rail
    actuated: true
    drive: {type: force}     # the motor's force on the cart [N]
    input_limit: 15          # N (= the MJCF ctrlrange)
    encoder: {counts_per_metre: 20000}   # a 50 um linear encoder
  - name: pole               # revolute, radians from upright
    encoder: {counts_per_rev: 65536}   # a 16-bit absolute encoder
velocity_cutoff_hz: 50
balance_loss_limit: 0.5      # rad: |pole| beyond this ends a run as "fell"
nominal_models:
  # A rough rigid-body model: rounded masses, no friction (the GP learns the rest).
  rough: {urdf: cartpole_rough.urdf}
  # Rougher still: the inertia at upright, constant, and the rough model's gravity.
  constant:
    inertia: [[1.2, 0.05], [0.05, 0.0167]]
    gravity_urdf: cartpole_rough.urdf
