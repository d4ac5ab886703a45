// Sparse GPs for training sets larger than the loop can afford. Both reduce
// the query to an M-vector alpha and an M x M matrix Q (see gp_model.hpp):
//  * subset of data (SoD): greedy selection of M training points, largest
//    predictive variance first (a pivoted Cholesky of K_se), then an exact GP
//    on the subset;
//  * VFE (Titsias 2009): inducing inputs Z (M points chosen greedily from the
//    data), all N points through the collapsed bound
//      F = log N(y | 0, Q_nn + vartheta^2 I) - tr(K_nn - Q_nn) / (2 vartheta^2),
//    Q_nn = K_nm K_mm^-1 K_mn; prediction
//      mean = k_m^T vartheta^-2 P^-1 K_mn y,  var = k* - k_m^T (K_mm^-1 - P^-1) k_m,
//      P = K_mm + vartheta^-2 K_mn K_nm.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "peic/gp/gp_model.hpp"

namespace peic::gp {

/// Indices of up to M rows of X chosen greedily, largest residual (posterior, noise-free)
/// variance first. Stops early when every remaining row is explained to 1e-10 sf2
/// (near-duplicates), so the result may have fewer than M entries. O(N M^2).
std::vector<int> greedy_variance_selection(const Eigen::MatrixXd& X, const ChannelHyper& h, int M);

/// VFE collapsed bound F (above) for rows X, targets y, inducing inputs Z (M x nx); optional
/// analytic gradient w.r.t. p = [log l, log sf2, log vartheta^2] (Z fixed); jitter on K_mm.
double vfe_bound(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::MatrixXd& Z,
                 const ChannelHyper& h, Eigen::VectorXd* grad = nullptr, double* jitter = nullptr);

/// VFE channel: alpha = sf2 vartheta^-2 P^-1 K_mn y, Q = sf2^2 (K_mm^-1 - P^-1).
GpChannel build_vfe_channel(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::MatrixXd& Z,
                            const ChannelHyper& h, const Eigen::VectorXd& x_offset);

/// Rows idx of X.
Eigen::MatrixXd select_rows(const Eigen::MatrixXd& X, const std::vector<int>& idx);
Eigen::VectorXd select_rows(const Eigen::VectorXd& y, const std::vector<int>& idx);

}  // namespace peic::gp
