// Exact GP: kernel formula, eq. (14) against a direct dense computation,
// near-duplicate points (jitter reported, never NaN), input normalization.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "gp_test_util.hpp"
#include "peic/core/error.hpp"
#include "peic/gp/exact.hpp"
#include "peic/gp/kernel.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

using namespace peic::gp;
using namespace peic::gp::testing;

TEST(GpKernel, SquaredExponentialArdAsInThePaper) {
  ChannelHyper h;
  h.lengthscales = Eigen::Vector3d(0.5, 2.0, 4.0);
  h.signal_var = 2.5;
  h.noise_var = 0.1;
  const Eigen::Vector3d a(0.1, -1.0, 3.0), b(0.4, 0.5, -1.0);
  Eigen::Matrix3d W = Eigen::Vector3d(1 / 0.25, 1 / 4.0, 1 / 16.0).asDiagonal();
  const double ref = 2.5 * std::exp(-0.5 * (a - b).dot(W * (a - b)));
  EXPECT_NEAR(se_kernel(h, a, b), ref, 1e-15);
  EXPECT_NEAR(kernel(h, a, a, true), 2.5 + 0.1, 1e-15);
  EXPECT_NEAR(kernel(h, a, b, false), ref, 1e-15);
}

TEST(GpExact, MeanAndVarianceAreEq14) {
  Eigen::MatrixXd X, Y;
  make_data(30, 3, 1, X, Y);
  ChannelHyper h;
  h.lengthscales = Eigen::Vector3d(1.0, 1.5, 3.0);
  h.signal_var = 1.3;
  h.noise_var = 0.02;
  FitOptions opt;
  opt.optimize = false;
  opt.initial_hyper = {h, h};
  const GpModel model = fit(X, Y, opt);
  ASSERT_EQ(model.num_outputs(), 2);
  ASSERT_EQ(model.num_basis(0), 30);
  Eigen::MatrixXd K(30, 30);
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) K(i, j) = kernel(h, X.row(i).transpose(), X.row(j).transpose(), i == j);
  const Eigen::MatrixXd Kinv = K.inverse();
  GpWorkspace ws(model);
  Eigen::VectorXd mean(2), var(2);
  for (int q = 0; q < 10; ++q) {
    const Eigen::Vector3d x = Eigen::Vector3d::Random() * 2;
    Eigen::VectorXd k(30);
    for (int j = 0; j < 30; ++j) k[j] = se_kernel(h, x, X.row(j).transpose());
    predict(model, ws, x, mean, var);
    for (int c = 0; c < 2; ++c) EXPECT_NEAR(mean[c], k.dot(Kinv * Y.col(c)), 1e-10);
    EXPECT_NEAR(var[0], h.signal_var - k.dot(Kinv * k), 1e-10);
    EXPECT_GE(var[0], 0.0);
    double m1, v1;
    predict_channel(model, ws, 1, x, m1, v1);
    EXPECT_DOUBLE_EQ(m1, mean[1]);
    EXPECT_DOUBLE_EQ(v1, var[1]);
    EXPECT_NEAR(predict_mean_channel<double>(model, 0, x.data()), mean[0], 1e-12);
  }
  EXPECT_EQ(model.channel(0).jitter, 0.0);
}

TEST(GpExact, NearDuplicatePointsGetJitterNeverNaN) {
  // 20 copies of nearly the same point and a tiny noise variance: K is numerically singular.
  Eigen::MatrixXd X(40, 2), Y(40, 1);
  for (int i = 0; i < 40; ++i) {
    X(i, 0) = (i < 20) ? 1e-13 * i : 0.1 * i;
    X(i, 1) = (i < 20) ? 0.0 : -0.05 * i;
    Y(i, 0) = std::sin(X(i, 0)) + 1e-3 * i;
  }
  ChannelHyper h;
  h.lengthscales = Eigen::Vector2d(1.0, 1.0);
  h.signal_var = 1.0;
  h.noise_var = 1e-16;
  FitOptions opt;
  opt.optimize = false;
  opt.initial_hyper = {h};
  const GpModel model = fit(X, Y, opt);
  EXPECT_GT(model.channel(0).jitter, 0.0) << "jitter must be added and reported";
  GpWorkspace ws(model);
  Eigen::VectorXd mean(1), var(1);
  for (int i = 0; i < 40; ++i) {
    predict(model, ws, X.row(i).transpose(), mean, var);
    EXPECT_TRUE(std::isfinite(mean[0]));
    EXPECT_TRUE(std::isfinite(var[0]));
    EXPECT_GE(var[0], 0.0);
  }
  // training on the same data must not produce NaN either
  FitOptions topt;
  topt.restarts = 2;
  const GpModel trained = fit(X, Y, topt);
  EXPECT_TRUE(std::isfinite(trained.channel(0).log_marginal_likelihood));
}

TEST(GpExact, InputNormalizationIsUndoneInReportedHyperparameters) {
  Eigen::MatrixXd X, Y;
  make_data(40, 2, 3, X, Y);
  X.col(1) *= 100.0;  // very different input scales
  FitOptions a;
  a.normalize_inputs = true;
  a.restarts = 2;
  const GpModel mn = fit(X, Y, a);
  EXPECT_TRUE(mn.meta().normalized_inputs);
  // A raw-unit model with the reported hyperparameters predicts the same.
  FitOptions b;
  b.optimize = false;
  b.initial_hyper = {mn.hyper(0), mn.hyper(1)};
  const GpModel mr = fit(X, Y, b);
  EXPECT_NEAR(mr.channel(0).log_marginal_likelihood, mn.channel(0).log_marginal_likelihood, 1e-8);
  GpWorkspace wn(mn), wr(mr);
  Eigen::VectorXd m1(2), v1(2), m2(2), v2(2);
  for (int q = 0; q < 5; ++q) {
    const Eigen::Vector2d x(0.3 * q - 0.5, 40.0 * q - 90.0);
    predict(mn, wn, x, m1, v1);
    predict(mr, wr, x, m2, v2);
    EXPECT_NEAR(m1[0], m2[0], 1e-8);
    EXPECT_NEAR(v1[1], v2[1], 1e-8);
  }
  // Target normalization: prior mean is the target mean, hyperparameters reported in raw units.
  FitOptions c;
  c.normalize_targets = true;
  c.optimize = false;
  ChannelHyper h = mr.hyper(0);
  c.initial_hyper = {h, h};
  const GpModel mt = fit(X, Y, c);
  EXPECT_NEAR(mt.channel(0).prior_mean, Y.col(0).mean(), 1e-12);
  EXPECT_NEAR(mt.hyper(0).signal_var, h.signal_var, 1e-12 * h.signal_var);
  EXPECT_NEAR(mt.hyper(0).noise_var, h.noise_var, 1e-12 * h.noise_var);
}

TEST(GpExact, BadTrainingDataIsRefused) {
  Eigen::MatrixXd X(3, 1), Y(3, 1);
  X << 0, 1, 2;
  Y << 1, std::nan(""), 3;
  EXPECT_THROW(fit(X, Y, FitOptions{}), peic::Error);
  Y(1) = 0;
  FitOptions o;
  o.sparse = SparseMethod::kSoD;
  o.num_basis = 5;
  EXPECT_THROW(fit(X, Y, o), peic::Error);
  FitOptions n;
  n.optimize = false;  // without hyperparameters
  EXPECT_THROW(fit(X, Y, n), peic::Error);
}
