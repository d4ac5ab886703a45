// Exact GP regression (Section III-A): Cholesky of K = K_se + vartheta^2 I
// (+ escalating jitter when not positive definite), alpha = K^-1 Y and the
// variance matrix K^-1 precomputed for the query, eq. (13)-(14).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "peic/gp/gp_model.hpp"

namespace peic::gp {

/// Cholesky of A + jitter I: jitter 0 first, then 1e-10 * scale, x10 each try, until the factor
/// is positive definite with pivots >= 1e-13 * scale. Returns the jitter; throws peic::Error
/// (never returns a NaN factor) when A is not finite or no jitter up to scale works.
double robust_cholesky(const Eigen::MatrixXd& A, Eigen::LLT<Eigen::MatrixXd>& llt, double scale);

/// Log marginal likelihood  -1/2 y^T K^-1 y - 1/2 log det K - N/2 log 2 pi  (Section III-A)
/// for rows X (N x nx) and targets y. If grad is given, it receives the analytic gradient with
/// respect to p = [log l_1 .. log l_nx, log sf2, log vartheta^2]. jitter (optional) receives
/// the jitter that was needed.
double exact_log_marginal_likelihood(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const ChannelHyper& h,
                                     Eigen::VectorXd* grad = nullptr, double* jitter = nullptr);

/// Exact-GP channel from rows X (raw inputs), targets y (prior mean already removed), eq. (14).
GpChannel build_exact_channel(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const ChannelHyper& h,
                              const Eigen::VectorXd& x_offset);

}  // namespace peic::gp
