// Cross-check against scikit-learn (fixtures from scripts/make_gp_fixtures.py):
// same hyperparameters -> same mean and latent variance to 1e-8 relative; our
// training reaches a log marginal likelihood at least sklearn's optimum (1e-3 rel).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "gp_test_util.hpp"
#include "peic/gp/csv.hpp"
#include "peic/gp/exact.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

using namespace peic::gp;
using namespace peic::gp::testing;

namespace {

struct Case {
  std::string name;
};

class SklearnTest : public ::testing::TestWithParam<std::string> {};

void load(const std::string& name, Eigen::MatrixXd& X, Eigen::MatrixXd& Y, Eigen::MatrixXd& Xq,
          std::vector<SkOutput>& sk, std::vector<std::string>& xs, std::vector<std::string>& ys) {
  sk = read_sklearn(name);
  xs = read_sklearn_inputs(name);
  ys.clear();
  for (const auto& s : sk) ys.push_back(s.name);
  X = read_csv_columns(data_dir() + name + "_train.csv", xs);
  Y = read_csv_columns(data_dir() + name + "_train.csv", ys);
  Xq = read_csv_columns(data_dir() + name + "_query.csv", xs);
}

}  // namespace

TEST_P(SklearnTest, SameHyperparametersSamePrediction) {
  Eigen::MatrixXd X, Y, Xq;
  std::vector<SkOutput> sk;
  std::vector<std::string> xs, ys;
  load(GetParam(), X, Y, Xq, sk, xs, ys);
  FitOptions opt;
  opt.optimize = false;
  for (const auto& s : sk) opt.initial_hyper.push_back(s.hyper);
  opt.input_names = xs;
  opt.output_names = ys;
  const GpModel model = fit(X, Y, opt);
  GpWorkspace ws(model);
  Eigen::VectorXd mean(model.num_outputs()), var(model.num_outputs());
  double worst_mean = 0, worst_var = 0;
  for (Eigen::Index r = 0; r < Xq.rows(); ++r) {
    const Eigen::VectorXd x = Xq.row(r).transpose();
    predict(model, ws, x, mean, var);
    for (int c = 0; c < model.num_outputs(); ++c) {
      const double m_ref = sk[c].mean[r], v_ref = sk[c].var[r];
      const double em = std::abs(mean[c] - m_ref) / std::abs(m_ref);
      const double ev = std::abs(var[c] - v_ref) / std::abs(v_ref);
      worst_mean = std::max(worst_mean, em);
      worst_var = std::max(worst_var, ev);
      EXPECT_LE(em, 1e-8) << "mean, output " << ys[c] << ", query row " << r;
      EXPECT_LE(ev, 1e-8) << "variance, output " << ys[c] << ", query row " << r;
    }
  }
  // Same LML at the same hyperparameters, too.
  for (int c = 0; c < model.num_outputs(); ++c)
    EXPECT_NEAR(model.channel(c).log_marginal_likelihood, sk[c].lml, 1e-9 * std::abs(sk[c].lml));
  RecordProperty("worst_mean_rel", std::to_string(worst_mean));
  RecordProperty("worst_var_rel", std::to_string(worst_var));
  std::printf("[ sklearn  ] %s: worst relative difference mean %.3g, variance %.3g\n", GetParam().c_str(), worst_mean,
              worst_var);
}

TEST_P(SklearnTest, TrainingReachesSklearnOptimum) {
  Eigen::MatrixXd X, Y, Xq;
  std::vector<SkOutput> sk;
  std::vector<std::string> xs, ys;
  load(GetParam(), X, Y, Xq, sk, xs, ys);
  FitOptions opt;
  opt.restarts = 5;
  opt.input_names = xs;
  opt.output_names = ys;
  const GpModel model = fit(X, Y, opt);
  for (int c = 0; c < model.num_outputs(); ++c) {
    const double ours = model.channel(c).log_marginal_likelihood;
    std::printf("[ sklearn  ] %s/%s: LML ours %.12g, sklearn %.12g\n", GetParam().c_str(), ys[c].c_str(), ours,
                sk[c].lml);
    EXPECT_GE(ours, sk[c].lml - 1e-3 * std::abs(sk[c].lml)) << ys[c];
    // and the reported LML is the LML at the reported hyperparameters
    EXPECT_NEAR(exact_log_marginal_likelihood(X, Y.col(c), model.hyper(c)), ours, 1e-9 * std::abs(ours));
  }
}

INSTANTIATE_TEST_SUITE_P(Fixtures, SklearnTest, ::testing::Values("sk2d", "sk3d"));
