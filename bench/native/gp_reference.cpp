// Straightforward Eigen, compiled with -march=native (bench/CMakeLists.txt): what a user
// would write with Eigen for the host CPU. eq. (14)
#include "gp_reference.hpp"

#include <Eigen/Core>

namespace peic::bench::native {

namespace {

using Eigen::Map, Eigen::MatrixXd, Eigen::VectorXd;
using Input = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, 64>;

// Squared distances accumulated input by input down the columns of B (column-major: each
// pass is contiguous and vectorizes), then Eigen's vectorized exp.
void basis_exp(const GpChannelView& ch, const double* x, Map<VectorXd> e) {
  const Map<const MatrixXd> B(ch.basis, ch.M, ch.nx);
  const Map<const Eigen::RowVectorXd> x_row(x, ch.nx), offset(ch.x_offset, ch.nx), sqrt_w(ch.sqrt_w, ch.nx);
  const Input u = (x_row - offset).cwiseProduct(sqrt_w);
  auto d = e.array();
  d = (B.col(0).array() - u[0]).square();
  for (int i = 1; i < ch.nx; ++i) d += (B.col(i).array() - u[i]).square();
  d = (-0.5 * d).exp();
}

}  // namespace

double mean(const GpChannelView& ch, const double* x, double* e) noexcept {
  Map<VectorXd> ev(e, ch.M);
  basis_exp(ch, x, ev);
  return ch.prior_mean + Map<const VectorXd>(ch.alpha, ch.M).dot(ev);
}

double mean_var(const GpChannelView& ch, const double* x, double* e, double* t, double& var) noexcept {
  Map<VectorXd> ev(e, ch.M), tv(t, ch.M);
  basis_exp(ch, x, ev);
  const Map<const MatrixXd> F(ch.var_factor, ch.M, ch.M);
  tv.noalias() = F.triangularView<Eigen::Lower>() * ev;
  const double v = ch.signal_var - tv.squaredNorm();
  var = v > 0.0 ? v : 0.0;
  return ch.prior_mean + Map<const VectorXd>(ch.alpha, ch.M).dot(ev);
}

const char* isa() noexcept {
#if defined(__AVX512F__)
  return "avx512f";
#elif defined(__AVX2__)
  return "avx2";
#else
  return "sse2";
#endif
}

}  // namespace peic::bench::native
