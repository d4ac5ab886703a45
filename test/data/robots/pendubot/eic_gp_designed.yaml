# eic_gp_designed.yaml: eic_gp.yaml with its stabilizer eic_physical_designed.yaml and gains designed by
#   peic_design (include/peic/control/design.hpp) on its rough model + the GP learned under that stabilizer,
#   the search started from eic_physical_designed.yaml's gains:
#   peic_learn --config (that file) --out G.gpm; peic_design (that file) --gp-model G.gpm --points 4 --sim-duration 6
# spectral radius 0.995358, gain margins x0.511982 .. x6.3798, delay margin 6.31266 ms
name: pendubot_eic_gp_designed
robot: robot.yaml
controller:
  law: eic
  model: gp
  nominal: rough
  gp_model: pendubot_rough.gpm
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 0.5, derivative: neglect}
  gains:
    kp1: [{k0: 15.65, k1: 0, min: 15.65, max: 15.65}]
    kd1: [{k0: 2.568, k1: 0, min: 2.568, max: 2.568}]
    kp2: [{k0: 1487, k1: 0, min: 1487, max: 1487}]
    kd2: [{k0: 153.3, k1: 0, min: 153.3, max: 153.3}]
rate_hz: 400
duration_s: 20
reference_ramp_s: 2.0
trajectory:
  - terms: [{amplitude: 0.3, omega: 1.0}]
excitation:
  mode: closed_loop
  stabilizer: test/data/robots/pendubot/eic_physical_designed.yaml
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
