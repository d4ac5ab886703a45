# furuta_lqr_physical.yaml: configs/furuta_eic_physical.yaml with LQR weights designed by peic_design (include/peic/control/design.hpp):
#   configs/furuta_eic_physical.yaml --law lqr --out configs/furuta_lqr_physical.yaml --quiet
# spectral radius 0.992236, gain margins x0.212291 .. x4.26668, delay margin 16.4043 ms
name: furuta_lqr_physical
robot: furuta
controller:
  law: lqr
  model: physical
  bem: {max_iterations: 20, time_budget_s: 5.0e-4, limit: 0.6, derivative: neglect}
  lqr:
    q: [22.25, 11.11, 1.108, 4.938]
    r: [0.546]
plant:
  urdf: models/furuta/furuta.urdf
  mjcf: models/furuta/furuta.xml
rate_hz: 400
duration_s: 30
reference_ramp_s: 3.0
input_limits: [10]
balance_loss_limit: 0.3
trajectory:
  - terms: [{amplitude: 0.5, omega: 1.0}, {amplitude: 0.3, omega: 1.5}]
sensors:
  counts_per_rev: [4096, 4096]
  velocity_cutoff_hz: 50
  noise_std: 0.0
  seed: 1
