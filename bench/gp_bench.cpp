// GP query and training benchmarks (one thread).
//   BM_GpMean/<M>, BM_GpMeanVar/<M>: one query, one channel, input dimension 9, A/B in one run
//     against the in-run reference (native/gp_reference.hpp: straightforward Eigen compiled
//     with -march=native): each iteration times peic's query and the reference's on the same
//     point, in alternating order, each call on its own with std::chrono::steady_clock (the
//     ~20 ns clock overhead is in both); the queries cycle through 1024 random points.
//     Counters: p50_us, p99_us, max_us, mean_us (peic's calls), ref_p50_us, ref_p99_us (the
//     reference), ratio_p50 = p50 / ref_p50 and ratio_mean (means), max_abs_diff (peic vs
//     reference, mean and variance); the label names the kernels (gp::kernel_isa()) and the
//     reference's ISA. Google Benchmark's own Time column is one iteration: both calls, four
//     clock reads and the bookkeeping, not peic's query.
//   BM_GpMeanBatch/<M>, BM_GpMeanVarBatch/<M>: throughput: the same 2000 queries in a loop,
//     timed as a whole (one clock read per batch, as limbo's benchmarks time a query), peic's
//     batch and the reference's alternating. Counters: us_per_query (median over the batches of
//     batch time / 2000), ref_us_per_query, ratio = us_per_query / ref_us_per_query.
//   BM_GpVfeTrain: sparse VFE training (hyperparameters optimized, M = 256 inducing inputs
//     chosen from the data) on N = 20000 points of dimension 9; one iteration, wall time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "native/gp_reference.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

