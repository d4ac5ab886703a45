// The ultimate bound of the external tracking error, eq. (26), from a logged run.
//
// Along the run's true states the external loop is e'' = -k_p e - k_d e' + O_a
// (eq. (26), actuated rows), so O_a = e'' + k_p e + k_d e' is measured, not
// assumed. With the gains at Sigma = 0 the loop is linear time-invariant and
// the variance schedule's k1 Sigma terms are part of O_a. Constants are fitted
// on one window of the run and the bound is checked on another:
//  * affine bounds per coordinate |O_i| <= a_i ||x|| + b_i (x = (e_a, e_a')),
//    the paper's O_hot and Delta v_u^int assumption, fitted jointly because a
//    log does not separate O_au, O_hot, Delta v_u^int and the GP error;
//  * the L1 route: e_i = h_i * O_i, so ||x||_inf <= sqrt(sum_i g_i^2 (a_i X + b_i)^2),
//    g_i^2 = ||h_i||_1^2 + ||h_i'||_1^2 (h_i the impulse response of one PD loop),
//    a small-gain fixed point X;
//  * the Lyapunov route of the paper: A^T P + P A = -I, V' < 0 outside
//    ||x|| = 2 |PB| c2 / (1 - 2 |PB| c1) when 2 |PB| c1 < 1, scaled by
//    sqrt(lambda_max(P) / lambda_min(P)); once with the fitted c1, c2 and once with
//    the GP term of Lemma 1 added, ||kappa_a|| sigma_a^max / d_a1 (eqs. (18), (22)).
// e_u is left out: the actual BEM q_u^e is not in a log, only its estimate.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace peic::gp {
struct GpChannel;
}

namespace peic::control {

/// The actuated coordinates' error along a run (true states), one row per sample.
struct ExternalErrorSeries {
  Eigen::VectorXd t;               ///< s, increasing
  Eigen::MatrixXd e, edot, eddot;  ///< samples x n: q_a - q_a^d and its first two derivatives
};

/// Windows and settings of external_error_bound(). Windows are [from, until).
struct ErrorBoundOptions {
  double fit_from_s = 0.0, fit_until_s = 0.0;      ///< where the constants are fitted
  double check_from_s = 0.0, check_until_s = 0.0;  ///< where containment is counted
  double lemma1_term = 0.0;  ///< GP part of ||O_a|| of Lemma 1: ||kappa_a|| sigma_a^max / d_a1 (>= 0)
  int grid = 400;            ///< candidate slopes of the affine fits
  int min_samples = 20;      ///< per window
  /// Throws peic::Error naming the field and what to give instead.
  void validate() const;
};

/// L1 norms of the impulse response h of e'' + kd e' + kp e = delta and of h' (kp, kd > 0).
struct PdImpulseL1 {
  double h = 0.0, hdot = 0.0;
};
PdImpulseL1 pd_impulse_l1(double kp, double kd);

/// What external_error_bound() found; norms are Euclidean over the n coordinates.
struct ErrorBoundReport {
  Eigen::MatrixXd perturbation;  ///< samples x n: O_a, eq. (26), gains at Sigma = 0
  Eigen::VectorXd x_norm;        ///< samples: ||(e_a, e_a')||
  std::vector<PdImpulseL1> l1;   ///< per coordinate
  Eigen::VectorXd slope, offset; ///< |O_i| <= slope_i ||x|| + offset_i on the fit window
  double sup_perturbation_fit = 0.0;  ///< max ||O_a|| on the fit window
  // L1 route
  double x_bound = 0.0;     ///< ultimate ||x||
  double e_bound = 0.0;     ///< ultimate ||e_a||
  double edot_bound = 0.0;  ///< ultimate ||e_a'||
  Eigen::VectorXd e_bound_each, edot_bound_each;  ///< ultimate |e_i|, |e_i'| per coordinate
  int fit_samples = 0, check_samples = 0;
  double inside_fit = 0.0, inside_check = 0.0;  ///< fractions with ||e_a|| <= e_bound and ||e_a'|| <= edot_bound
  // Lyapunov route (Q = I)
  double lyapunov_pb = 0.0;          ///< max_i |P_i B|
  double lyapunov_c1 = 0.0, lyapunov_c2 = 0.0;  ///< ||O_a|| <= c1 ||x|| + c2 (fit window, c1 chosen for the bound)
  double lyapunov_condition = 0.0;   ///< 2 |PB| c1 (< 1 needed)
  double lyapunov_x_bound = 0.0;     ///< ultimate ||x||; +inf when the condition fails
  double lyapunov_lemma1_x_bound = 0.0;  ///< the same with c2 + lemma1_term
  double lemma1_term = 0.0;
  std::string method;  ///< one sentence: what was fitted where, and which route gave e_bound
};

/// kp0, kd0: the external gains at Sigma = 0 (n entries, > 0).
ErrorBoundReport external_error_bound(const ExternalErrorSeries& series, const std::vector<double>& kp0,
                                      const std::vector<double>& kd0, const ErrorBoundOptions& options);

/// ||mu - m0||_k of a channel's posterior mean in its kernel's RKHS (a plug-in for
/// the RKHS-norm bound of Lemma 1): sqrt(alpha^T E alpha / sigma_f^2), E the basis kernel matrix.
double posterior_mean_rkhs_norm(const gp::GpChannel& channel);

}  // namespace peic::control
