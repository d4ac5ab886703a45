// Analytic gradients of the LML (Section III-A) and of the VFE bound against
// central finite differences in log-parameter space.
#include <gtest/gtest.h>

#include "gp_test_util.hpp"
#include "peic/gp/exact.hpp"
#include "peic/gp/sparse.hpp"
#include "peic/gp/train.hpp"

using namespace peic::gp;
using namespace peic::gp::testing;

namespace {

template <class F>
void check_gradient(F f, const Eigen::VectorXd& p0, double rel_tol) {
  Eigen::VectorXd g;
  const double f0 = f(p0, &g);
  ASSERT_TRUE(std::isfinite(f0));
  ASSERT_EQ(g.size(), p0.size());
  for (Eigen::Index i = 0; i < p0.size(); ++i) {
    const double h = 1e-5;
    Eigen::VectorXd a = p0, b = p0;
    a[i] += h;
    b[i] -= h;
    const double fd = (f(a, nullptr) - f(b, nullptr)) / (2 * h);
    EXPECT_NEAR(g[i], fd, rel_tol * std::max(1.0, std::abs(fd))) << "parameter " << i;
  }
}

ChannelHyper test_hyper(int nx) {
  ChannelHyper h;
  h.lengthscales = Eigen::VectorXd::LinSpaced(nx, 0.8, 2.5);
  h.signal_var = 1.7;
  h.noise_var = 0.05;
  return h;
}

}  // namespace

TEST(GpGradient, ExactLmlMatchesFiniteDifferences) {
  Eigen::MatrixXd X, Y;
  make_data(50, 3, 11, X, Y);
  auto f = [&](const Eigen::VectorXd& p, Eigen::VectorXd* g) {
    return exact_log_marginal_likelihood(X, Y.col(0), unpack_log_params(p), g);
  };
  check_gradient(f, pack_log_params(test_hyper(3)), 1e-6);
  ChannelHyper other = test_hyper(3);
  other.noise_var = 1e-3;
  other.lengthscales *= 0.3;
  check_gradient(f, pack_log_params(other), 1e-6);
}

TEST(GpGradient, VfeBoundMatchesFiniteDifferences) {
  Eigen::MatrixXd X, Y;
  make_data(120, 3, 12, X, Y);
  const ChannelHyper h = test_hyper(3);
  const Eigen::MatrixXd Z = select_rows(X, greedy_variance_selection(X, h, 15));
  auto f = [&](const Eigen::VectorXd& p, Eigen::VectorXd* g) {
    return vfe_bound(X, Y.col(1), Z, unpack_log_params(p), g);
  };
  check_gradient(f, pack_log_params(h), 1e-6);
  ChannelHyper other = h;
  other.noise_var = 2e-3;
  other.signal_var = 0.4;
  check_gradient(f, pack_log_params(other), 1e-6);
}

TEST(GpGradient, VfeBoundIsALowerBoundAndTightWithAllPoints) {
  Eigen::MatrixXd X, Y;
  make_data(40, 2, 13, X, Y);
  const ChannelHyper h = test_hyper(2);
  const double lml = exact_log_marginal_likelihood(X, Y.col(0), h);
  const Eigen::MatrixXd Z10 = select_rows(X, greedy_variance_selection(X, h, 10));
  EXPECT_LE(vfe_bound(X, Y.col(0), Z10, h), lml + 1e-9);
  // Z = X: Q_nn = K_nn, the bound equals the exact LML
  EXPECT_NEAR(vfe_bound(X, Y.col(0), X, h), lml, 1e-6 * std::abs(lml));
}
