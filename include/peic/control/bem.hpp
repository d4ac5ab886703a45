// The BEM estimate, eq. (20):
//   qhat_u^e = argmin_{q_u} || Gamma(q_u; v^ext) ||,
//   Gamma = Dbar_uu qdd_u + Dbar_ua v^ext + H_u^gp  at qd_u = qdd_u = 0,  eq. (4)
// solved with Ceres' TinySolver (Levenberg-Marquardt) through
// TinySolverAutoDiffFunction: fixed sizes (m = 1, 2 or 3: n >= m and n + m <= kMaxDof), no heap allocation,
// autodiff through the model's Jet overloads; the GP mean mu_u with its analytic
// gradient in q_u (ResidualModel::mean_free: only q_u varies in one solve, the rest
// of the kernel distances is computed once per solve).
//
// Budget: at most `max_iterations` LM iterations and `time_budget_s` of the
// calling thread's CPU time (CLOCK_THREAD_CPUTIME_ID), so that only a
// genuinely slow solve trips it: wall time would count preemption on a loaded
// machine and make runs non-repeatable. TinySolver has no clock, so the
// residual functor checks the deadline once per cost evaluation (one per LM
// iteration plus the final one) and, once it has passed, returns a huge
// residual: every further step is rejected at the cost of one cheap call, and
// Solve returns. Cost of the check: the thread CPU clock is a system call
// (~0.2-0.5 us; laws_test Bem.CpuClockOverhead) against ~1 us per cost
// evaluation, so it is read only once the monotonic clock (vDSO, ~20 ns) says the
// budget may be spent: a thread's CPU time never runs ahead of wall time. A solve that
// times out, hits the iteration cap, is not finite or leaves |q_u| <= limit
// is a failure: the last estimate is kept and counted.
#pragma once

#include <ceres/tiny_solver.h>
#include <ceres/tiny_solver_autodiff_function.h>

#include <time.h>

#include <cmath>

#include "peic/control/robot_model.hpp"
#include "peic/rt/periodic_clock.hpp"

