// A model as plain constant arrays (what export_header.hpp writes as constexpr
// data), for firmware-like binaries with no file system and no heap. Query
// functions take caller-provided scratch (max_basis doubles). Same math as
// predict.hpp: mean = m0 + alpha^T e, var = sf2 - |F e|^2 (>= 0), eq. (14).
#pragma once

#include <Eigen/Core>

namespace peic::gp {

struct StaticChannel {
  int num_basis;          ///< M
  double prior_mean;      ///< m0
  double signal_var;      ///< sf2
  double noise_var;       ///< vartheta^2 (not used by the query)
  const double* sqrt_w;   ///< nx
  const double* basis;    ///< M x nx, column-major (entry (j, i) at j + M i)
  const double* alpha;    ///< M
  const double* var_factor;  ///< M x M lower triangular F, column-major; var = sf2 - |F e|^2
};

struct StaticModel {
  int input_dim;
  int num_outputs;
  int max_basis;
  const double* x_offset;          ///< nx
  const StaticChannel* channels;   ///< num_outputs
  const char* const* input_names;  ///< nx
  const char* const* output_names; ///< num_outputs
};

namespace detail {
inline void static_basis_exp(const StaticModel& m, const StaticChannel& ch, const double* x, double* e_out) noexcept {
  const int M = ch.num_basis;
  Eigen::Map<Eigen::ArrayXd> e(e_out, M);
  for (int i = 0; i < m.input_dim; ++i) {
    const double ui = ch.sqrt_w[i] * (x[i] - m.x_offset[i]);
    const Eigen::Map<const Eigen::ArrayXd> b(ch.basis + static_cast<long>(M) * i, M);
    if (i == 0) e = (b - ui).square(); else e += (b - ui).square();
  }
  e = (-0.5 * e).exp();
}
}  // namespace detail

/// Mean of channel c at x; scratch holds max_basis doubles.
inline double static_predict_mean(const StaticModel& m, int c, const double* x, double* scratch) noexcept {
  const StaticChannel& ch = m.channels[c];
  detail::static_basis_exp(m, ch, x, scratch);
  return ch.prior_mean + Eigen::Map<const Eigen::VectorXd>(ch.alpha, ch.num_basis)
                             .dot(Eigen::Map<const Eigen::VectorXd>(scratch, ch.num_basis));
}

/// Mean and latent variance of channel c at x; scratch holds 2 max_basis doubles.
inline void static_predict(const StaticModel& m, int c, const double* x, double* scratch, double* mean,
                           double* var) noexcept {
  const StaticChannel& ch = m.channels[c];
  const int M = ch.num_basis;
  detail::static_basis_exp(m, ch, x, scratch);
  Eigen::Map<const Eigen::VectorXd> e(scratch, M);
  Eigen::Map<Eigen::VectorXd> t(scratch + M, M);
  *mean = ch.prior_mean + Eigen::Map<const Eigen::VectorXd>(ch.alpha, M).dot(e);
  t.noalias() = Eigen::Map<const Eigen::MatrixXd>(ch.var_factor, M, M).triangularView<Eigen::Lower>() * e;
  const double v = ch.signal_var - t.squaredNorm();
  *var = (v > 0.0) ? v : 0.0;
}

}  // namespace peic::gp
