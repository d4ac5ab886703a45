// GP query and training benchmarks (one thread).
//   BM_GpMean/<M>, BM_GpMeanVar/<M>: one query, one channel, input dimension 9. Each call is
//     timed on its own with std::chrono::steady_clock inside the loop (the ~20 ns clock
//     overhead is included); counters p50_us, p99_us, max_us are per-call percentiles over
//     the 200000 calls; the queries cycle through 1024 random points.
//   BM_GpVfeTrain: sparse VFE training (hyperparameters optimized, M = 256 inducing inputs
//     chosen from the data) on N = 20000 points of dimension 9; one iteration, wall time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

namespace {

using namespace peic::gp;
constexpr int kDim = 9;
constexpr int kCalls = 200000;

void data(int N, unsigned seed, Eigen::MatrixXd& X, Eigen::MatrixXd& Y) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 0.05);
  X.resize(N, kDim);
  Y.resize(N, 1);
  for (int r = 0; r < N; ++r) {
    double s = 0;
    for (int i = 0; i < kDim; ++i) {
      X(r, i) = u(rng);
      s += std::sin(2.0 * X(r, i) + 0.3 * i) / (1.0 + 0.2 * i);
    }
    Y(r, 0) = s + X(r, 0) * X(r, 1) + n(rng);
  }
}

GpModel model_with_basis(int M) {
  Eigen::MatrixXd X, Y;
  data(M, 7, X, Y);
  FitOptions o;
  o.optimize = false;
  ChannelHyper h;
  h.lengthscales = Eigen::VectorXd::Constant(kDim, 0.8);
  h.signal_var = 1.0;
  h.noise_var = 1e-2;
  o.initial_hyper = {h};
  return fit(X, Y, o);
}

void report(benchmark::State& state, std::vector<double>& t) {
  std::sort(t.begin(), t.end());
  const auto at = [&](double q) { return t[static_cast<std::size_t>(q * (t.size() - 1))]; };
  state.counters["p50_us"] = at(0.50);
  state.counters["p99_us"] = at(0.99);
  state.counters["max_us"] = t.back();
}

template <bool kVar>
void run(benchmark::State& state) {
  const int M = static_cast<int>(state.range(0));
  const GpModel model = model_with_basis(M);
  GpWorkspace ws(model);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Random(kDim, 1024);
  Eigen::VectorXd mean(1), var(1);
  std::vector<double> t;
  t.reserve(kCalls);
  int k = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if constexpr (kVar)
      predict(model, ws, Q.col(k), mean, var);
    else
      predict_mean(model, ws, Q.col(k), mean);
    benchmark::DoNotOptimize(mean.data());
    benchmark::DoNotOptimize(var.data());
    const auto t1 = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    k = (k + 1) & 1023;
  }
  report(state, t);
}

void BM_GpMean(benchmark::State& state) { run<false>(state); }
void BM_GpMeanVar(benchmark::State& state) { run<true>(state); }
BENCHMARK(BM_GpMean)->Arg(64)->Arg(256)->Arg(1024)->Iterations(kCalls)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GpMeanVar)->Arg(64)->Arg(256)->Arg(1024)->Iterations(kCalls)->Unit(benchmark::kMicrosecond);

void BM_GpVfeTrain(benchmark::State& state) {
  Eigen::MatrixXd X, Y;
  data(20000, 11, X, Y);
  FitOptions o;
  o.sparse = SparseMethod::kVfe;
  o.num_basis = 256;
  o.restarts = 3;
  double bound = 0, wall = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const GpModel m = fit(X, Y, o);
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    bound = m.channel(0).log_marginal_likelihood;
  }
  state.counters["wall_s"] = wall;
  state.counters["vfe_bound"] = bound;
}
BENCHMARK(BM_GpVfeTrain)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

// main(): bench/main.cpp
