// Control benchmarks (one thread), fixtures in control_fixture.hpp.
//   BM_ControlStep/<case>: one BalanceController::step() as the loop calls it (GP means and
//     variances of every channel, gp_passes = 2, BEM warm-started from the last step, law,
//     saturation) on the sensor readings of the controller's own balanced closed-loop run; the
//     replay restarts (controller reset, BEM back to 0) when it wraps. Cases furuta_eic_gp,
//     leg_peic_gp, leg_peic_model (GP models trained as peic_learn trains them). The GP cases
//     again as BM_ControlStep/<case>/avx2 and /portable, right after, on the same fixture: the
//     same step on the other GP kernels (gp::set_kernel_isa), an A/B in one run.
//   BM_BemSolve/<robot>: the Ceres TinySolver BEM solve alone, eq. (20), with the inputs
//     (q, qd, v^ext) and the warm start (the previous step's estimate) each replayed step
//     had in the loop; the config's iteration and wall-time budget.
//       furuta    : S^gp of furuta_eic_gp (GP mean + analytic q_u gradient, M = 200)
//       leg       : S^gp of leg_peic_gp   (GP mean + analytic q_u gradient, M = 150)
//       leg_model : the physical model of leg_peic_model
// Each call is timed on its own (steady_clock, ~20 ns included); counters: p50_us, p99_us,
// p999_us, max_us over the 200000 calls, allocs_per_call (heap allocations in the timed
// loop / calls, test/support/alloc_counter.hpp), bem_iters (mean LM iterations), bem_fail (fraction of
// failed solves), bem_timeouts (count).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <exception>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "control_fixture.hpp"
#include "peic/gp/predict.hpp"

namespace {

using peic::bench::ControlFixture;
constexpr int kCalls = 200000;

void report(benchmark::State& state, std::vector<double>& t, std::uint64_t allocs) {
  std::sort(t.begin(), t.end());
  const auto at = [&](double q) { return t[static_cast<std::size_t>(q * (t.size() - 1))]; };
  state.counters["p50_us"] = at(0.50);
  state.counters["p99_us"] = at(0.99);
  state.counters["p999_us"] = at(0.999);
  state.counters["max_us"] = t.back();
  state.counters["allocs_per_call"] = static_cast<double>(allocs) / static_cast<double>(t.size());
}

/// The case's fixture, or nullptr with the benchmark marked as failed (its message says why).
ControlFixture* fixture(benchmark::State& state, const std::string& name) {
  try {
    return &peic::bench::control_fixture(name);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return nullptr;
  }
}

/// Runs the GP queries on `isa` while it lives (an A/B of the kernels on one fixture).
class KernelIsaScope {
 public:
  explicit KernelIsaScope(peic::gp::KernelIsa isa) : before_(peic::gp::kernel_isa()), ok_(peic::gp::set_kernel_isa(isa)) {}
  ~KernelIsaScope() { peic::gp::set_kernel_isa(before_); }
  bool ok() const { return ok_; }

