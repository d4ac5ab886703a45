// Gains designed from the model (peic_design; configs/README.md, "Designed gains").
//
// The EIC/PEIC gains keep the paper's form k = clamp(k0 + k1 Sigma, min, max), eqs. (19),
// (21), (22), with each PD pair given by a bandwidth and a damping ratio,
// k_p = w^2, k_d = 2 zeta w (external: one pair per actuated coordinate; internal: one per
// unactuated one). The design maximizes the external bandwidths (the geometric mean of w_ext:
// tracking) subject to what limits them, checked on the sampled loop of linearization.hpp at
// points along one period of the reference (q_a = q_a^d(t), q_u = the controller's BEM there):
//   * stability with margin: spectral radius <= exp(-min_decay_rate T), with the modelled
//     delay (default one period), on the design model and on every plant variant (robust:
//     the worst case counts);
//   * gain margin: stable with the loop gain scaled by 1/gain_margin and by gain_margin;
//   * delay margin: stable with delay_margin_s more delay;
//   * encoder noise: the RMS input the quantization noise causes <= noise_fraction u_max;
//   * time-scale separation: w_int >= separation max(w_ext); the rate: w_int <= rate_fraction 2 pi rate;
//   * the input: the peak |u| of the design model's sampled closed loop along the reference
//     (ramp and one period; the sensors' quantization and filter, the delay) <= (1 -
//     disturbance_margin) u_max.
// The schedule: k0 is the design; max is the largest scaling of the same bandwidths that still
// meets every limit (every gain in [k0, max] is checked at both ends); k1 = (max - k0) /
// Sigma_prior with Sigma_prior the GP's prior variance of the channel, so a gain reaches its bound
// where the GP knows nothing; without a GP k1 = 0.
//
// LQR (law: lqr): Q = diag(1 / x_max^2), R = r diag(1 / u_max^2) (Bryson's rule), x_max from the
// reference and the balance limit; the design picks the smallest r (the most aggressive loop)
// that meets the same limits.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "peic/control/config.hpp"
#include "peic/control/linearization.hpp"
#include "peic/dynamics/physical_model.hpp"

