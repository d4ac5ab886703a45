# eic_physical_designed.yaml: test/data/robots/cartpole/eic_physical.yaml with gains designed by peic_design (include/peic/control/design.hpp):
#   test/data/robots/cartpole/eic_physical.yaml --out test/data/robots/cartpole/eic_physical_designed.yaml --quiet
# spectral radius 0.981277, gain margins x0.544494 .. x4.92344, delay margin 22.9304 ms
name: cartpole_eic_physical_designed
robot: robot.yaml
controller:
  law: eic
  model: physical
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 0.5, derivative: neglect}
  gains:
    kp1: [{k0: 18.86861576, k1: 0, min: 18.86861576, max: 18.86861576}]
    kd1: [{k0: 3.0023556, k1: 0, min: 3.0023556, max: 3.0023556}]
    kp2: [{k0: 1439.325176, k1: 0, min: 1439.325176, max: 1439.325176}]
    kd2: [{k0: 174.5171479, k1: 0, min: 174.5171479, max: 174.5171479}]
rate_hz: 200
duration_s: 20
reference_ramp_s: 2.0
trajectory:
  - terms: [{amplitude: 0.2, omega: 1.0}]