namespace peic::control {

static_assert(kMaxDof / 2 <= 3, "solve_bem has a fixed-size solver for each m <= kMaxDof / 2 (n >= m)");

struct BemOptions {
  int max_iterations = 20;
  double time_budget_s = 5e-4;   ///< thread CPU time per solve [s]; 0: no time limit
  double limit = 1.0;            ///< |q_u^e| above this [rad] counts as a failure
  double gradient_tolerance = 1e-14;
  double parameter_tolerance = 1e-12;
};

struct BemStatus {
  bool ok = false;
  bool timed_out = false;
  int iterations = 0;
  double residual_norm = 0.0;  ///< ||Gamma|| at the returned estimate
};

namespace detail {

/// CPU time of the calling thread [s] (CLOCK_THREAD_CPUTIME_ID; 0 if unavailable).
inline double thread_cpu_seconds() noexcept {
  timespec ts;
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// CLOCK_MONOTONIC [s] (vDSO, no system call).
inline double monotonic_seconds() noexcept { return 1e-9 * static_cast<double>(rt::monotonic_ns()); }

template <int M>
struct BemCost {
  const RobotModel* model = nullptr;
  const VecNd* q = nullptr;   // current q (q_a used; q_u replaced by the unknown)
  const VecNd* qd = nullptr;  // current qd (qd_u replaced by 0)
  const VecNd* v = nullptr;   // v^ext (n entries)
  ResidualWorkspace* ws = nullptr;  // the residual model's workspace (with a residual model)
  double deadline = 0.0;  // thread CPU time [s]
  double wall_start = 0.0, budget = 0.0;  // monotonic time [s] read before the CPU clock at the start
  bool use_deadline = false;
  mutable bool timed_out = false;

  void start_budget(double budget_s) noexcept {
    use_deadline = budget_s > 0.0;
    if (!use_deadline) return;
    budget = budget_s;
    wall_start = monotonic_seconds();
    deadline = thread_cpu_seconds() + budget_s;
  }
  bool past_deadline() const noexcept {
    return timed_out || (monotonic_seconds() - wall_start > budget && thread_cpu_seconds() > deadline);
  }

  template <class T>
  bool operator()(const T* qu, T* res) const {
    if (use_deadline && past_deadline()) {
      timed_out = true;
      for (int i = 0; i < M; ++i) res[i] = T(1e30);
      return true;
    }
    const int n = model->n(), N = n + M;
    if (n < 1 || N > kMaxDof) return false;  // (never: checked at setup) keeps the indexing provably in range
    VecN<T> qq(N), qqd(N);
    for (int i = 0; i < n; ++i) {
      qq[i] = T((*q)[i]);
      qqd[i] = T((*qd)[i]);
    }
    for (int i = 0; i < M; ++i) {
      qq[n + i] = qu[i];
      qqd[n + i] = T(0.0);
    }
    MatN<T> D(N, N);
    VecN<T> H(N);
    model->model().mass(qq, D);
    model->model().bias(qq, qqd, H);
    double quv[M], grad[M];
    for (int i = 0; i < M; ++i) quv[i] = value_of(qu[i]);
    for (int i = 0; i < M; ++i) {
      T r = H[n + i];
      for (int j = 0; j < n; ++j) r += D(n + i, j) * T((*v)[j]);  // Dbar_ua v^ext
      if (model->has_residual()) {  // mu_u(q, qd, qdd), only q_u free (fix_inputs in solve_bem_fixed)
        const double mu = model->residual()->mean_free(*ws, n + i, quv, grad);
        r += with_gradient(mu, grad, qu, M);
      }
      res[i] = r;
    }
    return true;
  }

  /// The GP input x = (q, qd, qdd) = ((q_a, q_u), (qd_a, 0), (v^ext, 0)) with q_u free.
  void fix_residual_inputs() const noexcept {
    if (!model->has_residual()) return;
    const int n = model->n(), N = n + M;
    double x[3 * kMaxDof];
    int free[M];
    for (int i = 0; i < N; ++i) {
      x[i] = (*q)[i];
      x[N + i] = i < n ? (*qd)[i] : 0.0;
      x[2 * N + i] = i < n ? (*v)[i] : 0.0;
    }
    for (int i = 0; i < M; ++i) free[i] = n + i;
    model->residual()->fix_inputs(*ws, x, free, M, n, N);
  }
};

template <int M>
BemStatus solve_bem_fixed(const RobotModel& model, ResidualWorkspace* ws, const BemOptions& opt, const VecNd& q,
                          const VecNd& qd, const VecNd& v, VecNd& qe) noexcept {
  using Cost = BemCost<M>;
  using AutoDiff = ceres::TinySolverAutoDiffFunction<Cost, M, M>;
  Cost cost;
  cost.model = &model;
  cost.q = &q;
  cost.qd = &qd;
  cost.v = &v;
  cost.ws = ws;
  cost.start_budget(opt.time_budget_s);
  cost.fix_residual_inputs();
  AutoDiff f(cost);
  ceres::TinySolver<AutoDiff> solver;
  solver.options.max_num_iterations = opt.max_iterations;
  solver.options.gradient_tolerance = opt.gradient_tolerance;
  solver.options.parameter_tolerance = opt.parameter_tolerance;
  solver.options.function_tolerance = 0.0;   // TinySolver's test is absolute: stop on the tests above
  solver.options.cost_threshold = 1e-28;
  Eigen::Matrix<double, M, 1> x;
  for (int i = 0; i < M; ++i) x[i] = qe[i];  // warm start
  const auto& summary = solver.Solve(f, &x);

  BemStatus st;
  st.iterations = summary.iterations;
  st.timed_out = cost.timed_out;
  bool ok = !st.timed_out && summary.status != decltype(solver)::HIT_MAX_ITERATIONS && x.allFinite() &&
            x.cwiseAbs().maxCoeff() <= opt.limit;
  if (ok) {
    st.residual_norm = std::sqrt(2.0 * summary.final_cost);  // TinySolver's cost |Gamma|^2 / 2 at x
    ok = std::isfinite(st.residual_norm);
  }
  st.ok = ok;
  if (ok)
    for (int i = 0; i < M; ++i) qe[i] = x[i];
  return st;
}

}  // namespace detail

/// Solve eq. (20) for the model's m = 1, 2 or 3 unactuated coordinates. `qe`
/// holds the warm start on entry and the estimate on success (unchanged on
/// failure). `ws`: the residual model's workspace (model.residual()->make_workspace());
/// with a residual model and no workspace the solve fails. Allocation-free, never throws.
inline BemStatus solve_bem(const RobotModel& model, ResidualWorkspace* ws, const BemOptions& opt, const VecNd& q,
                           const VecNd& qd, const VecNd& v_ext, VecNd& qe) noexcept {
  if (model.has_residual() && !ws) return BemStatus{};
  switch (model.m()) {
    case 1: return detail::solve_bem_fixed<1>(model, ws, opt, q, qd, v_ext, qe);
    case 2: return detail::solve_bem_fixed<2>(model, ws, opt, q, qd, v_ext, qe);
    case 3: return detail::solve_bem_fixed<3>(model, ws, opt, q, qd, v_ext, qe);
    default: return BemStatus{};  // rejected at controller setup
  }
}

}  // namespace peic::control
