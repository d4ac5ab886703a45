// Queries of a trained GpModel: mean and latent variance (without vartheta^2),
// eq. (14). Allocation-free and noexcept: every buffer lives in GpWorkspace.
// Inputs bind to Eigen::Ref without a copy when contiguous (VectorXd,
// fixed-size Matrix<double, n, 1>, Map, a column segment); a non-contiguous
// expression would make Ref allocate a temporary - pass contiguous storage.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

#include "peic/gp/gp_model.hpp"

namespace peic::gp {

namespace detail {

/// e_j = exp(-1/2 |u - b_j|^2) for the channel's basis (M entries of ws.e), ws.dx already set.
/// Blocks of 8 basis points keep the squared distances in registers across the nx inputs.
inline void basis_exp(const GpChannel& ch, GpWorkspace& ws) noexcept {
  constexpr int kBlock = 8;
  const int nx = static_cast<int>(ch.sqrt_w.size());
  const int M = ch.num_basis();
  const double* B = ch.basis.data();
  double* e = ws.e.data();
  ws.u = ch.sqrt_w.cwiseProduct(ws.dx);
  const double* u = ws.u.data();
  int j = 0;
  for (; j + kBlock <= M; j += kBlock) {
    using Blk = Eigen::Array<double, kBlock, 1>;
    Blk acc = (Eigen::Map<const Blk>(B + j) - u[0]).square();
    for (int i = 1; i < nx; ++i) acc += (Eigen::Map<const Blk>(B + static_cast<long>(i) * M + j) - u[i]).square();
    Eigen::Map<Blk>(e + j) = acc;
  }
  for (; j < M; ++j) {
    double d = 0.0;
    for (int i = 0; i < nx; ++i) {
      const double t = B[static_cast<long>(i) * M + j] - u[i];
      d += t * t;
    }
    e[j] = d;
  }
  ws.e.head(M).array() = (-0.5 * ws.e.head(M).array()).exp();
}

/// |F e|^2 with F lower triangular M x M (triangular matrix-vector product into t).
inline double quad_form(const Eigen::MatrixXd& F, const Eigen::Ref<const Eigen::VectorXd>& e,
                        Eigen::Ref<Eigen::VectorXd> t) noexcept {
  t.noalias() = F.triangularView<Eigen::Lower>() * e;
  return t.squaredNorm();
}

}  // namespace detail

/// Mean of every channel at x (size input_dim) into mean (size num_outputs). eq. (14)
inline void predict_mean(const GpModel& model, GpWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
                         Eigen::Ref<Eigen::VectorXd> mean) noexcept {
  ws.dx = x - model.x_offset();
  for (int c = 0; c < model.num_outputs(); ++c) {
    const GpChannel& ch = model.channel(c);
    detail::basis_exp(ch, ws);
    mean[c] = ch.prior_mean + ch.alpha.dot(ws.e.head(ch.num_basis()));
  }
}

/// Mean and latent variance Sigma = k* - k^T K^-1 k (>= 0, no vartheta^2) of every channel. eq. (14)
inline void predict(const GpModel& model, GpWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
                    Eigen::Ref<Eigen::VectorXd> mean, Eigen::Ref<Eigen::VectorXd> var) noexcept {
  ws.dx = x - model.x_offset();
  for (int c = 0; c < model.num_outputs(); ++c) {
    const GpChannel& ch = model.channel(c);
    const int M = ch.num_basis();
    detail::basis_exp(ch, ws);
    const auto e = ws.e.head(M);
    mean[c] = ch.prior_mean + ch.alpha.dot(e);
    const double q = detail::quad_form(ch.var_factor, e, ws.t.head(M));
    const double v = ch.hyper.signal_var - q;
    var[c] = (v > 0.0) ? v : 0.0;  // also maps NaN to 0: never a NaN out
  }
}

/// Mean and latent variance of one channel.
inline void predict_channel(const GpModel& model, GpWorkspace& ws, int c, const Eigen::Ref<const Eigen::VectorXd>& x,
                            double& mean, double& var) noexcept {
  const GpChannel& ch = model.channel(c);
  const int M = ch.num_basis();
  ws.dx = x - model.x_offset();
  detail::basis_exp(ch, ws);
  const auto e = ws.e.head(M);
  mean = ch.prior_mean + ch.alpha.dot(e);
  const double v = ch.hyper.signal_var - detail::quad_form(ch.var_factor, e, ws.t.head(M));
  var = (v > 0.0) ? v : 0.0;
}

/// Mean of one channel, scalar-templated so Ceres can autodifferentiate through it
/// (T = double or ceres::Jet<double, N>; include <ceres/jet.h> for Jets). No allocation:
/// the scaled input lives in a stack array of kMaxInputDim entries. eq. (14)
template <class T>
T predict_mean_channel(const GpModel& model, int channel, const T* x) {
  using std::exp;
  const GpChannel& ch = model.channel(channel);
  const int nx = model.input_dim();
  const int M = ch.num_basis();
  T u[kMaxInputDim];
  for (int i = 0; i < nx; ++i) u[i] = (x[i] - model.x_offset()[i]) * ch.sqrt_w[i];
  T acc = T(ch.prior_mean);
  for (int j = 0; j < M; ++j) {
    T d = T(0.0);
    for (int i = 0; i < nx; ++i) {
      const T diff = u[i] - ch.basis(j, i);
      d += diff * diff;
    }
    acc += ch.alpha[j] * exp(-0.5 * d);
  }
  return acc;
}

}  // namespace peic::gp
