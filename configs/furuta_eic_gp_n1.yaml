# Furuta pendulum, GP-enhanced EIC with the time-varying nominal model S^n1
# (Sec. V, Table I column S^n1). The GP model is produced by
#   peic_learn --config configs/furuta_eic_gp_n1.yaml --out models/gp/furuta_n1.gpm
# from the excitation section below (configs/README.md, "Learning pipeline").
name: furuta_eic_gp_n1
robot: furuta
controller:
  law: eic
  model: gp
  nominal: furuta_n1
  gp_model: models/gp/furuta_n1.gpm
  bem: {max_iterations: 20, time_budget_s: 5.0e-4, limit: 0.6, derivative: neglect}
  # The paper's Furuta gains k = k0 + k1 Sigma (Sec. V), Sigma the GP variance of
  # the channel (H_a^e: V^2, H_u^e: the nominal's units^2), bounded to [k0, k0 + k1].
  gains:
    kp1: {k0: 10, k1: 50, min: 10, max: 60}
    kd1: {k0: 3, k1: 10, min: 3, max: 13}
    kp2: {k0: 1000, k1: 500, min: 1000, max: 1500}
    kd2: {k0: 100, k1: 200, min: 100, max: 300}
plant:
  urdf: models/furuta/furuta.urdf
  mjcf: models/furuta/furuta.xml
rate_hz: 400
duration_s: 30
# Ramp-in of the reference over the first 3 s (trajectory.hpp), the same for the
# collection and for the physical-model EIC it is compared with (furuta_gp_test).
# Still needed with the Newton row solve: with 1 s the GP-EIC overshoots the arm
# during the ramp (qd1 ~ 3 rad/s, outside the data), the BEM jumps to a spurious
# root and it falls at ~0.7 s for 5 of 6 models (S^n1/S^n2, peic_learn seeds 1-3);
# with 3 s every one of them stays up for 30 s (measured, see configs/README.md).
reference_ramp_s: 3.0
input_limits: [10]
balance_loss_limit: 0.3
trajectory:                 # theta1^d = 0.5 sin t + 0.3 sin 1.5t rad (Sec. V)
  - terms: [{amplitude: 0.5, omega: 1.0}, {amplitude: 0.3, omega: 1.5}]
sensors:
  counts_per_rev: [4096, 4096]
  velocity_cutoff_hz: 50
  noise_std: 0.0
  seed: 1
excitation:
  # The pendulum falls open-loop: collect on top of the physical-model EIC.
  mode: closed_loop
  stabilizer: configs/furuta_eic_physical.yaml
  duration_s: 40
  settle_s: 0.0             # keep the start: the ramp-in transient is data the test visits
  # Collection reference: the tracking reference x 1.25 (|theta1| <= 1 rad), so the
  # data cover the region the 30 s run visits, with margin.
  reference_scale: 1.25
  # Sum-of-sines voltage added to the stabilizer's u [V]: it must dominate the
  # feedback part of u, or the closed-loop correlation between u and the
  # (noisy) qdd estimate biases the learned inertia (measured: 0.6 V peaks gave
  # an H_a^e slope in qdd1 twice the true one and an unstable GP-EIC).
  input:
    - terms: [{amplitude: 1.5, omega: 2.3}, {amplitude: 1.2, omega: 5.9, phase: 0.7}, {amplitude: 1.0, omega: 11.3, phase: 2.1}, {amplitude: 0.8, omega: 19.7, phase: 4.0}]
  savgol_window_s: 0.1      # 41 samples at 400 Hz, cubic (configs/README.md)
  savgol_order: 3
  max_points: 2000          # N: rows given to the GP fit (uniform in time)
  sparse: vfe               # Titsias VFE: M inducing points from the data, all N rows in the fit
  num_basis: 200            # M per channel (the loop's budget: <= 400)
  restarts: 2
  max_iterations: 200
  normalize: true
  qdd_inputs: auto          # every channel on qdd_a (qdd_u zero weight), see configs/README.md
  # Held-out validation (configs/README.md, "Held-out validation"): 1 s of every 5 s is
  # never trained on; each channel's RMS error there, relative to its RMS target, must be
  # within max_error (He_a0, He_u0), else refit (other seed, one more restart), at most
  # `attempts` fits, then refused. Measured: fits that hold 0.08-0.18 / 0.06-0.40; a GP
  # at its prior mean (learned nothing) 1.0 / 0.41-1.0.
  validation: {block_s: 1.0, every: 5, max_error: [0.25, 0.5], attempts: 3}