 private:
  peic::gp::KernelIsa before_;
  bool ok_;
};

void control_step(benchmark::State& state, const std::string& name, peic::gp::KernelIsa isa) {
  ControlFixture* fp = fixture(state, name);
  if (!fp) return;
  ControlFixture& f = *fp;
  const KernelIsaScope scope(isa);
  if (!scope.ok()) return state.SkipWithError("this CPU lacks the kernels' ISA");
  peic::control::BalanceController& c = *f.stack.controller;
  c.reset();
  const int K = static_cast<int>(f.readings.size());
  std::vector<double> t;
  t.reserve(kCalls);
  peic::control::Command cmd;
  long iters = 0, fails = 0, timeouts = 0;
  int k = 0;
  const std::uint64_t a0 = peic::alloc_counter::process_count();
  for (auto _ : state) {
    if (k == K) {
      k = 0;
      c.reset();
    }
    const peic::control::SensorReading& r = f.readings[k];
    const auto t0 = std::chrono::steady_clock::now();
    c.step(r, r.t, cmd);
    benchmark::DoNotOptimize(cmd.u.data());
    const auto t1 = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    iters += c.data().bem.iterations;
    fails += !c.data().bem.ok;
    timeouts += c.data().bem.timed_out;
    ++k;
  }
  const std::uint64_t allocs = peic::alloc_counter::process_count() - a0;
  report(state, t, allocs);
  state.counters["bem_iters"] = static_cast<double>(iters) / static_cast<double>(t.size());
  state.counters["bem_fail"] = static_cast<double>(fails) / static_cast<double>(t.size());
  state.counters["bem_timeouts"] = static_cast<double>(timeouts);
  state.SetLabel("own balanced run, GP M = " + (f.stack.gp ? std::to_string(f.stack.gp->max_basis()) : std::string("-")));
}

void bem_solve(benchmark::State& state, const std::string& name) {
  ControlFixture* fp = fixture(state, name);
  if (!fp) return;
  ControlFixture& f = *fp;
  const peic::control::RobotModel& model = f.stack.controller->robot_model();
  const peic::control::BemOptions opt = f.stack.controller->config().bem;
  const std::unique_ptr<peic::control::ResidualWorkspace> ws =
      model.has_residual() ? model.residual()->make_workspace() : nullptr;
  const int K = static_cast<int>(f.bem_q.size());
  std::vector<double> t;
  t.reserve(kCalls);
  long iters = 0, fails = 0, timeouts = 0;
  peic::VecNd qe;
  int k = 0;
  const std::uint64_t a0 = peic::alloc_counter::process_count();
  for (auto _ : state) {
    qe = f.bem_qe0[k];  // warm start: the previous step's estimate
    const auto t0 = std::chrono::steady_clock::now();
    const peic::control::BemStatus st = peic::control::solve_bem(model, ws.get(), opt, f.bem_q[k], f.bem_qd[k], f.bem_v[k], qe);
    benchmark::DoNotOptimize(qe.data());
    const auto t1 = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    iters += st.iterations;
    fails += !st.ok;
    timeouts += st.timed_out;
    k = (k + 1 == K) ? 0 : k + 1;
  }
  const std::uint64_t allocs = peic::alloc_counter::process_count() - a0;
  report(state, t, allocs);
  state.counters["bem_iters"] = static_cast<double>(iters) / static_cast<double>(t.size());
  state.counters["bem_fail"] = static_cast<double>(fails) / static_cast<double>(t.size());
  state.counters["bem_timeouts"] = static_cast<double>(timeouts);
}

const bool kRegistered = [] {
  const std::pair<const char*, const char*> bem[] = {
      {"furuta", "furuta_eic_gp"}, {"leg", "leg_peic_gp"}, {"leg_model", "leg_peic_model"}};
  for (const auto& [robot, fixture] : bem)
    benchmark::RegisterBenchmark((std::string("BM_BemSolve/") + robot).c_str(), bem_solve, std::string(fixture))
        ->Iterations(kCalls)
        ->Unit(benchmark::kMicrosecond);
  // BM_ControlStep/<case>: the GP kernels the CPU gets by default; /<case>/<isa>: the others,
  // right after, on the same fixture (A/B in one run)
  const peic::gp::KernelIsa best = peic::gp::kernel_isa();
  for (const std::string& name : peic::bench::control_cases()) {
    benchmark::RegisterBenchmark(("BM_ControlStep/" + name).c_str(), control_step, name, best)
        ->Iterations(kCalls)
        ->Unit(benchmark::kMicrosecond);
    if (name.find("_gp") == std::string::npos) continue;
    for (peic::gp::KernelIsa isa : {peic::gp::KernelIsa::kAvx2, peic::gp::KernelIsa::kPortable})
      if (isa != best)
        benchmark::RegisterBenchmark(("BM_ControlStep/" + name + "/" + peic::gp::kernel_isa_name(isa)).c_str(),
                                     control_step, name, isa)
            ->Iterations(kCalls)
            ->Unit(benchmark::kMicrosecond);
  }
  return true;
}();

}  // namespace
