// The query path allocates nothing: run under EIGEN_RUNTIME_NO_MALLOC with
// malloc forbidden (Eigen asserts on any heap allocation), for dynamic and
// fixed-size inputs, exact and sparse models, and the Jet-templated mean.
#define EIGEN_RUNTIME_NO_MALLOC
#undef NDEBUG  // keep Eigen's allocation assertions active in Release builds
#include <gtest/gtest.h>

#include <ceres/jet.h>

#include <Eigen/Core>

#include "gp_test_util.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

using namespace peic::gp;
using namespace peic::gp::testing;

namespace {
struct NoMalloc {
  NoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

GpModel model_for(SparseMethod s) {
  Eigen::MatrixXd X, Y;
  make_data(80, 9, 5, X, Y);
  FitOptions o;
  o.sparse = s;
  o.num_basis = 20;
  o.optimize = false;
  ChannelHyper h;
  h.lengthscales = Eigen::VectorXd::Constant(9, 3.0);
  h.signal_var = 1.0;
  h.noise_var = 0.01;
  o.initial_hyper = {h, h};
  return fit(X, Y, o);
}
}  // namespace

TEST(GpNoMalloc, GuardIsActive) {
  // Sanity: the guard really catches an allocation (Eigen asserts -> death).
  EXPECT_DEATH(
      {
        NoMalloc guard;
        Eigen::VectorXd v(100);
        v.setZero();
      },
      "");
}

TEST(GpNoMalloc, PredictDynamicAndFixedSizeInputs) {
  for (SparseMethod s : {SparseMethod::kNone, SparseMethod::kSoD, SparseMethod::kVfe}) {
    const GpModel model = model_for(s);
    GpWorkspace ws(model);
    Eigen::VectorXd x = Eigen::VectorXd::Constant(9, 0.3), mean(2), var(2);
    Eigen::Matrix<double, 9, 1> xf = x;
    Eigen::Vector2d mf, vf;
    double m = 0, v = 0, mj = 0;
    ceres::Jet<double, 3> xj[9];
    for (int i = 0; i < 9; ++i) xj[i] = ceres::Jet<double, 3>(0.3, i % 3);
    ceres::Jet<double, 3> jet;
    {
      NoMalloc guard;
      predict(model, ws, x, mean, var);
      predict_mean(model, ws, x, mean);
      predict(model, ws, xf, mf, vf);  // fixed-size in and out
      predict_mean(model, ws, xf, mf);
      predict_channel(model, ws, 1, xf, m, v);
      mj = predict_mean_channel<double>(model, 0, xf.data());
      jet = predict_mean_channel(model, 1, xj);
    }
    EXPECT_NEAR(mean[0], mf[0], 1e-14);
    EXPECT_NEAR(var[1], vf[1], 1e-14);
    EXPECT_NEAR(mj, mean[0], 1e-12);
    EXPECT_NEAR(jet.a, mean[1], 1e-12);
    EXPECT_TRUE(jet.v.allFinite());
  }
}

TEST(GpNoMalloc, LargeBasisStillAllocationFree) {
  Eigen::MatrixXd X, Y;
  make_data(400, 9, 6, X, Y);
  FitOptions o;
  o.optimize = false;
  ChannelHyper h;
  h.lengthscales = Eigen::VectorXd::Constant(9, 2.0);
  h.signal_var = 1.0;
  h.noise_var = 0.01;
  o.initial_hyper = {h, h};
  const GpModel model = fit(X, Y, o);
  GpWorkspace ws(model);
  Eigen::Matrix<double, 9, 1> x = Eigen::Matrix<double, 9, 1>::Constant(0.2);
  Eigen::Vector2d mean, var;
  {
    NoMalloc guard;
    predict(model, ws, x, mean, var);
  }
  EXPECT_TRUE(mean.allFinite());
  EXPECT_GE(var.minCoeff(), 0.0);
}
