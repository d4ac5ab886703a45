# eic_physical_designed.yaml: test/data/robots/pendubot/eic_physical.yaml with gains designed by peic_design (include/peic/control/design.hpp):
#   test/data/robots/pendubot/eic_physical.yaml --out test/data/robots/pendubot/eic_physical_designed.yaml --quiet
# spectral radius 0.99305, gain margins x0.577201 .. x8.95336, delay margin 20.0562 ms
name: pendubot_eic_physical_designed
robot: robot.yaml
controller:
  law: eic
  model: physical
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 0.5, derivative: neglect}
  gains:
    kp1: [{k0: 20.09, k1: 0, min: 20.09, max: 20.14}]
    kd1: [{k0: 2.91, k1: 0, min: 2.91, max: 2.914}]
    kp2: [{k0: 1312, k1: 0, min: 1312, max: 1315}]
    kd2: [{k0: 135.3, k1: 0, min: 135.3, max: 135.5}]
rate_hz: 400
duration_s: 20
reference_ramp_s: 2.0
trajectory:
  - terms: [{amplitude: 0.3, omega: 1.0}]
