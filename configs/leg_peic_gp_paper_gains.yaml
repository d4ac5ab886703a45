# Three-link leg, GP-enhanced PEIC (eqs. (23)-(25)) on S^gp (eq. (16)) with the
# paper's leg gains (Sec. V) and the implicit BEM derivative in eq. (21)
# (configs/README.md, "Gains and the pole analysis"). Otherwise configs/leg_peic_gp.yaml:
# the same nominal model, GP model file and excitation (the collection runs the
# physical-model stabilizer, whatever this controller's gains), so
#   peic_learn --config configs/leg_peic_gp_paper_gains.yaml --out models/gp/leg.gpm
# learns the same model as leg_peic_gp.yaml.
name: leg_peic_gp_paper_gains
robot: leg
controller:
  law: peic
  model: gp
  nominal: leg_nominal
  gp_model: models/gp/leg.gpm
  balance_coords: [1]
  # derivative: implicit -- qdot_u^e, qddot_u^e of eq. (21) from the implicit-function
  # derivative of Gamma = 0 along the measured state (controller.hpp): with it the
  # paper's gains are stable for a = D33 / (m3 g lc3) below the Routh bound (README).
  bem: {max_iterations: 20, time_budget_s: 1.0e-3, limit: 1.0, derivative: implicit}
  # The paper's leg gains (Sec. V): k_p1 = 15 I + 20 Sigma_a, k_d1 = 3 I + 10 Sigma_a,
  # k_p2 = 25 + 20 Sigma_u, k_d2 = 5.5 + 10 Sigma_u (Sigma: GP variance of the channel).
  gains:
    kp1: {k0: 15, k1: 20}
    kd1: {k0: 3, k1: 10}
    kp2: {k0: 25, k1: 20}
    kd2: {k0: 5.5, k1: 10}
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
  # As configs/leg_peic_gp.yaml (see there): collected on top of the physical-model PEIC.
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
  # Held-out validation as configs/leg_peic_gp.yaml (configs/README.md, "Held-out validation").
  validation: {block_s: 1.0, every: 5, max_error: [0.2, 0.25, 0.25], attempts: 3}
