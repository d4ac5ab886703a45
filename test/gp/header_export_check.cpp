// Compiles a model exported as a C++ header (constexpr arrays, no file system)
// and checks it predicts exactly what the same model loaded from its .gpm does.
#include <gtest/gtest.h>

#include <cmath>

#include "gp_fixture_model.hpp"
#include "peic/gp/export_header.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/gp/predict.hpp"

using namespace peic::gp;
namespace fm = peic_test::fixture_model;

static_assert(fm::kInputDim == 2 && fm::kNumOutputs == 2, "exported sizes are compile-time constants");
static_assert(fm::kModel.channels[0].num_basis == 60, "exported model is constexpr data");

namespace {
/// sum_j |alpha_j e_j|: what the mean's rounding scales with (the kernels of the library, chosen
/// for the CPU, and the header's plain Eigen sum in different orders). eq. (14)
double mean_condition(const GpModel& m, int c, const double* x) {
  const GpChannel& ch = m.channel(c);
  double s = 0;
  for (int j = 0; j < ch.num_basis(); ++j) {
    double d = 0;
    for (int i = 0; i < m.input_dim(); ++i) {
      const double t = ch.basis(j, i) - ch.sqrt_w[i] * (x[i] - m.x_offset()[i]);
      d += t * t;
    }
    s += std::abs(ch.alpha[j]) * std::exp(-0.5 * d);
  }
  return s;
}
}  // namespace

TEST(GpHeaderExport, SamePredictionsAsTheModelFile) {
  const GpModel m = load_model(PEIC_GP_FIXTURE_MODEL);
  GpWorkspace ws(m);
  Eigen::VectorXd mean(2), var(2);
  double scratch[2 * fm::kMaxBasis];
  for (int k = 0; k < 25; ++k) {
    const double x[2] = {-2.0 + 0.17 * k, 5.0 - 0.4 * k};
    predict(m, ws, Eigen::Map<const Eigen::VectorXd>(x, 2), mean, var);
    for (int c = 0; c < 2; ++c) {
      double sm = 0, sv = 0;
      static_predict(fm::kModel, c, x, scratch, &sm, &sv);
      const double tol = 1e-13 * (1 + mean_condition(m, c, x));
      EXPECT_NEAR(sm, mean[c], tol);
      EXPECT_NEAR(sv, var[c], 1e-12 * (1 + var[c]));
      EXPECT_NEAR(static_predict_mean(fm::kModel, c, x, scratch), mean[c], tol);
    }
  }
  EXPECT_EQ(std::string(fm::kOutputNames[1]), "hu");
  // and back to a GpModel
  const GpModel r = from_static(fm::kModel);
  GpWorkspace wr(r);
  Eigen::VectorXd m2(2), v2(2);
  const Eigen::Vector2d x(0.3, -1.0);
  predict(m, ws, x, mean, var);
  predict(r, wr, x, m2, v2);
  EXPECT_EQ(mean, m2);
  EXPECT_EQ(var, v2);
}
