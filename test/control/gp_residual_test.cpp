// GpResidual beyond the data (control/gp_residual.hpp): inside the data's qdd
// range it is the plain GP; beyond it the mean is linear in qdd with the GP's
// slope at the boundary, the variance is the plain GP's at the real x, and every
// query path (predict, predict_mean, Jets, fix_inputs + mean_free) agrees and
// stays allocation-free.
#include "eigen_malloc_guard.hpp"  // first: before any Eigen header
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "peic/control/gp_residual.hpp"
#include "residual_queries.hpp"
#include "peic/gp/train.hpp"

namespace peic::control {
namespace {

constexpr double kSlope = 0.05;  // the "inertia error" the GP learns: y = kSlope qdd + 0.3 sin q
double truth(double q, double qdd) { return kSlope * qdd + 0.3 * std::sin(q); }

// One coordinate (dof 1): x = (q, qd, qdd), q in [-0.5, 0.5], qd in [-1, 1], qdd in [-10, 10].
const gp::GpModel& model() {
  static const gp::GpModel m = [] {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::normal_distribution<double> noise(0.0, 0.002);
    const int N = 160;
    Eigen::MatrixXd X(N, 3), Y(N, 1);
    for (int i = 0; i < N; ++i) {
      X.row(i) << 0.5 * u(rng), u(rng), 10.0 * u(rng);
      Y(i, 0) = truth(X(i, 0), X(i, 2)) + noise(rng);
    }
    gp::FitOptions o;
    o.restarts = 1;
    o.normalize_inputs = true;
    o.normalize_targets = true;
    return gp::fit(X, Y, o);
  }();
  return m;
}

/// A GpResidual with a workspace of its own, queried as a controller queries it.
struct Residual {
  explicit Residual(const gp::GpModel& m, int dof, bool linear_qdd = true)
      : model(m, dof, linear_qdd), ws(model.make_workspace()) {}
  void predict(const double* x, VecNd& mean, VecNd& var) { model.predict(*ws, x, mean, var); }
  void predict_mean(const double* x, VecNd& mean) { model.predict_mean(*ws, x, mean); }
  template <class T>
  T mean_channel(int c, const T* x) {
    return model.mean_channel(*ws, c, x);
  }
  void fix_inputs(const double* x, const int* free, int k, int c0, int c1) { model.fix_inputs(*ws, x, free, k, c0, c1); }
  double mean_free(int c, const double* xf, double* grad) { return model.mean_free(*ws, c, xf, grad); }
  double input_lower(int i) const { return model.input_lower(i); }
  double input_upper(int i) const { return model.input_upper(i); }
  GpResidual model;
  std::unique_ptr<ResidualWorkspace> ws;
};

double mean_at(Residual& r, double q, double qd, double qdd) {
  const double x[3] = {q, qd, qdd};
  VecNd mu;
  r.predict_mean(x, mu);
  return mu[0];
}

TEST(GpResidual, TheQddRangeIsTheDataRange) {
  Residual r(model(), 1);
  EXPECT_GT(r.input_upper(2), 9.0);
  EXPECT_LE(r.input_upper(2), 10.0);
  EXPECT_LT(r.input_lower(2), -9.0);
  EXPECT_GE(r.input_lower(2), -10.0);
  for (int i = 0; i < 2; ++i) {  // q and qd are never limited
    EXPECT_TRUE(std::isinf(r.input_lower(i)));
    EXPECT_TRUE(std::isinf(r.input_upper(i)));
  }
  Residual plain(model(), 1, false);
  EXPECT_TRUE(std::isinf(plain.input_upper(2)));
}

TEST(GpResidual, InsideTheDataItIsThePlainGp) {
  Residual lin(model(), 1), plain(model(), 1, false);
  for (double qdd : {-8.0, -1.0, 0.0, 3.5, 8.0}) {
    const double x[3] = {0.2, -0.3, qdd};
    VecNd m1, v1, m2, v2;
    lin.predict(x, m1, v1);
    plain.predict(x, m2, v2);
    EXPECT_EQ(m1[0], m2[0]);
    EXPECT_EQ(v1[0], v2[0]);
    EXPECT_NEAR(m1[0], truth(0.2, qdd), 0.02);
  }
}

TEST(GpResidual, BeyondTheDataTheMeanIsLinearInQdd) {
  Residual lin(model(), 1), plain(model(), 1, false);
  const double l = model().hyper(0).lengthscales[2];  // the qdd lengthscale (long: y is linear in qdd)
  for (double qdd : {-300.0, -100.0, 40.0, 100.0, 300.0, lin.input_upper(2) + 5 * l, lin.input_lower(2) - 5 * l}) {
    const double want = truth(0.2, qdd);
    // the boundary slope, carried out: within 5 % of the true affine model
    EXPECT_NEAR(mean_at(lin, 0.2, -0.3, qdd), want, 0.05 * std::abs(want)) << "qdd " << qdd;
  }
  // five lengthscales beyond the data the plain GP has decayed to its prior mean
  for (double qdd : {lin.input_upper(2) + 5 * l, lin.input_lower(2) - 5 * l})
    EXPECT_LT(std::abs(mean_at(plain, 0.2, -0.3, qdd)), 0.1 * std::abs(truth(0.2, qdd))) << "qdd " << qdd;
  // continuous across the boundary
  const double hi = lin.input_upper(2);
  EXPECT_NEAR(mean_at(lin, 0.2, -0.3, hi - 1e-9), mean_at(lin, 0.2, -0.3, hi + 1e-9), 1e-8);
  // the variance is the plain GP's at the real x: it still grows away from the data
  const double x[3] = {0.2, -0.3, 100.0}, x_in[3] = {0.2, -0.3, 5.0};
  VecNd m1, v1, m2, v2, m3, v3;
  lin.predict(x, m1, v1);
  plain.predict(x, m2, v2);
  lin.predict(x_in, m3, v3);
  EXPECT_EQ(v1[0], v2[0]);
  EXPECT_GT(v1[0], 100.0 * v3[0]);
  EXPECT_EQ(m1[0], mean_at(lin, 0.2, -0.3, 100.0));
}

TEST(GpResidual, GradientsAgreeOnEveryPathBeyondTheData) {
  Residual r(model(), 1);
  // central differences with h = 1e-3 (the means carry ~1e-11 of exp rounding)
  const double h = 1e-3;
  for (double qdd : {60.0, -150.0, 5.0}) {
    const double q = 0.1, qd = 0.4;
    const double fd_qdd = (mean_at(r, q, qd, qdd + h) - mean_at(r, q, qd, qdd - h)) / (2 * h);
    const double fd_q = (mean_at(r, q + h, qd, qdd) - mean_at(r, q - h, qd, qdd)) / (2 * h);
    // Jets (the BEM's Ceres path)
    Jet1 xj[3] = {Jet1(q), Jet1(qd), Jet1(qdd)};
    xj[2].v[0] = 1.0;
    const Jet1 mj = r.mean_channel(0, xj);
    EXPECT_NEAR(mj.a, mean_at(r, q, qd, qdd), 1e-9);
    EXPECT_NEAR(mj.v[0], fd_qdd, 1e-6 * (1 + std::abs(fd_qdd)));
    Jet1 xq[3] = {Jet1(q), Jet1(qd), Jet1(qdd)};
    xq[0].v[0] = 1.0;
    EXPECT_NEAR(r.mean_channel(0, xq).v[0], fd_q, 1e-6 * (1 + std::abs(fd_q)));
    // the Newton row solve: qdd free
    const double x[3] = {q, qd, qdd};
    const int free_qdd[1] = {2};
    r.fix_inputs(x, free_qdd, 1, 0, 1);
    double g = 0.0;
    const double xf[1] = {qdd};
    EXPECT_NEAR(r.mean_free(0, xf, &g), mean_at(r, q, qd, qdd), 1e-9);
    EXPECT_NEAR(g, fd_qdd, 1e-6 * (1 + std::abs(fd_qdd)));
    // the BEM: q free with qdd fixed (beyond the data: the cross term d2mu/dq dqdd counts)
    const int free_q[1] = {0};
    r.fix_inputs(x, free_q, 1, 0, 1);
    const double qf[1] = {q};
    EXPECT_NEAR(r.mean_free(0, qf, &g), mean_at(r, q, qd, qdd), 1e-9);
    EXPECT_NEAR(g, fd_q, 1e-6 * (1 + std::abs(fd_q)));
    // two free inputs, q and qdd, only qdd beyond the data (the cross term again)
    const int free_both[2] = {0, 2};
    r.fix_inputs(x, free_both, 2, 0, 1);
    double g2[2] = {0.0, 0.0};
    const double xf2[2] = {q, qdd};
    EXPECT_NEAR(r.mean_free(0, xf2, g2), mean_at(r, q, qd, qdd), 1e-9);
    EXPECT_NEAR(g2[0], fd_q, 1e-6 * (1 + std::abs(fd_q)));
    EXPECT_NEAR(g2[1], fd_qdd, 1e-6 * (1 + std::abs(fd_qdd)));
  }
}

TEST(GpResidual, QueriesBeyondTheDataDoNotAllocate) {
  Residual r(model(), 1);
  g_eigen_assert_failed = false;
  Eigen::internal::set_is_malloc_allowed(false);
  const double sum = testing::query_every_path(r.model, *r.ws);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_FALSE(g_eigen_assert_failed) << "a query beyond the data allocated";
  EXPECT_TRUE(std::isfinite(sum));
}

// Model and data apart: one GpResidual, two workspaces; interleaved queries of two callers
// give what each gets alone (nothing of a query lives in the model).
TEST(GpResidual, OneModelServesTwoWorkspaces) {
  const GpResidual shared(model(), 1);
  const std::unique_ptr<ResidualWorkspace> wa = shared.make_workspace(), wb = shared.make_workspace();
  Residual alone_a(model(), 1), alone_b(model(), 1);
  const int free_q[1] = {0};
  for (double qdd : {-200.0, -3.0, 0.5, 7.0, 120.0}) {
    const double xa[3] = {0.1, 0.4, qdd}, xb[3] = {-0.2, -0.7, -0.5 * qdd};
    shared.fix_inputs(*wa, xa, free_q, 1, 0, 1);
    shared.fix_inputs(*wb, xb, free_q, 1, 0, 1);  // between a's fix_inputs and a's mean_free
    alone_a.fix_inputs(xa, free_q, 1, 0, 1);
    alone_b.fix_inputs(xb, free_q, 1, 0, 1);
    double ga = 0, gb = 0, ra = 0, rb = 0;
    const double qa[1] = {0.15}, qb[1] = {-0.25};
    EXPECT_EQ(shared.mean_free(*wa, 0, qa, &ga), alone_a.mean_free(0, qa, &ra));
    EXPECT_EQ(shared.mean_free(*wb, 0, qb, &gb), alone_b.mean_free(0, qb, &rb));
    EXPECT_EQ(ga, ra);
    EXPECT_EQ(gb, rb);
    VecNd ma, va, mb, vb, m1, v1;
    shared.predict(*wa, xa, ma, va);
    shared.predict(*wb, xb, mb, vb);
    alone_a.predict(xa, m1, v1);
    EXPECT_EQ(ma[0], m1[0]);
    EXPECT_EQ(va[0], v1[0]);
    alone_b.predict(xb, m1, v1);
    EXPECT_EQ(mb[0], m1[0]);
  }
}

TEST(GpResidual, NonFiniteInputsGiveNonFiniteMeansNotACrash) {
  Residual r(model(), 1);
  const double x[3] = {0.1, 0.4, std::nan("")};
  VecNd mu, var;
  r.predict(x, mu, var);
  EXPECT_FALSE(std::isfinite(mu[0]));  // the controller then commands zero (controller.hpp)
  EXPECT_GE(var[0], 0.0);
}

}  // namespace
}  // namespace peic::control
