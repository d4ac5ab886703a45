// Local GP experts (gp/local.hpp): one expert is the single GP; the gate picks the L nearest
// experts with weights that sum to one; experts over regions beat one GP of the same query
// size on data that vary by region; the queries allocate nothing; bad options are refused.
#define EIGEN_RUNTIME_NO_MALLOC
#undef NDEBUG  // keep Eigen's allocation assertions active in Release builds
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>

#include "gp_test_util.hpp"
#include "peic/core/error.hpp"
#include "peic/gp/local.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

using namespace peic::gp;
using namespace peic::gp::testing;

namespace {

/// y = sin(3 x0) + 0.1 x1 over x0 in [-3, 3], x1 in [-1, 1]: many wiggles along x0.
void wiggles(int N, unsigned seed, Eigen::MatrixXd& X, Eigen::MatrixXd& Y) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 0.01);
  X.resize(N, 2);
  Y.resize(N, 1);
  for (int r = 0; r < N; ++r) {
    X(r, 0) = 3.0 * u(rng);
    X(r, 1) = u(rng);
    Y(r, 0) = std::sin(3.0 * X(r, 0)) + 0.1 * X(r, 1) + n(rng);
  }
}

FitOptions fixed_vfe(int M, double lengthscale) {
  FitOptions o;
  o.sparse = SparseMethod::kVfe;
  o.num_basis = M;
  o.optimize = false;
  ChannelHyper h;
  h.lengthscales = Eigen::Vector2d(lengthscale, 2.0);
  h.signal_var = 1.0;
  h.noise_var = 1e-4;
  o.initial_hyper = {h};
  return o;
}

double rms(const Eigen::VectorXd& e) { return std::sqrt(e.squaredNorm() / static_cast<double>(e.size())); }

struct NoMalloc {
  NoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

/// Three one-point experts on a line, the gate on input 0 only.
LocalGpModel three_on_a_line(int active) {
  std::vector<GpModel> experts;
  Eigen::MatrixXd centers(3, 2);
  for (int k = 0; k < 3; ++k) {
    Eigen::MatrixXd X(3, 2), Y(3, 1);
    X << k - 1.0, 0.0, k - 1.1, 0.5, k - 0.9, -0.5;
    Y.setConstant(10.0 * k);
    FitOptions o = fixed_vfe(3, 1.0);
    o.sparse = SparseMethod::kNone;
    experts.push_back(fit(X, Y, o));
    centers.row(k) << k - 1.0, 0.0;
  }
  return LocalGpModel(centers, Eigen::Vector2d(2.0, 0.0), std::move(experts), active);
}

}  // namespace

TEST(LocalGp, OneExpertIsTheSingleGp) {
  Eigen::MatrixXd X, Y;
  make_data(200, 3, 4, X, Y);
  FitOptions o = fixed_vfe(30, 1.0);
  o.initial_hyper = {o.initial_hyper[0], o.initial_hyper[0]};
  for (auto& h : o.initial_hyper) h.lengthscales = Eigen::Vector3d(1.0, 2.0, 3.0);
  const GpModel single = fit(X, Y, o);
  LocalFitOptions lo;
  lo.num_experts = 1;
  lo.active_experts = 1;
  lo.expert = o;
  const LocalGpModel local = fit_local(X, Y, lo);
  ASSERT_EQ(local.num_experts(), 1);
  EXPECT_EQ(local.total_basis(0), single.num_basis(0));
  GpWorkspace ws(single);
  LocalGpWorkspace lws(local);
  Eigen::VectorXd m1(2), v1(2), m2(2), v2(2);
  for (int r = 0; r < 20; ++r) {
    const Eigen::VectorXd x = X.row(r).transpose() * 1.3;
    predict(single, ws, x, m1, v1);
    predict(local, lws, x, m2, v2);
    EXPECT_EQ(m1, m2);
    EXPECT_EQ(v1, v2);
    predict_mean(local, lws, x, m2);
    EXPECT_EQ(m1, m2);
  }
}

TEST(LocalGp, TheGateBlendsTheNearestExpertsWithWeightsThatSumToOne) {
  const LocalGpModel m = three_on_a_line(2);
  ExpertGate g;
  const double at_center[2] = {1.0, 7.0};  // input 1 is not gated
  gate(m, at_center, g);
  ASSERT_EQ(g.num_active, 2);
  EXPECT_EQ(g.active[0], 2);
  EXPECT_EQ(g.active[1], 1);
  EXPECT_DOUBLE_EQ(g.weight[0] + g.weight[1], 1.0);
  EXPECT_NEAR(g.weight[1] / g.weight[0], std::exp(-0.5 * 4.0), 1e-15);  // |G (x - c)|^2 = (2 * 1)^2
  const double halfway[2] = {-0.5, 0.0};
  gate(m, halfway, g);
  EXPECT_EQ(g.active[0], 0);  // a tie: the lower index first
  EXPECT_EQ(g.active[1], 1);
  EXPECT_DOUBLE_EQ(g.weight[0], 0.5);
  // far from every center: no underflow, the nearest takes (almost) all
  const double far[2] = {1e3, 0.0};
  gate(m, far, g);
  EXPECT_EQ(g.active[0], 2);
  EXPECT_DOUBLE_EQ(g.weight[0], 1.0);
  EXPECT_EQ(g.weight[1], 0.0);
  // a NaN input: finite weights that sum to one, never a crash
  const double nan[2] = {std::nan(""), 0.0};
  gate(m, nan, g);
  EXPECT_EQ(g.num_active, 2);
  EXPECT_DOUBLE_EQ(g.weight[0] + g.weight[1], 1.0);
  // the blend: at the midpoint of experts 0 and 1 (means 0 and 10), half of each
  LocalGpWorkspace ws(m);
  Eigen::VectorXd mean(1), var(1);
  predict(m, ws, Eigen::Vector2d(-0.5, 0.0), mean, var);
  GpWorkspace w0(m.expert(0)), w1(m.expert(1));
  Eigen::VectorXd a(1), b(1), va(1), vb(1);
  predict(m.expert(0), w0, Eigen::Vector2d(-0.5, 0.0), a, va);
  predict(m.expert(1), w1, Eigen::Vector2d(-0.5, 0.0), b, vb);
  EXPECT_NEAR(mean[0], 0.5 * (a[0] + b[0]), 1e-12);
  EXPECT_NEAR(var[0], 0.5 * (va[0] + vb[0]), 1e-12);
}

