// The query kernels of every ISA this CPU runs (portable Eigen, AVX2 + FMA, AVX-512F) against
// a long-double evaluation of eq. (14) from the model's own arrays: basis counts that are not
// multiples of the SIMD width or of the variance panel (the tails), inputs far from the data
// (e underflows to 0), and the partial-input queries of the BEM.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <vector>

#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

namespace peic::gp {
namespace {

constexpr int kDim = 9;

GpModel model_with_basis(int M, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd X(M, kDim), Y(M, 1);
  for (int r = 0; r < M; ++r) {
    double s = 0;
    for (int i = 0; i < kDim; ++i) s += std::sin(2.0 * (X(r, i) = u(rng)) + 0.3 * i);
    Y(r, 0) = s + 0.05 * u(rng);
  }
  FitOptions o;
  o.optimize = false;
  ChannelHyper h;
  h.lengthscales = Eigen::VectorXd::Constant(kDim, 0.7);
  h.signal_var = 1.3;
  h.noise_var = 1e-2;
  o.initial_hyper = {h};
  return fit(X, Y, o);
}

struct Exact {
  long double mean = 0, var = 0, scale = 0;  // scale: sum |alpha_j e_j| (the mean's condition)
  std::vector<long double> grad;
};

Exact exact(const GpModel& model, const Eigen::VectorXd& x) {
  const GpChannel& ch = model.channel(0);
  const int M = ch.num_basis();
  std::vector<long double> e(M);
  Exact r;
  r.grad.assign(kDim, 0.0L);
  for (int j = 0; j < M; ++j) {
    long double d = 0;
    for (int i = 0; i < kDim; ++i) {
      const long double t = ch.basis(j, i) - static_cast<long double>(ch.sqrt_w[i]) * (x[i] - model.x_offset()[i]);
      d += t * t;
    }
    e[j] = std::exp(-0.5L * d);
    r.mean += ch.alpha[j] * e[j];
    r.scale += std::fabs(ch.alpha[j] * e[j]);
    for (int i = 0; i < kDim; ++i)
      r.grad[i] += ch.alpha[j] * e[j] * ch.sqrt_w[i] *
                   (ch.basis(j, i) - static_cast<long double>(ch.sqrt_w[i]) * (x[i] - model.x_offset()[i]));
  }
  r.mean += ch.prior_mean;
  long double q = 0;
  for (int i = 0; i < M; ++i) {
    long double t = 0;
    for (int k = 0; k <= i; ++k) t += ch.var_factor(i, k) * e[k];
    q += t * t;
  }
  r.var = std::max(0.0L, ch.hyper.signal_var - q);
  return r;
}

std::vector<KernelIsa> isas_of_this_cpu() {
  std::vector<KernelIsa> out;
  const KernelIsa before = kernel_isa();
  for (KernelIsa isa : {KernelIsa::kPortable, KernelIsa::kAvx2, KernelIsa::kAvx512})
    if (set_kernel_isa(isa)) out.push_back(isa);
  set_kernel_isa(before);
  return out;
}

class Kernels : public ::testing::TestWithParam<int> {};

TEST_P(Kernels, EveryIsaAgreesWithTheLongDoubleEvaluation) {
  const int M = GetParam();
  const GpModel model = model_with_basis(M, 100 + M);
  const double sf2 = model.channel(0).hyper.signal_var;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  std::vector<Eigen::VectorXd> points;
  for (int p = 0; p < 40; ++p) {
    Eigen::VectorXd x(kDim);
    for (int i = 0; i < kDim; ++i) x[i] = u(rng);
    points.push_back(x);
  }
  points.push_back(Eigen::VectorXd::Constant(kDim, 40.0));  // far from every basis point: e = 0
  const KernelIsa before = kernel_isa();
  for (KernelIsa isa : isas_of_this_cpu()) {
    ASSERT_TRUE(set_kernel_isa(isa));
    SCOPED_TRACE(kernel_isa_name(isa));
    GpWorkspace ws(model);
    Eigen::VectorXd mean(1), var(1), mean_only(1), grad(kDim);
    for (const Eigen::VectorXd& x : points) {
      const Exact r = exact(model, x);
      const double tol_mean = 1e-13 * static_cast<double>(r.scale) + 1e-15;
      predict(model, ws, x, mean, var);
      predict_mean(model, ws, x, mean_only);
      EXPECT_NEAR(mean[0], static_cast<double>(r.mean), tol_mean);
      EXPECT_EQ(mean_only[0], mean[0]);
      EXPECT_NEAR(var[0], static_cast<double>(r.var), 1e-13 * sf2);
      double m1 = 0, v1 = 0;
      predict_channel(model, ws, 0, x, m1, v1);
      EXPECT_EQ(m1, mean[0]);
      EXPECT_EQ(v1, var[0]);
      const double mg = predict_mean_grad(model, ws, 0, x, grad);
      EXPECT_NEAR(mg, static_cast<double>(r.mean), tol_mean);
      for (int i = 0; i < kDim; ++i) EXPECT_NEAR(grad[i], static_cast<double>(r.grad[i]), 1e-12 * static_cast<double>(r.scale) + 1e-15);
      // the BEM's queries: one and two free inputs (the k = 1, 2 SIMD kernels), and three (portable)
      for (const std::vector<int>& free : {std::vector<int>{4}, std::vector<int>{1, 7}, std::vector<int>{0, 3, 8}}) {
        const int k = static_cast<int>(free.size());
        fix_inputs(model, ws, 0, x.data(), free.data(), k);
        double xf[3], g[3];
        for (int j = 0; j < k; ++j) xf[j] = x[free[j]];
        const double mf = mean_free(model, ws, 0, xf, g);
        EXPECT_NEAR(mf, static_cast<double>(r.mean), tol_mean);
        for (int j = 0; j < k; ++j) EXPECT_NEAR(g[j], static_cast<double>(r.grad[free[j]]), 1e-12 * static_cast<double>(r.scale) + 1e-15);
      }
    }
  }
  set_kernel_isa(before);
}

INSTANTIATE_TEST_SUITE_P(BasisCounts, Kernels, ::testing::Values(1, 5, 8, 13, 16, 64, 203));

TEST(Kernels, WidestIsaOfTheCpuIsTheDefaultAndUnknownIsRefusedWithoutChange) {
  const std::vector<KernelIsa> isas = isas_of_this_cpu();
  ASSERT_FALSE(isas.empty());
  EXPECT_EQ(isas.front(), KernelIsa::kPortable);
  if (std::getenv("PEIC_GP_KERNELS") == nullptr) {
    EXPECT_EQ(kernel_isa(), isas.back());
  }
#if defined(__x86_64__)
  __builtin_cpu_init();
  EXPECT_EQ(set_kernel_isa(KernelIsa::kAvx512), static_cast<bool>(__builtin_cpu_supports("avx512f")));
  set_kernel_isa(isas.back());
#endif
  const KernelIsa now = kernel_isa();
  EXPECT_FALSE(set_kernel_isa(static_cast<KernelIsa>(17)));
  EXPECT_EQ(kernel_isa(), now);
  EXPECT_STREQ(kernel_isa_name(KernelIsa::kAvx512), "avx512");
}

TEST(Kernels, VarPanelsHoldTheLowerTriangleZeroPadded) {
  const GpModel model = model_with_basis(13, 3);
  const GpChannel& ch = model.channel(0);
  const int Mp = padded_basis(13), nb = Mp / kVarPanel;
  ASSERT_EQ(Mp, 16);
  ASSERT_EQ(ch.var_panels.size(), nb * (nb + 1) / 2 * kVarPanel * kVarPanel);
  double sum_panels = 0;
  for (Eigen::Index i = 0; i < ch.var_panels.size(); ++i) sum_panels += ch.var_panels[i];
  EXPECT_DOUBLE_EQ(sum_panels, ch.var_factor.triangularView<Eigen::Lower>().toDenseMatrix().sum());
  EXPECT_EQ(ch.var_panels[0], ch.var_factor(0, 0));
  EXPECT_EQ(ch.var_panels[1], ch.var_factor(1, 0));
  EXPECT_EQ(ch.var_panels[kVarPanel], 0.0);  // (0, 1): above the diagonal
}

}  // namespace
}  // namespace peic::gp
