# Pendubot, GP-enhanced EIC: the rough nominal model of robot.yaml
# (nominal_models.rough) plus a GP of its error, trained by
#   peic_learn --config test/data/robots/pendubot/eic_gp.yaml --out pendubot_rough.gpm
# on the same plant and with the same gains as eic_physical.yaml.
name: pendubot_eic_gp
robot: robot.yaml
controller:
  law: eic
  model: gp
  nominal: rough
  gp_model: pendubot_rough.gpm     # relative to --repo; the tests pass --gp-model
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 0.5, derivative: neglect}
  # The external loop (the shoulder) slow against the internal one (link 2): with
  # kp1 = kd1 = 4, or kp2 = 800, kd2 = 60, link 2 falls within 3 s; with kp1 = 2,
  # kd1 = 3 the GP-EIC's link 2 oscillates (|e_u| 0.035 rad against 0.001).
  gains:
    kp1: {k0: 1, k1: 0, min: 1, max: 1}
    kd1: {k0: 2, k1: 0, min: 2, max: 2}
    kp2: {k0: 400, k1: 0, min: 400, max: 400}
    kd2: {k0: 40, k1: 0, min: 40, max: 40}
rate_hz: 400
duration_s: 20
reference_ramp_s: 2.0
trajectory:                  # shoulder theta1^d = 0.3 sin t rad
  - terms: [{amplitude: 0.3, omega: 1.0}]
excitation:
  # The pole falls open-loop: collect on top of the physical-model EIC, with a
  # sum-of-sines input [N m] that dominates its feedback part.
  mode: closed_loop
  stabilizer: test/data/robots/pendubot/eic_physical.yaml
  duration_s: 40
  settle_s: 0.0
  reference_scale: 1.0
  input:
    - terms: [{amplitude: 0.1, omega: 2.3}, {amplitude: 0.08, omega: 5.9, phase: 0.7}, {amplitude: 0.06, omega: 11.3, phase: 2.1}, {amplitude: 0.05, omega: 19.7, phase: 4.0}]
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