TEST(LocalGp, ExpertsOverRegionsBeatOneGpOfTheSameQuerySize) {
  Eigen::MatrixXd X, Y, Xt, Yt;
  wiggles(3000, 1, X, Y);
  wiggles(500, 2, Xt, Yt);
  // a query of the single GP touches 16 basis points; of the local model 2 experts x 8
  const GpModel single = fit(X, Y, fixed_vfe(16, 0.3));
  LocalFitOptions lo;
  lo.num_experts = 8;
  lo.active_experts = 2;
  lo.gate_inputs = {0};
  lo.expert = fixed_vfe(8, 0.3);
  const LocalGpModel local = fit_local(X, Y, lo);
  EXPECT_EQ(local.query_basis(0), 16);
  EXPECT_EQ(local.total_basis(0), 64);
  GpWorkspace ws(single);
  LocalGpWorkspace lws(local);
  Eigen::VectorXd es(Xt.rows()), el(Xt.rows()), m(1);
  for (Eigen::Index r = 0; r < Xt.rows(); ++r) {
    const Eigen::VectorXd x = Xt.row(r).transpose();
    predict_mean(single, ws, x, m);
    es[r] = m[0] - Yt(r, 0);
    predict_mean(local, lws, x, m);
    el[r] = m[0] - Yt(r, 0);
  }
  RecordProperty("rms_single", std::to_string(rms(es)));
  RecordProperty("rms_local", std::to_string(rms(el)));
  // measured: single 0.11, local 0.032 (RMS of y: 0.7)
  EXPECT_LT(rms(el), 0.5 * rms(es)) << "single " << rms(es) << ", local " << rms(el);
  EXPECT_LT(rms(el), 0.06);
}

TEST(LocalGp, QueriesDoNotAllocate) {
  Eigen::MatrixXd X, Y;
  wiggles(400, 3, X, Y);
  LocalFitOptions lo;
  lo.num_experts = 4;
  lo.active_experts = 2;
  lo.expert = fixed_vfe(10, 0.3);
  const LocalGpModel local = fit_local(X, Y, lo);
  LocalGpWorkspace ws(local);
  Eigen::VectorXd x = Eigen::Vector2d(0.3, -0.2), mean(1), var(1);
  Eigen::Vector2d xf(1.2, 0.1);
  double sum = 0;
  {
    NoMalloc guard;
    predict(local, ws, x, mean, var);
    sum += mean[0] + var[0];
    predict_mean(local, ws, xf, mean);
    sum += mean[0];
  }
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(LocalGp, BadOptionsAndModelsAreRefused) {
  Eigen::MatrixXd X, Y;
  wiggles(50, 4, X, Y);
  LocalFitOptions lo;
  lo.expert = fixed_vfe(5, 0.3);
  lo.num_experts = 60;  // more experts than rows
  EXPECT_THROW(fit_local(X, Y, lo), peic::Error);
  lo.num_experts = 3;
  lo.active_experts = 4;
  EXPECT_THROW(fit_local(X, Y, lo), peic::Error);
  lo.active_experts = 2;
  lo.gate_inputs = {5};
  EXPECT_THROW(fit_local(X, Y, lo), peic::Error);
  lo.gate_inputs = {};
  Eigen::MatrixXd Xc = X;
  Xc.setConstant(1.0);  // nothing for the gate to tell apart
  EXPECT_THROW(fit_local(Xc, Y, lo), peic::Error);
  const LocalGpModel good = fit_local(X, Y, lo);
  EXPECT_THROW(LocalGpModel(good.centers(), -good.gate_scale(), good.experts(), 2), peic::Error);
  EXPECT_THROW(LocalGpModel(good.centers().topRows(2), good.gate_scale(), good.experts(), 2), peic::Error);
  EXPECT_THROW(LocalGpModel(good.centers(), good.gate_scale(), good.experts(), 0), peic::Error);
  EXPECT_THROW(LocalGpModel(good.centers(), Eigen::Vector2d::Zero(), good.experts(), 1), peic::Error);
  EXPECT_THROW(LocalGpModel(Eigen::MatrixXd(0, 2), good.gate_scale(), {}, 1), peic::Error);
}
