// Squared-exponential ARD kernel of Section III-A:
//   k(x, x') = sf2 exp(-1/2 (x - x')^T W (x - x')) + vartheta^2 delta,   W = diag(W_1..W_nx) > 0
// with lengthscales l_i = 1/sqrt(W_i), signal variance sf2 = sigma_f^2 and
// noise variance vartheta^2. Inputs are handled pre-scaled: u = sqrt(W) (x - offset),
// so that (x - x')^T W (x - x') = |u - u'|^2.
#pragma once

#include <Eigen/Core>

#include <cmath>

namespace peic::gp {

/// Hyperparameters of one output channel, in raw input / target units.
struct ChannelHyper {
  Eigen::VectorXd lengthscales;  ///< l_i = 1/sqrt(W_i), size nx
  double signal_var = 1.0;       ///< sigma_f^2
  double noise_var = 1e-2;       ///< vartheta^2
};

/// sqrt(W) = 1 / l, element-wise.
inline Eigen::VectorXd sqrt_w(const ChannelHyper& h) { return h.lengthscales.cwiseInverse(); }

/// Noise-free part sf2 exp(-1/2 (a-b)^T W (a-b)).
inline double se_kernel(const ChannelHyper& h, const Eigen::Ref<const Eigen::VectorXd>& a,
                        const Eigen::Ref<const Eigen::VectorXd>& b) {
  return h.signal_var * std::exp(-0.5 * (a - b).cwiseQuotient(h.lengthscales).squaredNorm());
}

/// Full kernel of Section III-A; `same_point` is delta_ij (same training index).
inline double kernel(const ChannelHyper& h, const Eigen::Ref<const Eigen::VectorXd>& a,
                     const Eigen::Ref<const Eigen::VectorXd>& b, bool same_point) {
  return se_kernel(h, a, b) + (same_point ? h.noise_var : 0.0);
}

/// Rows of X (N x nx) mapped to u = sqrt(W) (x - offset).
Eigen::MatrixXd scale_inputs(const Eigen::MatrixXd& X, const Eigen::VectorXd& offset,
                             const Eigen::VectorXd& sqrtw);

/// Squared distances D_ab = |U_a - V_b|^2 between rows of pre-scaled U (Na x nx), V (Nb x nx).
Eigen::MatrixXd squared_distances(const Eigen::MatrixXd& U, const Eigen::MatrixXd& V);

/// sf2 exp(-D/2) for pre-scaled rows U, V (no noise term).
Eigen::MatrixXd se_cross(const Eigen::MatrixXd& U, const Eigen::MatrixXd& V, double sf2);

}  // namespace peic::gp
