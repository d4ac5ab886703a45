# eic_physical_designed.yaml: test/data/robots/cartpole/eic_physical.yaml with gains designed by peic_design (include/peic/control/design.hpp):
#   test/data/robots/cartpole/eic_physical.yaml --out test/data/robots/cartpole/eic_physical_designed.yaml --quiet
# spectral radius 0.981371, gain margins x0.544381 .. x4.91887, delay margin 22.9506 ms
name: cartpole_eic_physical_designed
robot: robot.yaml
controller:
  law: eic
  model: physical
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 0.5, derivative: neglect}
  gains:
    kp1: [{k0: 18.87, k1: 0, min: 18.87, max: 18.87}]
    kd1: [{k0: 3.002, k1: 0, min: 3.002, max: 3.002}]
    kp2: [{k0: 1439, k1: 0, min: 1439, max: 1439}]
    kd2: [{k0: 174.5, k1: 0, min: 174.5, max: 174.5}]
rate_hz: 200
duration_s: 20
reference_ramp_s: 2.0
trajectory:
  - terms: [{amplitude: 0.2, omega: 1.0}]
