# Three-link leg, PEIC (eqs. (23)-(25)) with the physical (URDF) model.
# q_aa = theta1 (yaw), q_au = theta2 (hip), q_u = theta3 = absolute top-link
# angle from the vertical (= hip + top joint; RobotDescription::joint_from_model).
name: leg_peic_physical
robot: leg
controller:
  law: peic
  model: physical
  balance_coords: [1]
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 1.0, derivative: neglect}
  # Not the paper's (15, 3, 25, 5.5): unstable on this leg with derivative: neglect,
  # also with the internal loop 2x or 4x faster, and with derivative: implicit on
  # the true-parameter plant (test Poles.Leg*, configs/README.md). Chosen by pole placement of
  # the q_au/q_u zero dynamics near s = -10 (configs/README.md); the q_au gains
  # are NOT variance-scheduled (larger ones destabilize the zero dynamics),
  # q_aa and the internal loop use the paper's k1 terms.
  gains:
    kp1: [{k0: 50, k1: 20, min: 50, max: 70}, {k0: 12.5, k1: 0, min: 12.5, max: 12.5}]
    kd1: [{k0: 14, k1: 10, min: 14, max: 24}, {k0: 5, k1: 0, min: 5, max: 5}]
    kp2: {k0: 800, k1: 20, min: 800, max: 820}
    kd2: {k0: 120, k1: 10, min: 120, max: 130}
plant:
  urdf: models/leg/leg.urdf
  mjcf: models/leg/leg.xml
rate_hz: 200
duration_s: 30
input_limits: [5, 15]       # N m (= MJCF ctrlrange)
balance_loss_limit: 0.8     # rad, |q3| (absolute top-link tilt) beyond this ends the run
trajectory:                 # theta1^d = 0.5 sin t, theta2^d = 0.4 sin 3t rad (Sec. V)
  - terms: [{amplitude: 0.5, omega: 1.0}]
  - terms: [{amplitude: 0.4, omega: 3.0}]
# The robot starts at rest; the reference starts with 0.5 and 1.2 rad/s. It is
# multiplied by a quintic smoothstep over the first second (trajectory.hpp),
# the same for every controller; evaluation starts at t = 2 s.
reference_ramp_s: 1.0
sensors:
  counts_per_rev: [16384, 16384, 16384]   # chosen: 14-bit (see configs/README.md, "Leg sensors")
  velocity_cutoff_hz: 50
  noise_std: 0.0
  seed: 1