namespace {

using namespace peic::gp;
constexpr int kDim = 9;
constexpr int kCalls = 200000;
constexpr int kBatch = 2000;  // queries per batch (BM_Gp*Batch)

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

struct Percentiles {
  double p50, p99, max, mean;
};

Percentiles percentiles(std::vector<double>& t) {
  std::sort(t.begin(), t.end());
  const auto at = [&](double q) { return t[static_cast<std::size_t>(q * (t.size() - 1))]; };
  double sum = 0;
  for (double v : t) sum += v;
  return {at(0.50), at(0.99), t.back(), sum / static_cast<double>(t.size())};
}

/// The reference's view of channel 0 of model.
peic::bench::native::GpChannelView reference_view(const GpModel& model) {
  const GpChannel& ch = model.channel(0);
  peic::bench::native::GpChannelView view;
  view.M = ch.num_basis();
  view.nx = kDim;
  view.basis = ch.basis.data();
  view.sqrt_w = ch.sqrt_w.data();
  view.x_offset = model.x_offset().data();
  view.alpha = ch.alpha.data();
  view.var_factor = ch.var_factor.data();
  view.prior_mean = ch.prior_mean;
  view.signal_var = ch.hyper.signal_var;
  return view;
}

/// One channel's query (mean, or mean and variance) by peic and by the in-run reference, on
/// the same model and points: the two sides of the A/B.
template <bool kVar>
struct QueryAB {
  explicit QueryAB(int M)
      : model(model_with_basis(M)), ws(model), view(reference_view(model)), ref_e(M), ref_t(M), mean(1), var(1) {}
  void ours(const Eigen::Ref<const Eigen::VectorXd>& x) {
    if constexpr (kVar)
      predict(model, ws, x, mean, var);
    else
      predict_mean(model, ws, x, mean);
    benchmark::DoNotOptimize(mean.data());
    benchmark::DoNotOptimize(var.data());
  }
  void reference(const double* x) {
    if constexpr (kVar)
      ref_mean = peic::bench::native::mean_var(view, x, ref_e.data(), ref_t.data(), ref_var);
    else
      ref_mean = peic::bench::native::mean(view, x, ref_e.data());
    benchmark::DoNotOptimize(ref_mean);
    benchmark::DoNotOptimize(ref_var);
  }
  const GpModel model;
  GpWorkspace ws;
  const peic::bench::native::GpChannelView view;
  std::vector<double> ref_e, ref_t;
  Eigen::VectorXd mean, var;
  double ref_mean = 0.0, ref_var = 0.0;
};

template <bool kVar>
void run(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  QueryAB<kVar> ab(static_cast<int>(state.range(0)));
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Random(kDim, 1024);
  std::vector<double> t, tr;
  t.reserve(kCalls);
  tr.reserve(kCalls);
  double diff = 0.0;
  int k = 0;
  const auto ours = [&] {
    const auto t0 = Clock::now();
    ab.ours(Q.col(k));
    t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  };
  const auto reference = [&] {
    const auto t0 = Clock::now();
    ab.reference(Q.col(k).data());
    tr.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  };
  for (auto _ : state) {
    if (k & 1) {
      ours();
      reference();
    } else {
      reference();
      ours();
    }
    diff = std::max(diff, std::abs(ab.mean[0] - ab.ref_mean));
    if constexpr (kVar) diff = std::max(diff, std::abs(ab.var[0] - ab.ref_var));
    k = (k + 1) & 1023;
  }
  const Percentiles p = percentiles(t), r = percentiles(tr);
  state.counters["p50_us"] = p.p50;
  state.counters["p99_us"] = p.p99;
  state.counters["max_us"] = p.max;
  state.counters["mean_us"] = p.mean;
  state.counters["ref_p50_us"] = r.p50;
  state.counters["ref_p99_us"] = r.p99;
  state.counters["ratio_p50"] = p.p50 / r.p50;
  state.counters["ratio_mean"] = p.mean / r.mean;
  state.counters["max_abs_diff"] = diff;
  state.SetLabel(std::string("peic ") + kernel_isa_name(kernel_isa()) + " vs Eigen -march=native (" +
                 peic::bench::native::isa() + ")");
}

template <bool kVar>
void run_batch(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  QueryAB<kVar> ab(static_cast<int>(state.range(0)));
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Random(kDim, kBatch);
  std::vector<double> t, tr;
  const auto ours = [&] {
    const auto t0 = Clock::now();
    for (int k = 0; k < kBatch; ++k) ab.ours(Q.col(k));
    t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / kBatch);
  };
  const auto reference = [&] {
    const auto t0 = Clock::now();
    for (int k = 0; k < kBatch; ++k) ab.reference(Q.col(k).data());
    tr.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / kBatch);
  };
  int i = 0;
  for (auto _ : state) {
    if (i++ & 1) {
      ours();
      reference();
    } else {
      reference();
      ours();
    }
  }
  const Percentiles p = percentiles(t), r = percentiles(tr);
  state.counters["us_per_query"] = p.p50;
  state.counters["ref_us_per_query"] = r.p50;
  state.counters["ratio"] = p.p50 / r.p50;
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kBatch * 2);
  state.SetLabel(std::string("batch of ") + std::to_string(kBatch) + ", peic " + kernel_isa_name(kernel_isa()) +
                 " vs Eigen -march=native (" + peic::bench::native::isa() + ")");
}

void BM_GpMean(benchmark::State& state) { run<false>(state); }
void BM_GpMeanVar(benchmark::State& state) { run<true>(state); }
BENCHMARK(BM_GpMean)->Arg(64)->Arg(256)->Arg(1024)->Iterations(kCalls)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GpMeanVar)->Arg(64)->Arg(256)->Arg(1024)->Iterations(kCalls)->Unit(benchmark::kMicrosecond);
void BM_GpMeanBatch(benchmark::State& state) { run_batch<false>(state); }
void BM_GpMeanVarBatch(benchmark::State& state) { run_batch<true>(state); }
BENCHMARK(BM_GpMeanBatch)->Arg(64)->Arg(256)->Arg(1024)->Iterations(100)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GpMeanVarBatch)->Arg(64)->Arg(256)->Arg(1024)->Iterations(100)->Unit(benchmark::kMicrosecond);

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