namespace peic::control {

struct DesignLimits {
  double disturbance_margin = 0.25;  ///< predicted peak |u_i| <= (1 - this) u_max,i
  double noise_fraction = 0.1;       ///< RMS of u_i from encoder quantization <= this u_max,i
  double separation = 3.0;           ///< w_int >= separation max(w_ext)
  double rate_fraction = 0.05;       ///< w_int <= rate_fraction 2 pi rate_hz
  double min_decay_rate = 0.5;       ///< [1/s]: spectral radius <= exp(-this / rate_hz)
  double gain_margin = 1.5;          ///< stable for the loop gain in [1/gain_margin, gain_margin]
  double delay_margin_s = -1.0;      ///< stable with this much more delay; < 0: half a period
  /// Throws std::invalid_argument naming the first limit out of range.
  void validate() const;
};

/// What the design is evaluated on.
struct DesignProblem {
  ControllerSetup setup;                     ///< the experiment's controller (law, model, reference, limits)
  RobotModel controller_model;               ///< the model the controller uses (physical, nominal or S^gp)
  std::vector<RobotModel> plants;            ///< plants the loop is checked on: [0] the design model, then variants
  SampledLoopOptions loop;                   ///< rate, velocity filter, delay
  Eigen::MatrixXd noise_cov;                 ///< covariance of the measured q (model coordinates)
  Eigen::MatrixXd joint_from_model;          ///< J (empty: identity), for the simulated encoders
  std::vector<double> encoder_step;          ///< per joint (0: none)
  double balance_loss_limit = 0.3;
  int points = 8;                            ///< operating points along one period of the reference
  double sim_duration_s = -1.0;              ///< model simulation length; < 0: the ramp + one period (<= 20 s)
  DesignLimits limits;
};

/// Per coordinate bandwidths [rad/s] and damping ratios of the PD pairs.
struct Bandwidths {
  Eigen::VectorXd w_ext, z_ext;  ///< n entries
  Eigen::VectorXd w_int, z_int;  ///< m entries
};
/// k_p = w^2, k_d = 2 zeta w as constant gains (k1 = 0, min = max = k0).
GainSchedule gains_of(const Bandwidths& b);
/// The bandwidths of a schedule's k0 (w = sqrt(k_p0), zeta = k_d0 / (2 w)).
Bandwidths bandwidths_of(const GainSchedule& g);

/// One limit as measured: value against its bound; excess > 0 means it is not met (relative).
struct LimitCheck {
  std::string name;  ///< e.g. "spectral radius (variant 3, t = 4.2 s)", "peak |u_2|"
  double value = 0.0, bound = 0.0;
  double excess = 0.0;
};

/// The measured properties of one candidate.
struct DesignEvaluation {
  bool feasible = false;
  std::vector<LimitCheck> checks;    ///< the worst of each kind
  double worst_spectral_radius = 0.0;
  Eigen::VectorXd peak_input;        ///< of the design model's simulated run (empty: not simulated)
  Eigen::VectorXd noise_rms;         ///< input RMS from encoder noise, design model, worst point
  Eigen::VectorXd mean_abs_error;    ///< of the simulated run after the ramp, all coordinates (e_u to the BEM)
  bool simulated_balanced = false;
  double score = 0.0;                ///< sum log w_ext (larger: faster tracking); -inf for LQR weights not found
  double total_excess() const;
  /// The first unmet limit and by how much, or "every limit met".
  std::string summary() const;
};

/// Margins measured on the worst plant and point (the final report).
struct LoopMargins {
  double gain_low = 0.0, gain_high = 0.0;  ///< stable for loop gains in (gain_low, gain_high)
  double delay_s = 0.0;                    ///< extra delay before instability
  double spectral_radius = 0.0;
};

/// The result of a design.
struct GainDesign {
  GainSchedule gains;        ///< EIC/PEIC: k0, k1, min, max per coordinate
  Bandwidths bandwidths;     ///< of k0
  double max_scale = 1.0;    ///< max = k0 at the bandwidths x max_scale
  Eigen::VectorXd lqr_q, lqr_r;  ///< LQR: the weights (diagonals)
  DesignEvaluation evaluation;   ///< of k0 (LQR: of the chosen weights)
  LoopMargins margins;
  int candidates = 0;            ///< evaluated during the search
};

/// Evaluates the gains `g` (EIC/PEIC; setup.law) or the LQR weights in `setup` on the problem.
/// `simulate`: also run the design model's closed loop (the peak input).
DesignEvaluation evaluate_design(const DesignProblem& p, const ControllerSetup& setup, bool simulate = true);

/// The gain-margin and delay-margin bisections on the worst plant and operating point.
LoopMargins measure_margins(const DesignProblem& p, const ControllerSetup& setup);

/// The design (file comment): a pattern search over log w, log zeta from the setup's gains
/// (EIC/PEIC), or over log r (LQR). `log` reports progress (optional).
GainDesign design_gains(const DesignProblem& p, const std::function<void(const std::string&)>& log = {});

/// Variants of a physical model: every body's mass and COM distance (its inertia about the COM
/// scaled by the mass factor times the COM factor squared), every joint placement below the
/// first (link lengths) and every joint's viscous damping, each uniform within +-spread (a
/// std::mt19937 seeded with `seed`). factors (optional): per variant, name -> factor.
std::vector<std::unique_ptr<PhysicalModel>> physical_variants(const PhysicalModel& base, int count, double spread,
                                                              unsigned seed,
                                                              std::vector<std::vector<std::pair<std::string, double>>>*
                                                                  factors = nullptr);

/// The LQR weights by Bryson's rule for a setup (q: 2N entries, r: n entries, times r_scale).
void bryson_weights(const ControllerSetup& setup, double r_scale, Eigen::VectorXd& q, Eigen::VectorXd& r);

}  // namespace peic::control
