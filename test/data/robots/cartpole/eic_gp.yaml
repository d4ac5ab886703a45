# Cart-pole, GP-enhanced EIC: the rough nominal model of robot.yaml
# (nominal_models.rough) plus a GP of its error, trained by
#   peic_learn --config test/data/robots/cartpole/eic_gp.yaml --out cartpole_rough.gpm
# on the same plant and with the same gains as eic_physical.yaml.
name: cartpole_eic_gp
robot: robot.yaml
controller:
  law: eic
  model: gp
  nominal: rough
  gp_model: cartpole_rough.gpm     # relative to --repo; the tests pass --gp-model
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 0.5, derivative: neglect}
  # The external loop (the cart) slow against the internal one (the pole): with
  # kp1 = 2, kd1 = 3 the pole swings to the BEM limit and the input saturates.
  gains:
    kp1: {k0: 1, k1: 0, min: 1, max: 1}
    kd1: {k0: 2, k1: 0, min: 2, max: 2}
    kp2: {k0: 600, k1: 0, min: 600, max: 600}
    kd2: {k0: 50, k1: 0, min: 50, max: 50}
rate_hz: 200
duration_s: 20
reference_ramp_s: 2.0
trajectory:                  # cart x^d = 0.2 sin t m
  - terms: [{amplitude: 0.2, omega: 1.0}]
excitation:
  # The pole falls open-loop: collect on top of the physical-model EIC, with a
  # sum-of-sines input [N] that dominates its feedback part.
  mode: closed_loop
  stabilizer: test/data/robots/cartpole/eic_physical.yaml
  duration_s: 40
  settle_s: 0.0
  reference_scale: 1.25
  input:
    - terms: [{amplitude: 2.0, omega: 2.3}, {amplitude: 1.6, omega: 5.9, phase: 0.7}, {amplitude: 1.2, omega: 11.3, phase: 2.1}, {amplitude: 1.0, omega: 19.7, phase: 4.0}]
  savgol_window_s: 0.1
  savgol_order: 3
  max_points: 2000
  sparse: vfe
  num_basis: 200
  restarts: 2
  max_iterations: 200
  normalize: true
  qdd_inputs: auto
  validation: {block_s: 1.0, every: 5, max_error: [0.25, 0.5], attempts: 3}
