// external_error_bound(), eq. (26): the L1 norms of a PD loop's impulse response
// against closed forms, and a bound fitted on one half of a simulated loop holds
// on the other half.
#include "peic/control/error_bound.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "peic/core/error.hpp"
#include "peic/gp/gp_model.hpp"

namespace peic::control {
namespace {

TEST(PdImpulseL1, NonNegativeResponsesIntegrateToTheDcGainAndThePeak) {
  // critically damped (kd^2 = 4 kp): h = t e^-st >= 0, so ||h||_1 = 1/kp; h' changes sign once at
  // its peak t = 1/s, so ||h'||_1 = 2 h(1/s) = 2 / (s e)
  const double kp = 100.0, kd = 20.0, s = 10.0;
  const PdImpulseL1 c = pd_impulse_l1(kp, kd);
  EXPECT_NEAR(c.h, 1.0 / kp, 1e-7);
  EXPECT_NEAR(c.hdot, 2.0 / (s * std::exp(1.0)), 1e-6);
  // overdamped: h >= 0 too
  EXPECT_NEAR(pd_impulse_l1(800.0, 120.0).h, 1.0 / 800.0, 1e-8);
  // underdamped: the oscillation makes ||h||_1 larger than the DC gain
  EXPECT_GT(pd_impulse_l1(12.5, 1.0).h, 1.5 / 12.5);
  EXPECT_THROW(pd_impulse_l1(0.0, 1.0), Error);
  EXPECT_THROW(pd_impulse_l1(1.0, -1.0), Error);
}

/// e'' = -kp e - kd e' + O(t, e), RK4 at 1 kHz, two coordinates.
ExternalErrorSeries simulate(double seconds, const std::vector<double>& kp, const std::vector<double>& kd) {
  const int steps = static_cast<int>(seconds * 1000), n = 2;
  const double h = 1e-3;
  ExternalErrorSeries s;
  s.t.resize(steps);
  s.e.resize(steps, n);
  s.edot.resize(steps, n);
  s.eddot.resize(steps, n);
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  auto O = [](double t, const Eigen::Vector4d& x, int i) {  // bounded, with a part affine in the error
    return i == 0 ? 0.8 * std::sin(3.0 * t) + 0.3 * std::sin(11.0 * t) + 0.5 * x[0]
                  : 0.4 * std::cos(5.0 * t) * std::sin(0.7 * t) - 0.2 * x[3];
  };
  auto f = [&](double t, const Eigen::Vector4d& x) {
    Eigen::Vector4d d;
    for (int i = 0; i < n; ++i) {
      d[i] = x[n + i];
      d[n + i] = -kp[i] * x[i] - kd[i] * x[n + i] + O(t, x, i);
    }
    return d;
  };
  for (int k = 0; k < steps; ++k) {
    const double t = k * h;
    const Eigen::Vector4d d = f(t, x);
    s.t[k] = t;
    for (int i = 0; i < n; ++i) {
      s.e(k, i) = x[i];
      s.edot(k, i) = x[n + i];
      s.eddot(k, i) = d[n + i];
    }
    const Eigen::Vector4d k1 = d, k2 = f(t + h / 2, x + h / 2 * k1), k3 = f(t + h / 2, x + h / 2 * k2),
                          k4 = f(t + h, x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return s;
}

TEST(ExternalErrorBound, FittedOnTheFirstHalfHoldsOnTheSecond) {
  const std::vector<double> kp{12.5, 50.0}, kd{5.0, 14.0};
  const ExternalErrorSeries s = simulate(40.0, kp, kd);
  ErrorBoundOptions opt;
  opt.fit_from_s = 5.0;
  opt.fit_until_s = 22.5;
  opt.check_from_s = 22.5;
  opt.check_until_s = 40.0;
  opt.lemma1_term = 2.0;
  const ErrorBoundReport r = external_error_bound(s, kp, kd, opt);
  // O recovered from the series is the simulated perturbation
  EXPECT_NEAR(r.perturbation(1000, 0), 0.8 * std::sin(3.0) + 0.3 * std::sin(11.0) + 0.5 * s.e(1000, 0), 1e-9);
  EXPECT_EQ(r.inside_check, 1.0);
  EXPECT_EQ(r.inside_fit, 1.0);
  EXPECT_GT(r.check_samples, 17000);
  // the bound is a bound, not the whole plane: within a few times the error it encloses
  double e_max = 0.0;
  for (Eigen::Index k = 22500; k < s.t.size(); ++k) e_max = std::max(e_max, s.e.row(k).norm());
  EXPECT_LT(r.e_bound, 4.0 * e_max);
  EXPECT_LE(r.e_bound, r.x_bound);
  EXPECT_NEAR(r.e_bound, r.e_bound_each.norm(), 1e-12);
  for (int i = 0; i < 2; ++i)  // each coordinate inside its own bound on the check half
    for (Eigen::Index k = 22500; k < s.t.size(); ++k) EXPECT_LE(std::abs(s.e(k, i)), r.e_bound_each[i]);
  // the Lyapunov route is looser, and Lemma 1's term only adds to it
  EXPECT_GT(r.lyapunov_x_bound, r.x_bound);
  EXPECT_LT(r.lyapunov_condition, 1.0);
  EXPECT_GT(r.lyapunov_lemma1_x_bound, r.lyapunov_x_bound);
  EXPECT_NE(r.method.find("L1"), std::string::npos);
}

TEST(ExternalErrorBound, AQuietFitWindowDoesNotBoundALouderRun) {
  // fitted where O is small, the bound is exceeded where it grows: containment is measured, not assumed
  const std::vector<double> kp{12.5, 50.0}, kd{5.0, 14.0};
  ExternalErrorSeries s = simulate(40.0, kp, kd);
  for (Eigen::Index k = 20000; k < s.t.size(); ++k) {  // a plant five times as rough in the second half
    s.e.row(k) *= 5.0;
    s.edot.row(k) *= 5.0;
    s.eddot.row(k) *= 5.0;
  }
  ErrorBoundOptions opt;
  opt.fit_from_s = 5.0;
  opt.fit_until_s = 20.0;
  opt.check_from_s = 20.0;
  opt.check_until_s = 40.0;
  const ErrorBoundReport r = external_error_bound(s, kp, kd, opt);
  EXPECT_EQ(r.inside_fit, 1.0);
  EXPECT_LT(r.inside_check, 1.0);
}

TEST(ExternalErrorBound, BadInputIsRefusedWithWhatToDo) {
  const std::vector<double> kp{12.5, 50.0}, kd{5.0, 14.0};
  ExternalErrorSeries s = simulate(4.0, kp, kd);
  ErrorBoundOptions opt;
  opt.fit_from_s = 0.0;
  opt.fit_until_s = 2.0;
  opt.check_from_s = 2.0;
  opt.check_until_s = 4.0;
  auto message = [&](const ExternalErrorSeries& series, const std::vector<double>& p, const ErrorBoundOptions& o) {
    try {
      external_error_bound(series, p, kd, o);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(s, {12.5}, opt).find("one entry per actuated coordinate"), std::string::npos);
  ErrorBoundOptions late = opt;
  late.fit_from_s = 10.0;
  late.fit_until_s = 12.0;
  EXPECT_NE(message(s, kp, late).find("fewer than"), std::string::npos);
  ErrorBoundOptions empty = opt;
  empty.check_until_s = empty.check_from_s;
  EXPECT_NE(message(s, kp, empty).find("ErrorBoundOptions.check_until_s"), std::string::npos);
  ExternalErrorSeries nan = s;
  nan.eddot(100, 1) = std::nan("");
  EXPECT_NE(message(nan, kp, opt).find("non-finite"), std::string::npos);
}

TEST(PosteriorMeanRkhsNorm, OneBasisPointIsAlphaOverSigmaF) {
  // mu = alpha e(x): mu = (alpha / sf2) k(x, z), ||mu||_k^2 = (alpha / sf2)^2 k(z, z) = alpha^2 / sf2
  gp::GpChannel ch;
  ch.hyper.signal_var = 4.0;
  ch.alpha = Eigen::VectorXd::Constant(1, 3.0);
  ch.basis = Eigen::MatrixXd::Zero(1, 2);
  EXPECT_NEAR(posterior_mean_rkhs_norm(ch), 1.5, 1e-12);
  // two far-apart points add in quadrature
  ch.alpha = Eigen::Vector2d(3.0, 4.0);
  ch.basis = Eigen::MatrixXd::Zero(2, 2);
  ch.basis(1, 0) = 100.0;
  EXPECT_NEAR(posterior_mean_rkhs_norm(ch), 2.5, 1e-12);
}

}  // namespace
}  // namespace peic::control
