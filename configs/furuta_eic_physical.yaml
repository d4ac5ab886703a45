# Furuta pendulum, EIC with the physical (URDF + SRV02 catalog drive) model:
# the paper's "model-based" comparison row of Table I.
name: furuta_eic_physical
robot: furuta
controller:
  law: eic
  model: physical
  bem: {max_iterations: 20, time_budget_s: 5.0e-4, limit: 0.6, derivative: neglect}
  # The paper's Furuta gains (Sec. V); without a GP the variances are 0 and
  # k = k0. Bounds: [k0, k0 + k1 * 1 V^2]. Poles: configs/README.md.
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
# The reference ramps in over 3 s, as in the GP runs it is compared with in
# Table I (one ramp for every controller of the table; statistics after it).
reference_ramp_s: 3.0
input_limits: [10]          # V, the amplifier range (= MJCF ctrlrange)
balance_loss_limit: 0.3     # rad, |theta2| beyond this ends the run
trajectory:                 # theta1^d = 0.5 sin t + 0.3 sin 1.5t rad (Sec. V)
  - terms: [{amplitude: 0.5, omega: 1.0}, {amplitude: 0.3, omega: 1.5}]
sensors:
  counts_per_rev: [4096, 4096]   # Quanser encoders, 1024 lines quadrature
  velocity_cutoff_hz: 50         # Quanser derivative filter 2 pi 50 rad/s
  noise_std: 0.0
  seed: 1
