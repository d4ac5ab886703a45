# Pendubot, model-based EIC: the physical model of robot.yaml's URDF (link masses
# 10 % light, no gearbox friction) on the MuJoCo plant of its MJCF.
name: pendubot_eic_physical
robot: robot.yaml
controller:
  law: eic
  model: physical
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
