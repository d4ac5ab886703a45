// Analysis tools (Sec. II-B, III-B, IV-B):
//  * the SVD of D_ua and the coordinates p_a = V^T q_a, eqs. (7)-(8), to show
//    EIC's uncontrolled motion (eq. (12b): p_a(m+1..n) gets no control);
//  * a checker of the nominal-model conditions C1-C4 over sampled states;
//  * the GP error bound of Lemma 1, eq. (18);
//  * the linearized closed loop (plant + external PD + BEM + internal PD +
//    sensor velocity filter, sampled with ZOH) about an equilibrium, and its poles.
#pragma once

#include <Eigen/Core>

#include <complex>
#include <string>
#include <vector>

#include "peic/control/controller.hpp"

namespace peic::control {

/// SVD of D_ua (m x n), eq. (7): D_ua = U Lambda V^T, singular values ascending as in the paper.
/// The signs are fixed so that p_a = V^T q_a is a continuous time series: each row-space column of
/// V (with its column of U) sums to >= 0, and det V = +1 through the last kernel column.
struct CouplingSvd {
  Eigen::MatrixXd U;      ///< m x m
  Eigen::VectorXd sigma;  ///< m singular values, ascending
  Eigen::MatrixXd V;      ///< n x n; columns 1..m span the row space, m+1..n ker(D_ua)
};
CouplingSvd coupling_svd(const Eigen::MatrixXd& Dua);
CouplingSvd coupling_svd(const DynamicsModel& model, const VecNd& q);
/// p_a = V^T q_a, eq. (8), with V from D_ua at q.
Eigen::VectorXd actuated_in_svd_coordinates(const DynamicsModel& model, const VecNd& q);
/// p_a = V^T q_a, eq. (8), with V from the given D_ua (m x n).
Eigen::VectorXd actuated_in_svd_coordinates(const Eigen::MatrixXd& Dua, const Eigen::VectorXd& qa);

/// Verdicts of the nominal-model conditions of Sec. III-B over a sample of states.
struct ConditionReport {
  bool c1 = false;  ///< Dbar = Dbar^T > 0, ||Dbar|| <= d, ||Hbar|| <= h
  bool c2 = false;  ///< rank Dbar_aa = n, rank Dbar_uu = rank Dbar_ua = m
  bool c3 = false;  ///< ker(Dbar_ua) non-constant (or trivial, n = m: no kernel, nothing uncontrolled)
  bool c4 = false;  ///< q_u depends on only m inputs: at most m columns of Dbar_ua are nonzero (n = m: always)
  bool c4_with_partition = false;  ///< PEIC: Dbar^u_ua (the q_au columns) invertible everywhere, eq. (25)
  bool kernel_trivial = false;     ///< n = m
  bool inertia_constant = false;   ///< Dbar is the same at every sample
  double max_norm_D = 0, max_norm_H = 0, min_eig_D = 0, min_sigma_Dua = 0;
  std::string summary() const;
};
/// Samples q uniformly in [lo, hi] (and qd in [-qd_max, qd_max]); balance_coords: the PEIC partition (may be empty).
ConditionReport check_conditions(const DynamicsModel& model, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                                 double qd_max, const std::vector<int>& balance_coords = {}, int samples = 2000,
                                 unsigned seed = 1);

/// Lemma 1, eq. (18): ||Delta|| <= ||kappa^T Sigma^(1/2)|| = sqrt(sum_i kappa_i^2 Sigma_i).
double lemma1_error_bound(const Eigen::VectorXd& kappa, const Eigen::VectorXd& variance);
/// kappa_i = sqrt(2 B_i^2 + 300 varsigma_i ln^3((N + 1) / (1 - eta))), varsigma_i = 1/2 ln(1 + sf2_i / vartheta2_i)
/// (the maximum of 1/2 ln(1 + vartheta^-2 k(x, x')), attained at x = x'); B_i is an RKHS-norm bound.
double lemma1_kappa(double rkhs_norm_bound, double signal_var, double noise_var, long n_train, double eta);

/// The closed loop linearized about (q_eq, 0) with zero reference.
struct LinearizedLoop {
  Eigen::MatrixXd Kq, Kqd;            ///< controller: du = Kq dq + Kqd dqd (finite differences of step())
  Eigen::MatrixXd A;                  ///< continuous closed loop with exact velocities, 2N x 2N
  Eigen::VectorXcd poles;             ///< eig(A)
  Eigen::MatrixXd Phi;                ///< sampled loop incl. ZOH and the velocity filter
  Eigen::VectorXcd poles_discrete;    ///< eig(Phi)
  double max_real_pole = 0;           ///< max Re(poles)
  double spectral_radius = 0;         ///< max |poles_discrete|
  bool stable_continuous() const { return max_real_pole < 0; }
  bool stable_discrete() const { return spectral_radius < 1; }
};
/// `controller` must have a zero reference and a static law: BEM derivatives
/// neglect, reference or implicit, not filtered (then step() is a static map of the reading). velocity_cutoff_hz <= 0:
/// the sampled loop uses exact velocities. Throws std::invalid_argument.
LinearizedLoop linearize_closed_loop(const DynamicsModel& plant, BalanceController& controller, const VecNd& q_eq,
                                     double rate_hz, double velocity_cutoff_hz);

}  // namespace peic::control
