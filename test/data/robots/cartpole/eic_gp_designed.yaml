# eic_gp_designed.yaml: eic_gp.yaml with its stabilizer eic_physical_designed.yaml and gains designed by
#   peic_design (include/peic/control/design.hpp) on its rough model + the GP learned under that stabilizer:
#   peic_learn --config (that file) --out G.gpm; peic_design (that file) --gp-model G.gpm --points 4 --sim-duration 6
# spectral radius 0.987869, gain margins x0.5882 .. x5.92109, delay margin 30.7263 ms
name: cartpole_eic_gp_designed
robot: robot.yaml
controller:
  law: eic
  model: gp
  nominal: rough
  gp_model: cartpole_rough.gpm
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 0.5, derivative: neglect}
  gains:
    kp1: [{k0: 11.44, k1: 0, min: 11.44, max: 11.44}]
    kd1: [{k0: 3.51, k1: 0, min: 3.51, max: 3.51}]
    kp2: [{k0: 1053, k1: 0, min: 1053, max: 1053}]
    kd2: [{k0: 149.3, k1: 0, min: 149.3, max: 149.3}]
rate_hz: 200
duration_s: 20
reference_ramp_s: 2.0
trajectory:
  - terms: [{amplitude: 0.2, omega: 1.0}]
excitation:
  mode: closed_loop
  stabilizer: test/data/robots/cartpole/eic_physical_designed.yaml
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
