# Cart-pole, model-based EIC: the physical model of robot.yaml's URDF (cart and pole
# masses 10 % light, no rail friction) on the MuJoCo plant of its MJCF.
name: cartpole_eic_physical
robot: robot.yaml
controller:
  law: eic
  model: physical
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
