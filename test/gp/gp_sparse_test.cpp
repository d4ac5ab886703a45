// Sparse GPs: greedy subset of data and VFE inducing points. Both reduce the
// query to M-vectors and M x M matrices, whatever N; both approximate the exact GP.
#include <gtest/gtest.h>

#include <set>

#include "gp_test_util.hpp"
#include "peic/gp/exact.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/sparse.hpp"
#include "peic/gp/train.hpp"

using namespace peic::gp;
using namespace peic::gp::testing;

namespace {
ChannelHyper hyp() {
  ChannelHyper h;
  h.lengthscales = Eigen::Vector2d(1.2, 2.4);
  h.signal_var = 1.5;
  h.noise_var = 0.0025;
  return h;
}
}  // namespace

TEST(GpSparse, GreedySelectionPicksDistinctSpreadPoints) {
  Eigen::MatrixXd X, Y;
  make_data(300, 2, 31, X, Y);
  const auto idx = greedy_variance_selection(X, hyp(), 25);
  ASSERT_EQ(idx.size(), 25u);
  EXPECT_EQ(std::set<int>(idx.begin(), idx.end()).size(), 25u);
  // duplicates only: selection stops early instead of picking the same point twice
  Eigen::MatrixXd D = Eigen::MatrixXd::Ones(10, 2);
  EXPECT_EQ(greedy_variance_selection(D, hyp(), 5).size(), 1u);
}

TEST(GpSparse, SodAndVfeApproximateTheExactGp) {
  Eigen::MatrixXd X, Y;
  make_data(400, 2, 32, X, Y);
  FitOptions o;
  o.optimize = false;
  o.initial_hyper = {hyp(), hyp()};
  const GpModel exact = fit(X, Y, o);
  o.num_basis = 60;
  o.sparse = SparseMethod::kSoD;
  const GpModel sod = fit(X, Y, o);
  o.sparse = SparseMethod::kVfe;
  const GpModel vfe = fit(X, Y, o);
  EXPECT_EQ(sod.num_basis(0), 60);
  EXPECT_EQ(vfe.num_basis(1), 60);
  EXPECT_EQ(vfe.channel(0).var_factor.rows(), 60);
  EXPECT_EQ(vfe.n_train(), 400);
  EXPECT_LE(vfe.channel(0).log_marginal_likelihood, exact.channel(0).log_marginal_likelihood);
  GpWorkspace we(exact), ws(sod), wv(vfe);
  Eigen::VectorXd me(2), ve(2), ms(2), vs(2), mv(2), vv(2);
  double err_s = 0, err_v = 0;
  for (int q = 0; q < 50; ++q) {
    const Eigen::Vector2d x = Eigen::Vector2d::Random().cwiseProduct(Eigen::Vector2d(1.8, 3.6));
    predict(exact, we, x, me, ve);
    predict(sod, ws, x, ms, vs);
    predict(vfe, wv, x, mv, vv);
    err_s = std::max(err_s, (ms - me).cwiseAbs().maxCoeff());
    err_v = std::max(err_v, (mv - me).cwiseAbs().maxCoeff());
    EXPECT_GE(vv.minCoeff(), 0.0);
    EXPECT_GE(vs.minCoeff(), 0.0);
    EXPECT_LE(vv[0], hyp().signal_var + 1e-12);
  }
  EXPECT_LT(err_s, 0.1);
  EXPECT_LT(err_v, 0.05);
}

TEST(GpSparse, VfeWithAllPointsIsTheExactGp) {
  Eigen::MatrixXd X, Y;
  make_data(30, 2, 33, X, Y);
  ChannelHyper h = hyp();
  h.noise_var = 0.05;
  FitOptions o;
  o.optimize = false;
  o.initial_hyper = {h, h};
  const GpModel exact = fit(X, Y, o);
  o.sparse = SparseMethod::kVfe;
  o.num_basis = 30;
  const GpModel vfe = fit(X, Y, o);  // greedy selection of all 30 points: Z = X
  ASSERT_EQ(vfe.num_basis(0), 30);
  GpWorkspace we(exact), wv(vfe);
  Eigen::VectorXd me(2), ve(2), mv(2), vv(2);
  for (int q = 0; q < 20; ++q) {
    const Eigen::Vector2d x = Eigen::Vector2d::Random().cwiseProduct(Eigen::Vector2d(2.0, 4.0));
    predict(exact, we, x, me, ve);
    predict(vfe, wv, x, mv, vv);
    EXPECT_NEAR(mv[0], me[0], 1e-6);
    EXPECT_NEAR(vv[1], ve[1], 1e-6);
  }
}

TEST(GpSparse, TrainingImprovesTheBound) {
  Eigen::MatrixXd X, Y;
  make_data(500, 3, 34, X, Y);
  FitOptions o;
  o.sparse = SparseMethod::kVfe;
  o.num_basis = 40;
  o.restarts = 2;
  o.hyperopt_subset = 150;
  const GpModel trained = fit(X, Y, o);
  FitOptions f = o;
  f.optimize = false;
  f.initial_hyper = start_points(X, Y.col(0), 1, 1);
  f.initial_hyper.push_back(start_points(X, Y.col(1), 1, 1)[0]);
  const GpModel untrained = fit(X, Y, f);
  for (int c = 0; c < 2; ++c)
    EXPECT_GT(trained.channel(c).log_marginal_likelihood, untrained.channel(c).log_marginal_likelihood);
  o.sparse = SparseMethod::kSoD;
  const GpModel sod = fit(X, Y, o);
  EXPECT_EQ(sod.num_basis(0), 40);
  EXPECT_TRUE(std::isfinite(sod.channel(0).log_marginal_likelihood));
}
