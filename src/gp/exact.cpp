// Exact GP: LML with analytic gradient (Section III-A) and the precomputed
// query quantities alpha = K^-1 Y, K^-1 (eq. (14)).
#include "peic/gp/exact.hpp"

#include <cmath>

#include "peic/core/error.hpp"

namespace peic::gp {

double robust_cholesky(const Eigen::MatrixXd& A, Eigen::LLT<Eigen::MatrixXd>& llt, double scale) {
  if (!A.allFinite()) throw Error("GP: kernel matrix has non-finite entries (check inputs and hyperparameters)");
  if (!(scale > 0) || !std::isfinite(scale)) scale = 1.0;
  double jitter = 0.0;
  Eigen::MatrixXd B;
  for (int k = 0; k < 12; ++k) {
    if (jitter == 0.0) {
      llt.compute(A);
    } else {
      B = A;
      B.diagonal().array() += jitter;
      llt.compute(B);
    }
    if (llt.info() == Eigen::Success) {
      const Eigen::VectorXd d = llt.matrixLLT().diagonal();
      if (d.allFinite() && d.array().square().minCoeff() >= 1e-13 * scale) return jitter;
    }
    jitter = (jitter == 0.0) ? 1e-10 * scale : jitter * 10.0;
  }
  throw Error("GP: kernel matrix is not positive definite even with jitter " + std::to_string(jitter / 10.0) +
              " (inputs or targets with extreme values? normalize them, or use a larger noise variance)");
}

double exact_log_marginal_likelihood(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const ChannelHyper& h,
                                     Eigen::VectorXd* grad, double* jitter_out) {
  const Eigen::Index N = X.rows(), nx = X.cols();
  const Eigen::VectorXd off = X.colwise().mean().transpose();
  const Eigen::MatrixXd U = scale_inputs(X, off, sqrt_w(h));
  const Eigen::MatrixXd Kse = se_cross(U, U, h.signal_var);
  Eigen::MatrixXd K = Kse;
  K.diagonal().array() += h.noise_var;
  Eigen::LLT<Eigen::MatrixXd> llt;
  const double jit = robust_cholesky(K, llt, h.signal_var + h.noise_var);
  if (jitter_out) *jitter_out = jit;
  const Eigen::VectorXd alpha = llt.solve(y);
  const double logdet = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
  const double lml = -0.5 * y.dot(alpha) - 0.5 * logdet - 0.5 * static_cast<double>(N) * std::log(2.0 * M_PI);
  if (grad) {
    // d lml / d theta = 1/2 tr((alpha alpha^T - K^-1) dK/dtheta)
    Eigen::MatrixXd G = llt.solve(Eigen::MatrixXd::Identity(N, N));
    G = 0.5 * (alpha * alpha.transpose() - G);
    const Eigen::MatrixXd HK = G.cwiseProduct(Kse);
    const Eigen::VectorXd rs = HK.rowwise().sum();
    const Eigen::MatrixXd HU = HK * U;
    grad->resize(nx + 2);
    for (Eigen::Index i = 0; i < nx; ++i)  // dk/dlog l_i = k (u_ai - u_bi)^2
      (*grad)[i] = 2.0 * (U.col(i).array().square().matrix().dot(rs) - U.col(i).dot(HU.col(i)));
    (*grad)[nx] = HK.sum();
    (*grad)[nx + 1] = h.noise_var * G.trace();
  }
  return lml;
}

GpChannel build_exact_channel(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const ChannelHyper& h,
                              const Eigen::VectorXd& x_offset) {
  const Eigen::Index N = X.rows();
  GpChannel ch;
  ch.hyper = h;
  ch.sqrt_w = sqrt_w(h);
  ch.basis = scale_inputs(X, x_offset, ch.sqrt_w);
  Eigen::MatrixXd K = se_cross(ch.basis, ch.basis, h.signal_var);
  K.diagonal().array() += h.noise_var;
  Eigen::LLT<Eigen::MatrixXd> llt;
  ch.jitter = robust_cholesky(K, llt, h.signal_var + h.noise_var);
  const Eigen::VectorXd alpha = llt.solve(y);  // K^-1 Y, eq. (14)
  const double logdet = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
  ch.log_marginal_likelihood =
      -0.5 * y.dot(alpha) - 0.5 * logdet - 0.5 * static_cast<double>(N) * std::log(2.0 * M_PI);
  // k^T K^-1 k = |L^-1 k|^2: store F = sf2 L^-1 (lower triangular)
  Eigen::MatrixXd Linv = llt.matrixL().solve(Eigen::MatrixXd::Identity(N, N));
  Linv.triangularView<Eigen::StrictlyUpper>().setZero();
  ch.alpha = h.signal_var * alpha;
  ch.var_factor = h.signal_var * Linv;
  return ch;
}

}  // namespace peic::gp
