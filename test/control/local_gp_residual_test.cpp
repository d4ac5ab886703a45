// LocalGpResidual (control/local_gp_residual.hpp): one expert is the GpResidual; with
// several, every query path (predict, predict_mean, Jets, fix_inputs + mean_free) gives the
// same gate-blended mean and its exact derivative, gate included, and none allocates.
#include "eigen_malloc_guard.hpp"  // first: before any Eigen header
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <random>

#include "peic/control/local_gp_residual.hpp"
#include "residual_queries.hpp"
#include "peic/gp/train.hpp"

namespace peic::control {
namespace {

double truth(double q, double qd, double qdd) { return 0.05 * qdd + 0.3 * std::sin(3.0 * q) + 0.1 * qd; }

// One coordinate (dof 1): x = (q, qd, qdd), q in [-1, 1], qd in [-1, 1], qdd in [-10, 10].
void data(int N, Eigen::MatrixXd& X, Eigen::MatrixXd& Y) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  X.resize(N, 3);
  Y.resize(N, 1);
  for (int i = 0; i < N; ++i) {
    X.row(i) << u(rng), u(rng), 10.0 * u(rng);
    Y(i, 0) = truth(X(i, 0), X(i, 1), X(i, 2));
  }
}

gp::FitOptions expert_options() {
  gp::FitOptions o;
  o.sparse = gp::SparseMethod::kVfe;
  o.num_basis = 25;
  o.optimize = false;
  gp::ChannelHyper h;
  h.lengthscales = Eigen::Vector3d(0.5, 1.0, 8.0);
  h.signal_var = 0.1;
  h.noise_var = 1e-5;
  o.initial_hyper = {h};
  o.normalize_targets = true;
  return o;
}

const gp::LocalGpModel& local_model(int K) {
  static std::map<int, gp::LocalGpModel> cache;
  auto it = cache.find(K);
  if (it != cache.end()) return it->second;
  Eigen::MatrixXd X, Y;
  data(600, X, Y);
  gp::LocalFitOptions lo;
  lo.num_experts = K;
  lo.active_experts = std::min(K, 3);
  lo.gate_inputs = {0, 1};  // (q, qd), as the learning pipeline gates
  lo.expert = expert_options();
  return cache.emplace(K, gp::fit_local(X, Y, lo)).first->second;
}

/// The gate picks the same experts at x and at x + h e_i for every input i (and - h).
bool same_gate(const gp::LocalGpModel& m, const double* x, double h) {
  gp::ExpertGate g0, g;
  gp::gate(m, x, g0);
  for (int i = 0; i < 3; ++i)
    for (double s : {-h, h}) {
      double y[3] = {x[0], x[1], x[2]};
      y[i] += s;
      gp::gate(m, y, g);
      for (int j = 0; j < g0.num_active; ++j)
        if (g.active[j] != g0.active[j]) return false;
    }
  return true;
}

double mean_at(const ResidualModel& r, ResidualWorkspace& ws, double q, double qd, double qdd) {
  const double x[3] = {q, qd, qdd};
  VecNd mu;
  r.predict_mean(ws, x, mu);
  return mu[0];
}

TEST(LocalGpResidual, OneExpertIsTheGpResidual) {
  const gp::LocalGpModel& m = local_model(1);
  const LocalGpResidual local(m, 1);
  const GpResidual single(m.expert(0), 1);
  auto wl = local.make_workspace(), ws = single.make_workspace();
  for (double qdd : {-30.0, -2.0, 4.0, 25.0}) {  // inside and beyond the data's qdd
    const double x[3] = {0.3, -0.2, qdd};
    VecNd a, va, b, vb;
    local.predict(*wl, x, a, va);
    single.predict(*ws, x, b, vb);
    EXPECT_EQ(a[0], b[0]);
    EXPECT_EQ(va[0], vb[0]);
    Jet1 xj[3] = {Jet1(0.3), Jet1(-0.2), Jet1(qdd)};
    xj[0].v[0] = 1.0;
    EXPECT_EQ(local.mean_channel(*wl, 0, xj).a, single.mean_channel(*ws, 0, xj).a);
    EXPECT_NEAR(local.mean_channel(*wl, 0, xj).v[0], single.mean_channel(*ws, 0, xj).v[0], 1e-14);
    const int free_q[1] = {0};
    local.fix_inputs(*wl, x, free_q, 1, 0, 1);
    single.fix_inputs(*ws, x, free_q, 1, 0, 1);
    double gl = 0, gs = 0;
    EXPECT_EQ(local.mean_free(*wl, 0, x, &gl), single.mean_free(*ws, 0, x, &gs));
    EXPECT_NEAR(gl, gs, 1e-14);
  }
}

TEST(LocalGpResidual, GradientsIncludeTheGateOnEveryPath) {
  const LocalGpResidual r(local_model(6), 1);
  auto ws = r.make_workspace();
  const double h = 1e-4;
  int blended = 0, checked = 0;
  for (double q : {-0.7, -0.1, 0.35, 0.8}) {
    for (double qdd : {-3.0, 6.0, 40.0}) {
      const double qd = 0.25;
      const double x[3] = {q, qd, qdd};
      if (!same_gate(r.model(), x, h)) continue;  // a step of the blend, no derivative there
      ++checked;
      const auto* lw = static_cast<LocalGpResidualWorkspace*>(ws.get());
      const double mu = mean_at(r, *ws, q, qd, qdd);
      blended += lw->gate.weight[1] > 0.05;
      const double fd_q = (mean_at(r, *ws, q + h, qd, qdd) - mean_at(r, *ws, q - h, qd, qdd)) / (2 * h);
      const double fd_qd = (mean_at(r, *ws, q, qd + h, qdd) - mean_at(r, *ws, q, qd - h, qdd)) / (2 * h);
      const double fd_qdd = (mean_at(r, *ws, q, qd, qdd + h) - mean_at(r, *ws, q, qd, qdd - h)) / (2 * h);
      Jet2 xj[3] = {Jet2(q), Jet2(qd), Jet2(qdd)};
      xj[0].v[0] = 1.0;
      xj[2].v[1] = 1.0;
      const Jet2 mj = r.mean_channel(*ws, 0, xj);
      EXPECT_NEAR(mj.a, mu, 1e-12);
      EXPECT_NEAR(mj.v[0], fd_q, 1e-6 * (1 + std::abs(fd_q)));
      EXPECT_NEAR(mj.v[1], fd_qdd, 1e-6 * (1 + std::abs(fd_qdd)));
      EXPECT_NEAR(r.mean_channel(*ws, 0, x), mu, 1e-12);
      // the BEM (q free) and two free inputs (q, qd) through fix_inputs + mean_free
      const int free_q[1] = {0}, free_two[2] = {0, 1};
      double g[2] = {0, 0};
      r.fix_inputs(*ws, x, free_q, 1, 0, 1);
      const double xf[1] = {q};
      EXPECT_NEAR(r.mean_free(*ws, 0, xf, g), mu, 1e-12);
      EXPECT_NEAR(g[0], fd_q, 1e-6 * (1 + std::abs(fd_q)));
      r.fix_inputs(*ws, x, free_two, 2, 0, 1);
      const double xf2[2] = {q, qd};
      EXPECT_NEAR(r.mean_free(*ws, 0, xf2, g), mu, 1e-12);
      EXPECT_NEAR(g[0], fd_q, 1e-6 * (1 + std::abs(fd_q)));
      EXPECT_NEAR(g[1], fd_qd, 1e-6 * (1 + std::abs(fd_qd)));
    }
  }
  EXPECT_GE(checked, 9);
  EXPECT_GT(blended, 2) << "the points must exercise the blend, not one expert alone";
}

TEST(LocalGpResidual, ExpertsFitTheTruthBetterThanOneOfThem) {
  // six experts of M = 25 against one GP of M = 25 on the same rows and hyperparameters
  const LocalGpResidual local(local_model(6), 1), one(local_model(1), 1);
  auto wl = local.make_workspace(), wo = one.make_workspace();
  double worst_local = 0.0, worst_one = 0.0;
  for (double q = -0.9; q <= 0.9; q += 0.05)
    for (double qdd : {-8.0, 0.0, 8.0}) {
      worst_local = std::max(worst_local, std::abs(mean_at(local, *wl, q, 0.1, qdd) - truth(q, 0.1, qdd)));
      worst_one = std::max(worst_one, std::abs(mean_at(one, *wo, q, 0.1, qdd) - truth(q, 0.1, qdd)));
    }
  // measured: local 0.027, one 0.044 (the targets' RMS is ~0.35)
  EXPECT_LT(worst_local, 0.8 * worst_one) << "local " << worst_local << ", one " << worst_one;
  EXPECT_LT(worst_local, 0.05);
}

TEST(LocalGpResidual, QueriesDoNotAllocate) {
  const LocalGpResidual r(local_model(6), 1);
  auto ws = r.make_workspace();
  g_eigen_assert_failed = false;
  Eigen::internal::set_is_malloc_allowed(false);
  const double sum = testing::query_every_path(r, *ws);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_FALSE(g_eigen_assert_failed) << "a local-experts query allocated";
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
}  // namespace peic::control
