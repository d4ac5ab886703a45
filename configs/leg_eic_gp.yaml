# Three-link leg, GP-enhanced plain EIC (eqs. (3)-(6)) on S^gp = leg nominal model
# (Sec. V) + GP residual, eq. (16). q_aa = theta1 (yaw), q_au = theta2 (hip),
# q_u = theta3 = absolute top-link angle (RobotDescription::joint_from_model).
# The GP model is produced by
#   peic_learn --config configs/leg_peic_gp.yaml --out models/gp/leg.gpm
# from the excitation section below (configs/README.md, "Learning pipeline");
# Shares models/gp/leg.gpm with configs/leg_peic_gp.yaml (same nominal, same
# excitation). Expected (paper Fig. 4(c)/(e)): p_a2 = V_2^T q_a is uncontrolled
# (eq. (12b)) and the run drifts out of range.
name: leg_eic_gp
robot: leg
controller:
  law: eic
  model: gp
  nominal: leg_nominal
  gp_model: models/gp/leg.gpm
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 1.0, derivative: reference}
  # The leg gains of configs/leg_peic_physical.yaml (pole analysis, configs/README.md),
  # k = k0 + k1 Sigma on the GP variance of the channel (N^2 m^2), bounded to [min, max].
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
balance_loss_limit: 0.8     # rad, |q3| beyond this ends the run
trajectory:                 # theta1^d = 0.5 sin t, theta2^d = 0.4 sin 3t rad (Sec. V)
  - terms: [{amplitude: 0.5, omega: 1.0}]
  - terms: [{amplitude: 0.4, omega: 3.0}]
# Ramp-in over 3 s (not the physical configs' 1 s), the same for the collection
# (learning.cpp: the stabilizer gets this config's ramp) and for the GP runs, as
# on the Furuta: with 1 s the collection leaves the joint range at ~0.5-1.8 s
# even with 0.1 N m of yaw excitation (measured). Evaluation from t = 2 s.
reference_ramp_s: 3.0
sensors:
  counts_per_rev: [16384, 16384, 16384]   # 14-bit, as configs/leg_peic_physical.yaml
  velocity_cutoff_hz: 50
  noise_std: 0.0
  seed: 1
excitation:
  # The leg falls open-loop: collect on top of the physical-model PEIC.
  # The physical PEIC tolerates very little added torque (its own u already
  # varies by ~2 N m from step to step): with the 3 s ramp, sum-of-sines x1.0
  # fails at 1.3 s, x0.3 at 3.5 s, hip-only x0.3 at 24 s, yaw-only x0.5 at 3.5 s;
  # x0.2, x0.15, x0.1 and yaw-only x0.3 run the whole 30 s (measured). Used:
  # the original sum-of-sines x0.15 (peaks ~0.1 / 0.18 N m).
  # The model trained from this collection serves the GP-PEIC
  # (configs/leg_peic_gp.yaml; ctest LegGp.* trains and runs it for seeds 1 and 2)
  # and this plain EIC, which leaves the joint range within the first second
  # (Fig. 4(c)/(e): p_a2 uncontrolled).
  mode: closed_loop
  stabilizer: configs/leg_peic_physical.yaml
  duration_s: 30
  settle_s: 0.0
  reference_scale: 1.0
  # Sum-of-sines torque added to the stabilizer's u [N m] (yaw, hip).
  input:
    - terms: [{amplitude: 0.045, omega: 2.3}, {amplitude: 0.0375, omega: 5.9, phase: 0.7}, {amplitude: 0.03, omega: 11.3, phase: 2.1}]
    - terms: [{amplitude: 0.075, omega: 1.7, phase: 1.3}, {amplitude: 0.06, omega: 4.9, phase: 0.4}, {amplitude: 0.045, omega: 9.7, phase: 3.0}]
  savgol_window_s: 0.1      # 21 samples at 200 Hz, cubic
  savgol_order: 3
  max_points: 1500
  sparse: vfe
  num_basis: 150
  restarts: 1
  max_iterations: 150
  normalize: true
  qdd_inputs: auto          # every channel on qdd_a (qdd_u zero weight)
  validation: {block_s: 1.0, every: 5, max_error: [0.2, 0.25, 0.25], attempts: 3}   # as leg_peic_gp.yaml
