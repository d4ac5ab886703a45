# eic_physical_designed.yaml: test/data/robots/pendubot/eic_physical.yaml with gains designed by peic_design (include/peic/control/design.hpp):
#   test/data/robots/pendubot/eic_physical.yaml --out test/data/robots/pendubot/eic_physical_designed.yaml --quiet
# spectral radius 0.993068, gain margins x0.576811 .. x8.93918, delay margin 20.1122 ms
name: pendubot_eic_physical_designed
robot: robot.yaml
controller:
  law: eic
  model: physical
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 0.5, derivative: neglect}
  gains:
    kp1: [{k0: 20.08553692, k1: 0, min: 20.08553692, max: 20.13599738}]
    kd1: [{k0: 2.909982829, k1: 0, min: 2.909982829, max: 2.91363588}]
    kp2: [{k0: 1311.549507, k1: 0, min: 1311.549507, max: 1314.844485}]
    kd2: [{k0: 135.3182558, k1: 0, min: 135.3182558, max: 135.4881277}]
rate_hz: 400
duration_s: 20
reference_ramp_s: 2.0
trajectory:
  - terms: [{amplitude: 0.3, omega: 1.0}]
