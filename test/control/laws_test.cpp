// Unit tests of the control laws: trajectories, gains, the BEM solve of
// eq. (20), EIC eqs. (3)-(6), PEIC eqs. (23)-(25), the exact-model error
// dynamics of eq. (26) and the no-allocation guarantee of step().
//
// step() lives in the library (src/control/controller.cpp): its allocations are
// counted by the interposed malloc family (test/support/alloc_counter.hpp: every
// allocation of this thread, Eigen's, libstdc++'s, Ceres'), and Eigen's malloc
// guard checks what this file inlines. The guard reports through eigen_assert,
// compiled out in Release; as in test/dynamics/no_allocation_test.cpp it is
// routed to a flag here, so that check is on in every build type.
#include "eigen_malloc_guard.hpp"  // first: before any Eigen header
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <time.h>

#include "alloc_counter.hpp"
#include "peic/control/controller.hpp"
#include "test_models.hpp"

namespace peic::control {
namespace {

using test::FurutaN1;
using test::LegNominal;

ControllerConfig furuta_config() {
  ControllerConfig c;
  c.reference = Trajectory({SumOfSines{0.0, {{0.5, 1.0, 0.0}, {0.3, 1.5, 0.0}}}});
  c.gains.kp1 = {{10, 50, 10, 60}};
  c.gains.kd1 = {{3, 10, 3, 13}};
  c.gains.kp2 = {{1000, 500, 1000, 1500}};
  c.gains.kd2 = {{100, 200, 100, 300}};
  c.u_max = VecNd::Constant(1, 10.0);
  c.rate_hz = 400;
  c.balance_coords = {0};
  c.bem.time_budget_s = 0;  // no CPU-time cut-off: a slow (sanitized) or busy host must not change a step
  return c;
}

ControllerConfig leg_config() {
  ControllerConfig c;
  c.reference = Trajectory({SumOfSines{0.0, {{0.5, 1.0, 0.0}}}, SumOfSines{0.0, {{0.4, 3.0, 0.0}}}});
  c.gains.kp1 = {{15, 20, 15, 40}, {15, 20, 15, 40}};
  c.gains.kd1 = {{3, 10, 3, 13}, {3, 10, 3, 13}};
  c.gains.kp2 = {{100, 20, 100, 120}};
  c.gains.kd2 = {{20, 10, 20, 30}};
  c.u_max = VecNd::Constant(2, 50.0);
  c.rate_hz = 200;
  c.balance_coords = {1};
  c.bem.time_budget_s = 0;  // no CPU-time cut-off (as furuta_config)
  return c;
}

SensorReading reading(const VecNd& q, const VecNd& qd, double t) {
  SensorReading s;
  s.t = t;
  s.q = q;
  s.qd = qd;
  return s;
}

// Ramp-in (configs reference_ramp_s): starts at rest, derivatives consistent, exact after T_r.
// n = m = 3, the most unactuated coordinates kMaxDof allows with n >= m: three S^n1
// side by side. One pair's reference per actuated coordinate (phases differ).
SumOfSines triple_reference(int i) { return SumOfSines{0.0, {{0.5 + 0.1 * i, 1.0 + 0.3 * i, 0.4 * i}}}; }

ControllerConfig triple_config() {
  ControllerConfig c = furuta_config();
  c.reference = Trajectory({triple_reference(0), triple_reference(1), triple_reference(2)});
  for (auto* g : {&c.gains.kp1, &c.gains.kd1, &c.gains.kp2, &c.gains.kd2}) *g = {(*g)[0], (*g)[0], (*g)[0]};
  c.u_max = VecNd::Constant(3, 10.0);
  c.balance_coords = {0, 1, 2};
  return c;
}

std::unique_ptr<BalanceController> make_law(int law, const RobotModel& rm, const ControllerConfig& cfg) {
  if (law == 0) return std::make_unique<EicController>(rm, cfg);
  return std::make_unique<PeicController>(rm, cfg);
}

// A residual whose unactuated mean depends on the actuated accelerations, as the
// learned H_u^e does on the data manifold: mu_u = sum_j c_j qdd_aj + a sin(q_u)
// + b sin(qdd_a0) (b: a nonlinear term so Newton needs several iterations);
// mu_a = 0.3 qdd_a.
struct SlopedResidual : ResidualModelImpl<SlopedResidual> {
  int N, n;
  std::vector<double> c;
  double a, b;
  SlopedResidual(int dof, int num_act, std::vector<double> slopes, double amp, double nl)
      : N(dof), n(num_act), c(std::move(slopes)), a(amp), b(nl) {}
  int dof() const override { return N; }
  template <class T> T mean_channel_t(ResidualWorkspace&, int ch, const T* x) const {
    using std::sin;
    const T* qdd = x + 2 * N;
    if (ch < n) return 0.3 * qdd[ch];
    T r = a * sin(x[ch]) + b * sin(qdd[0]);
    for (int j = 0; j < n; ++j) r += c[j] * qdd[j];
    return r;
  }
  void predict(ResidualWorkspace& ws, const double* x, VecNd& mean, VecNd& var) const noexcept override {
    mean.resize(N);
    var.setConstant(N, 0.01);
    for (int ch = 0; ch < N; ++ch) mean[ch] = mean_channel_t(ws, ch, x);
  }
};

TEST(Trajectory, RampInStartsAtRestAndEndsOnTheReference) {
  const Trajectory plain = leg_config().reference;
  Trajectory tr = plain;
  tr.set_ramp(1.0);
  VecNd q, qd, qdd, qp, qdp, qddp, qm, qdm, qddm, q0, qd0, qdd0;
  tr.eval(0.0, q, qd, qdd);
  EXPECT_EQ(q.norm() + qd.norm() + qdd.norm(), 0.0);
  const double h = 1e-5;
  for (double t : {0.1, 0.5, 0.93}) {
    tr.eval(t, q, qd, qdd);
    tr.eval(t + h, qp, qdp, qddp);
    tr.eval(t - h, qm, qdm, qddm);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(qd[i], (qp[i] - qm[i]) / (2 * h), 1e-8);
      EXPECT_NEAR(qdd[i], (qdp[i] - qdm[i]) / (2 * h), 1e-7);
    }
  }
  for (double t : {1.0, 2.5}) {
    tr.eval(t, q, qd, qdd);
    plain.eval(t, q0, qd0, qdd0);
    EXPECT_EQ((q - q0).norm() + (qd - qd0).norm() + (qdd - qdd0).norm(), 0.0);
  }
}

TEST(Trajectory, DerivativesMatchFiniteDifferences) {
  const Trajectory tr = furuta_config().reference;
  VecNd q, qd, qdd, qp, qdp, qddp, qm, qdm, qddm;
  const double h = 1e-5;
  for (double t : {0.0, 0.7, 3.1, 12.4}) {
    tr.eval(t, q, qd, qdd);
    tr.eval(t + h, qp, qdp, qddp);
    tr.eval(t - h, qm, qdm, qddm);
    EXPECT_NEAR(q[0], 0.5 * std::sin(t) + 0.3 * std::sin(1.5 * t), 1e-15);
    EXPECT_NEAR(qd[0], (qp[0] - qm[0]) / (2 * h), 1e-8);
    EXPECT_NEAR(qdd[0], (qdp[0] - qdm[0]) / (2 * h), 1e-8);
  }
}

// The third and fourth derivatives (kImplicit) against differences of eval(), in and after the ramp.
TEST(Trajectory, HigherDerivativesMatchFiniteDifferences) {
  Trajectory tr = leg_config().reference;
  tr.set_ramp(1.0);
  VecNd q, qd, qdd, q3, q4, q3p, q4p, q3m, q4m, qp, qdp, qddp, qm, qdm, qddm;
  const double h = 1e-4;
  for (double t : {0.2, 0.5, 0.81, 1.7}) {
    tr.eval_higher(t, q3, q4);
    tr.eval(t + h, qp, qdp, qddp);
    tr.eval(t - h, qm, qdm, qddm);
    tr.eval_higher(t + h, q3p, q4p);
    tr.eval_higher(t - h, q3m, q4m);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(q3[i], (qddp[i] - qddm[i]) / (2 * h), 1e-5 * (1 + std::abs(q3[i]))) << t;
      EXPECT_NEAR(q4[i], (q3p[i] - q3m[i]) / (2 * h), 1e-5 * (1 + std::abs(q4[i]))) << t;
    }
  }
}

TEST(Gains, AffineInVarianceAndClamped) {
  const ScheduledGain k{1000, 500, 1000, 1200};
  EXPECT_DOUBLE_EQ(k(0.0), 1000);
  EXPECT_DOUBLE_EQ(k(0.2), 1100);
  EXPECT_DOUBLE_EQ(k(5.0), 1200);   // upper bound
  EXPECT_DOUBLE_EQ(k(-1.0), 1000);  // lower bound
}

// S^n1: Gamma = -0.02 c2 v - s2 = 0  =>  theta2^e = atan(-0.02 v), eq. (20).
TEST(Bem, ClosedFormEquilibriumOfFurutaN1) {
  FurutaN1 model;
  RobotModel rm(model);
  BemOptions opt;
  opt.time_budget_s = 0;  // deterministic
  VecNd q(2), qd(2), v(1), qe(1);
  q << 0.3, 0.1;
  qd << 0.5, -0.2;
  qe << 0.0;
  for (double vv : {0.0, 3.0, -10.0, 40.0, -25.0}) {
    v << vv;
    const BemStatus st = solve_bem(rm, nullptr, opt, q, qd, v, qe);  // warm-started from the previous one
    ASSERT_TRUE(st.ok) << vv;
    EXPECT_NEAR(qe[0], std::atan(-0.02 * vv), 1e-10) << vv;
    EXPECT_LT(st.residual_norm, 1e-10);
  }
}

// derivative: implicit -- qdot_u^e = -Gamma_u^-1 Gamma_p p' (controller.hpp) is the time derivative of
// the BEM along a motion on which qdd_a = v^ext holds: here the exact solution of the external error
// dynamics e'' = -kp1 e - kd1 e' (constant gains: no residual), in and after the reference ramp.
// A state on the external loop's exact error dynamics e'' + kd e' + kp e = 0, so that
// qdd_a = v^ext: q_a = q_a^d + e(t); q_u, qd_u as given (Gamma ignores qd_u). Then the
// controller's BEM estimate at t - h and t + h (fresh steps), for a central difference.
struct ExternalLoopPath {
  const ControllerConfig& cfg;
  double kp, kd;
  std::vector<double> e0, ed0, qu, qdu;
  void state(double t, VecNd& q, VecNd& qd) const {
    const int n = static_cast<int>(e0.size()), m = static_cast<int>(qu.size());
    const double sig = 0.5 * kd, w = std::sqrt(kp - sig * sig);
    VecNd r, rd, rdd;
    cfg.reference.eval(t, r, rd, rdd);
    q.resize(n + m);
    qd.resize(n + m);
    for (int i = 0; i < n; ++i) {
      const double A = e0[i], B = (ed0[i] + sig * e0[i]) / w, ex = std::exp(-sig * t);
      const double cs = std::cos(w * t), sn = std::sin(w * t);
      q[i] = r[i] + ex * (A * cs + B * sn);
      qd[i] = rd[i] + ex * ((B * w - sig * A) * cs - (A * w + sig * B) * sn);
    }
    for (int i = 0; i < m; ++i) {
      q[n + i] = qu[i];
      qd[n + i] = qdu[i];
    }
  }
  /// Steps c (reset first) at t; the BEM estimates at t -+ h into before / after. False if a solve failed.
  bool step_around(BalanceController& c, double t, double h, VecNd& before, VecNd& after) const {
    VecNd q, qd;
    Command out;
    for (double tk : {t - h, t + h}) {
      state(tk, q, qd);
      c.reset();
      c.step(reading(q, qd, tk), tk, out);
      if (!c.data().bem.ok) return false;
      (tk < t ? before : after) = c.data().qe_solve;
    }
    state(t, q, qd);
    c.reset();
    c.step(reading(q, qd, t), t, out);
    return c.data().bem.ok;
  }
};

TEST(Bem, ImplicitDerivativeIsTheDerivativeOfTheBemAlongTheExternalLoop) {
  LegNominal model(1.0);  // top gravity 1 N m: |theta3^e| < 0.3 rad along this reference
  RobotModel rm(model);
  ControllerConfig cfg = leg_config();
  cfg.reference.set_ramp(1.0);
  cfg.bem_derivative = BemDerivative::kImplicit;
  cfg.bem.time_budget_s = 0;  // deterministic
  PeicController c(rm, cfg);
  const ExternalLoopPath path{cfg, 15, 3, {0.1, 0.05}, {-0.2, 0.3}, {0.02}, {-0.1}};
  const double h = 1e-4;
  for (double t : {0.4, 0.75, 1.7}) {
    VecNd before, after;
    ASSERT_TRUE(path.step_around(c, t, h, before, after)) << t;
    EXPECT_NEAR(c.data().qe_dot[0], (after[0] - before[0]) / (2 * h), 1e-5 * (1 + std::abs(c.data().qe_dot[0]))) << t;
    EXPECT_GT(std::abs(c.data().qe_dot[0]), 1e-3) << t;
    EXPECT_EQ(c.data().implicit_failures, 0);
  }
}

// derivative: reference -- qdot_u^e, qddot_u^e of eq. (21) from the BEM along the
// reference; for S^n1 that BEM is closed-form, qe^d(t) = atan(-0.02 qdd_1^d(t)).
TEST(Bem, ReferenceDerivativesMatchTheClosedFormBem) {
  FurutaN1 model;
  RobotModel rm(model);
  ControllerConfig cfg = furuta_config();
  cfg.bem.time_budget_s = 0;
  cfg.bem_derivative = BemDerivative::kReference;
  PeicController ctl(rm, cfg);
  auto qe_ref = [&](double t) {
    VecNd q(1), qd(1), qdd(1);
    cfg.reference.eval(t, q, qd, qdd);
    return std::atan(-0.02 * qdd[0]);
  };
  VecNd q(2), qd(2);
  q << 0.05, 0.01;
  qd << 0.1, 0.0;
  Command out;
  const double h = 1.0 / cfg.rate_hz, d = 1e-3;
  for (int k = 0; k < 40; ++k) {
    const double t = 1.0 + k * h;
    ctl.step(reading(q, qd, t), t, out);
    const double qe_dot = (qe_ref(t + d) - qe_ref(t - d)) / (2 * d);
    const double qe_ddot = (qe_ref(t + d) - 2 * qe_ref(t) + qe_ref(t - d)) / (d * d);
    EXPECT_NEAR(ctl.data().qe_dot[0], qe_dot, 1e-5) << t;
    EXPECT_NEAR(ctl.data().qe_ddot[0], qe_ddot, 1e-3) << t;
    // eq. (21) with the reference derivatives
    const double e_u = q[1] - ctl.data().qe[0];
    EXPECT_NEAR(ctl.data().v_u_int[0],
                ctl.data().qe_ddot[0] - ctl.data().kp2[0] * e_u - ctl.data().kd2[0] * (qd[1] - ctl.data().qe_dot[0]),
                1e-9);
  }
  EXPECT_EQ(ctl.data().ref_bem_failures, 0);
  // a jump in t restarts the history: no derivative spike from stale values
  ctl.step(reading(q, qd, 5.0), 5.0, out);
  EXPECT_NEAR(ctl.data().qe_dot[0], (qe_ref(5.0 + d) - qe_ref(5.0 - d)) / (2 * d), 1e-5);
}

// bem.filter_hz: the estimate eq. (21) tracks is a first-order low-pass of the solver's.
TEST(Bem, FilteredEstimateLagsTheSolution) {
  FurutaN1 model;
  RobotModel rm(model);
  ControllerConfig cfg = furuta_config();
  cfg.bem.time_budget_s = 0;
  cfg.bem_filter_hz = 10.0;
  PeicController ctl(rm, cfg);
  VecNd q = VecNd::Zero(2), qd = VecNd::Zero(2);
  Command out;
  ctl.step(reading(q, qd, 1.0), 1.0, out);  // first step: unfiltered
  EXPECT_EQ(ctl.data().qe[0], ctl.data().qe_solve[0]);
  const double a = std::exp(-2.0 * M_PI * 10.0 / cfg.rate_hz);
  const double prev = ctl.data().qe[0];
  ctl.step(reading(q, qd, 1.0025), 1.0025, out);
  EXPECT_NEAR(ctl.data().qe[0], a * prev + (1 - a) * ctl.data().qe_solve[0], 1e-15);
  EXPECT_NE(ctl.data().qe[0], ctl.data().qe_solve[0]);
}

// With a residual model, Gamma includes mu_u at x = (q_a, q_u, qd_a, 0, v, 0).
TEST(Bem, IncludesGpMean) {
  FurutaN1 model;
  test::FakeResidual res(2, 0.5, 0.0, 0.0);  // mu_u = 0.5 sin(q_u)
  RobotModel rm(model, &res);
  const std::unique_ptr<ResidualWorkspace> ws = res.make_workspace();
  BemOptions opt;
  opt.time_budget_s = 0;
  VecNd q = VecNd::Zero(2), qd = VecNd::Zero(2), v(1), qe = VecNd::Zero(1);
  v << 20.0;
  ASSERT_TRUE(solve_bem(rm, ws.get(), opt, q, qd, v, qe).ok);
  EXPECT_FALSE(solve_bem(rm, nullptr, opt, q, qd, v, qe).ok);  // a residual model needs its workspace
  // -0.02 c v - s + 0.5 s = 0  =>  tan = -0.04 v
  EXPECT_NEAR(qe[0], std::atan(-0.04 * 20.0), 1e-10);
}

TEST(Bem, FailureKeepsLastEstimate) {
  FurutaN1 model;
  RobotModel rm(model);
  BemOptions opt;
  opt.time_budget_s = 0;
  opt.limit = 0.2;  // atan(-0.02 * 40) = -0.67 is outside
  VecNd q = VecNd::Zero(2), qd = VecNd::Zero(2), v(1), qe(1);
  qe << 0.05;
  v << 40.0;
  const BemStatus st = solve_bem(rm, nullptr, opt, q, qd, v, qe);
  EXPECT_FALSE(st.ok);
  EXPECT_EQ(qe[0], 0.05);
}

TEST(Bem, TimeBudgetStopsTheSolve) {
  FurutaN1 model;
  RobotModel rm(model);
  BemOptions opt;
  opt.time_budget_s = 1e-12;  // already over when the first iteration checks
  opt.max_iterations = 50;
  VecNd q = VecNd::Zero(2), qd = VecNd::Zero(2), v(1), qe = VecNd::Zero(1);
  v << 30.0;
  const BemStatus st = solve_bem(rm, nullptr, opt, q, qd, v, qe);
  EXPECT_TRUE(st.timed_out);
  EXPECT_FALSE(st.ok);
  EXPECT_EQ(qe[0], 0.0);
}

// For n = m = 1, PEIC and EIC are the same law (Sec. V).
TEST(Peic, CoincidesWithEicForFuruta) {
  FurutaN1 model;
  RobotModel rm(model);
  EicController eic(rm, furuta_config());
  PeicController peic(rm, furuta_config());
  Command ue, up;
  VecNd q(2), qd(2);
  for (int k = 0; k < 50; ++k) {
    const double t = 0.0025 * k;
    q << 0.2 * std::sin(3 * t), 0.05 * std::cos(5 * t);
    qd << 0.6 * std::cos(3 * t), -0.25 * std::sin(5 * t);
    eic.step(reading(q, qd, t), t, ue);
    peic.step(reading(q, qd, t), t, up);
    EXPECT_NEAR(ue.u_unsaturated[0], up.u_unsaturated[0], 1e-9 * (1 + std::abs(ue.u_unsaturated[0])));
  }
}

// Exact model, zero GP error: the plant's acceleration is the commanded qdd*,
// so qdd_u = v_u^int and (EIC) Dbar_ua qdd_a + Dbar_uu qdd_u + H_u = 0.
TEST(Eic, ExactModelRealizesCommandedAcceleration) {
  LegNominal model;
  RobotModel rm(model);
  for (int law = 0; law < 2; ++law) {
    ControllerConfig cfg = leg_config();
    cfg.u_max = VecNd::Constant(2, 1e9);
    std::unique_ptr<BalanceController> c;
    if (law == 0) c = std::make_unique<EicController>(rm, cfg);
    else c = std::make_unique<PeicController>(rm, cfg);
    VecNd q(3), qd(3);
    q << 0.1, -0.3, 0.05;
    qd << 0.2, 0.1, -0.3;
    Command out;
    c->step(reading(q, qd, 0.4), 0.4, out);
    MatNd D;
    VecNd H;
    model.mass(q, D);
    model.bias(q, qd, H);
    VecNd Bu = VecNd::Zero(3);
    Bu.head(2) = out.u;
    const VecNd qdd = D.partialPivLu().solve(Bu - H);
    EXPECT_LT((qdd - c->data().qdd_cmd).norm(), 1e-9);
    EXPECT_NEAR(qdd[2], c->data().v_u_int[0], 1e-9);
    if (law == 1) {
      EXPECT_NEAR(qdd[0], c->data().v_ext[0], 1e-9);  // q_aa follows v_a^ext exactly
    }
  }
}

// Eq. (26), exact model, zero GP error, PEIC on the leg: e_aa obeys
// e'' + k_d1 e' + k_p1 e = 0 exactly (O_aa = -(Dbar^a_aa)^-1 Delta_aa = 0).
TEST(Peic, ExternalErrorObeysLinearDynamicsOfEq26) {
  // top-link gravity 1.0 instead of 0.1: with 0.1 the nominal model alone has
  // no BEM root for this reference (|Dbar_ua v| > 0.1), the GP supplies it
  LegNominal model(1.0);
  RobotModel rm(model);
  ControllerConfig cfg = leg_config();
  cfg.u_max = VecNd::Constant(2, 1e9);
  cfg.bem.time_budget_s = 0;
  PeicController c(rm, cfg);
  // plant = the same model, RK4 with the (static) law evaluated at every stage
  auto f = [&](double t, const Eigen::Matrix<double, 6, 1>& x) {
    VecNd q = x.head(3), qd = x.tail(3);
    Command out;
    c.step(reading(q, qd, t), t, out);
    MatNd D;
    VecNd H;
    model.mass(q, D);
    model.bias(q, qd, H);
    VecNd Bu = VecNd::Zero(3);
    Bu.head(2) = out.u;
    Eigen::Matrix<double, 6, 1> dx;
    dx.head(3) = qd;
    dx.tail(3) = D.partialPivLu().solve(Bu - H);
    return dx;
  };
  Eigen::Matrix<double, 6, 1> x;
  x << 0.1, 0.0, 0.02, 0.0, 0.0, 0.0;  // e_aa(0) = 0.1, edot_aa(0) = 0.5 - reference slope
  const double kp = 15, kd = 3, h = 1e-3;
  const double e0 = 0.1, ed0 = 0.0 - 0.5;  // qd_1 - qd_1^d(0) = 0 - 0.5
  // closed form of e'' + 3 e' + 15 e = 0
  const double wr = -kd / 2, wi = std::sqrt(kp - kd * kd / 4);
  double t = 0;
  double max_err = 0;
  for (int k = 0; k < 3000; ++k) {
    const auto k1 = f(t, x), k2 = f(t + h / 2, x + h / 2 * k1), k3 = f(t + h / 2, x + h / 2 * k2), k4 = f(t + h, x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    t += h;
    const double e_exact = std::exp(wr * t) * (e0 * std::cos(wi * t) + (ed0 - wr * e0) / wi * std::sin(wi * t));
    max_err = std::max(max_err, std::abs((x[0] - 0.5 * std::sin(t)) - e_exact));
  }
  EXPECT_LT(max_err, 1e-6);
  EXPECT_EQ(c.data().bem_failures, 0);
}

TEST(Controller, StepDoesNotAllocate) {
  FurutaN1 fm;
  LegNominal lm;
  test::FakeResidual fres(2, 0.1, 0.01, 0.02), lres(3, 0.1, 0.01, 0.02);
  RobotModel frm(fm, &fres), lrm(lm, &lres);
  EicController e1(frm, furuta_config());
  PeicController p1(frm, furuta_config());
  EicController e2(lrm, leg_config());
  ControllerConfig leg_ref = leg_config();  // the leg GP configs' BEM derivatives
  leg_ref.bem_derivative = BemDerivative::kReference;
  PeicController p2(lrm, leg_ref);
  ControllerConfig leg_imp = leg_config();  // Jets through the model and the residual
  leg_imp.bem_derivative = BemDerivative::kImplicit;
  PeicController p3(lrm, leg_imp);
  VecNd q2(2), qd2(2), q3(3), qd3(3);
  q2 << 0.1, 0.02;
  qd2 << 0.3, -0.1;
  q3 << 0.1, 0.2, -0.05;
  qd3 << 0.2, -0.1, 0.3;
  // n = m = 3: the m = 3 BEM solve, the Newton solve of three rows, the implicit derivative
  test::TripleFuruta tm(0.004);
  SlopedResidual tres(6, 3, {-0.03, 0.01, 0.02}, -0.5, 0.002);
  RobotModel trm(tm, &tres);
  ControllerConfig triple_imp = triple_config();
  triple_imp.bem_derivative = BemDerivative::kImplicit;
  EicController e4(trm, triple_config());
  PeicController p4(trm, triple_imp);
  VecNd q6(6), qd6(6);
  q6 << 0.1, -0.1, 0.2, 0.02, -0.01, 0.03;
  qd6 << 0.3, 0.1, -0.2, -0.1, 0.05, 0.1;
  const SensorReading s6 = reading(q6, qd6, 0.1);
  const SensorReading s2 = reading(q2, qd2, 0.1), s3 = reading(q3, qd3, 0.1);
  Command out;
  out.u.resize(2);
  g_eigen_assert_failed = false;
  const std::uint64_t allocs_before = alloc_counter::thread_count();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 5; ++k) {
    e1.step(s2, 0.1 + 0.0025 * k, out);
    p1.step(s2, 0.1 + 0.0025 * k, out);
    e2.step(s3, 0.1 + 0.005 * k, out);
    p2.step(s3, 0.1 + 0.005 * k, out);
    p3.step(s3, 0.1 + 0.005 * k, out);
    e4.step(s6, 0.1 + 0.0025 * k, out);
    p4.step(s6, 0.1 + 0.0025 * k, out);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  const std::uint64_t allocs = alloc_counter::thread_count() - allocs_before;
  EXPECT_FALSE(g_eigen_assert_failed) << "step() allocated (or an Eigen assertion failed)";
  if (alloc_counter::available()) {
    EXPECT_EQ(allocs, 0u) << "step() allocated";
    // the counter itself sees an allocation in this build
    const std::uint64_t before = alloc_counter::thread_count();
    { auto p = std::make_unique<double[]>(1000); p[0] = 1.0; }
    EXPECT_GT(alloc_counter::thread_count(), before);
  }
  // the guard itself works in this build
  Eigen::internal::set_is_malloc_allowed(false);
  { Eigen::VectorXd heap(1000); heap.setZero(); }
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(g_eigen_assert_failed);
  g_eigen_assert_failed = false;
  // and again from a warm start (the Newton row solve runs in every step above: FakeResidual)
  const std::uint64_t warm_before = alloc_counter::thread_count();
  Eigen::internal::set_is_malloc_allowed(false);
  for (int k = 0; k < 5; ++k) {
    e1.step(s2, 0.2 + 0.0025 * k, out);
    e2.step(s3, 0.2 + 0.005 * k, out);
    p2.step(s3, 0.2 + 0.005 * k, out);
    p3.step(s3, 0.2 + 0.005 * k, out);
  }
  Eigen::internal::set_is_malloc_allowed(true);
  if (alloc_counter::available()) {
    EXPECT_EQ(alloc_counter::thread_count() - warm_before, 0u);
  }
  EXPECT_FALSE(g_eigen_assert_failed);
  EXPECT_EQ(e2.data().steps, 10);
  EXPECT_EQ(p3.data().implicit_failures, 0);
  EXPECT_NE(p3.data().qe_ddot[0], 0.0);
  EXPECT_EQ(p4.data().implicit_failures, 0);
  EXPECT_EQ(p4.data().bem_failures + e4.data().bem_failures, 0);
  EXPECT_EQ(p4.data().gp_solve_failures + e4.data().gp_solve_failures, 0);
  EXPECT_TRUE(out.u.allFinite());
}

// One immutable ControllerModel, two workspaces: each run's state is its own
// ControllerData, and interleaving two runs on one model changes neither.
TEST(Controller, OneModelServesTwoRunsThroughTheirOwnData) {
  LegNominal lm;
  const RobotModel rm(lm);
  ControllerConfig cfg = leg_config();
  cfg.bem_derivative = BemDerivative::kFiltered;  // state carried from step to step
  cfg.bem.time_budget_s = 0;  // a CPU-time cut-off would make the four solves differ by load
  const ControllerModel model(rm, cfg, ControlLaw::kPeic);
  ControllerData a, b;
  reset(model, a);
  reset(model, b);
  PeicController alone_a(rm, cfg), alone_b(rm, cfg);
  Command ua, ub, ra, rb;
  VecNd q(3), qd(3);
  for (int k = 0; k < 40; ++k) {
    const double t = 0.005 * k;
    q << 0.1 * std::sin(2 * t), 0.2 * std::cos(3 * t), 0.03 * std::sin(5 * t);
    qd << 0.2 * std::cos(2 * t), -0.6 * std::sin(3 * t), 0.15 * std::cos(5 * t);
    const SensorReading sa = reading(q, qd, t), sb = reading(-q, qd, t);  // two different runs
    step(model, a, sa, t, ua);
    step(model, b, sb, t, ub);
    alone_a.step(sa, t, ra);
    alone_b.step(sb, t, rb);
    ASSERT_EQ(ua.u, ra.u) << "step " << k;
    ASSERT_EQ(ub.u, rb.u) << "step " << k;
  }
  EXPECT_NE(a.qe_dot, b.qe_dot);
  EXPECT_EQ(a.steps, 40);
  EXPECT_EQ(alone_a.model().law, ControlLaw::kPeic);
}

TEST(Controller, SaturatesAndReports) {
  FurutaN1 model;
  RobotModel rm(model);
  ControllerConfig cfg = furuta_config();
  cfg.u_max = VecNd::Constant(1, 0.5);
  EicController c(rm, cfg);
  VecNd q(2), qd(2);
  q << 0.0, 0.2;  // far from the BEM: large internal-loop demand
  qd << 0.0, 0.0;
  Command out;
  c.step(reading(q, qd, 0.0), 0.0, out);
  EXPECT_TRUE(out.saturated);
  EXPECT_EQ(std::abs(out.u[0]), 0.5);
  EXPECT_GT(std::abs(out.u_unsaturated[0]), 0.5);
  EXPECT_EQ(c.data().saturations, 1);
}

TEST(Controller, RejectsInconsistentConfig) {
  LegNominal model;
  RobotModel rm(model);
  ControllerConfig cfg = leg_config();
  cfg.balance_coords = {2};
  EXPECT_THROW(PeicController(rm, cfg), std::invalid_argument);
  cfg = leg_config();
  cfg.gains.kp1.pop_back();
  EXPECT_THROW(EicController(rm, cfg), std::invalid_argument);
  // m > n: D_ua (m x n) cannot have rank m, eq. (5)
  struct OneActuated : LegNominal {
    int num_actuated() const override { return 1; }
  } one_actuated;
  RobotModel rm1(one_actuated);
  cfg = leg_config();
  cfg.reference = Trajectory({SumOfSines{0.0, {{0.5, 1.0, 0.0}}}});
  cfg.gains.kp1.pop_back();
  cfg.gains.kd1.pop_back();
  cfg.gains.kp2.push_back(cfg.gains.kp2[0]);
  cfg.gains.kd2.push_back(cfg.gains.kd2[0]);
  cfg.u_max = VecNd::Constant(1, 50.0);
  try {
    EicController c(rm1, cfg);
    ADD_FAILURE() << "n = 1 < m = 2 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at least as many actuated as unactuated"), std::string::npos) << e.what();
  }
}



// The Furuta S^n2 situation (Dbar_ua = +0.01, learned dmu_u/dqdd_a ~ -0.03):
// the fixed point on qdd diverges (ratio -3), Newton satisfies the row.
TEST(GpRowSolve, NewtonSolvesTheS2RowWhereTheFixedPointDiverges) {
  test::FurutaN2 model;
  SlopedResidual res(2, 1, {-0.03}, -1.0, 0.002);  // mu_u carries the gravity term -sin(q_u)
  const std::unique_ptr<ResidualWorkspace> res_ws = res.make_workspace();
  RobotModel rm(model, &res);
  VecNd q(2), qd(2);
  double worst_newton = 0.0, worst_fp = 0.0;
  for (int solve = 0; solve < 2; ++solve) {
    ControllerConfig cfg = furuta_config();
    cfg.u_max = VecNd::Constant(1, 1e9);
    cfg.bem.time_budget_s = 0;
    cfg.gp_solve = solve == 0 ? GpSolve::kNewton : GpSolve::kFixedPoint;
    cfg.gp_passes = 6;
    EicController c(rm, cfg);
    Command out;
    for (int k = 0; k < 40; ++k) {
      const double t = 0.0025 * k;
      q << 0.2 * std::sin(3 * t), 0.02 * std::cos(5 * t);
      qd << 0.6 * std::cos(3 * t), -0.1 * std::sin(5 * t);
      c.step(reading(q, qd, t), t, out);
      const ControllerData& d = c.data();
      // the row at the returned qdd*, independently
      double x[6] = {q[0], q[1], qd[0], qd[1], d.qdd_cmd[0], d.qdd_cmd[1]};
      const double g = 0.01 * d.qdd_cmd[0] + 0.02 * d.qdd_cmd[1] + res.mean_channel(*res_ws, 1, x);
      if (solve == 0) {
        ASSERT_TRUE(d.gp_solve_ok) << k << " it " << d.gp_iterations << " |g| " << d.gp_row_residual << " qdd " << d.qdd_cmd.transpose() << " fail " << d.gp_solve_failures;
        EXPECT_LT(std::abs(g), 1e-9) << k;
        EXPECT_LE(d.gp_iterations, 5);
        // u uses H^gp at x* = (q, qd, qdd*)
        EXPECT_NEAR(out.u_unsaturated[0], 0.02 * d.qdd_cmd[0] + 0.01 * d.qdd_cmd[1] + 0.3 * d.qdd_cmd[0], 1e-9);
        worst_newton = std::max(worst_newton, std::abs(g));
      } else {
        worst_fp = std::isfinite(g) ? std::max(worst_fp, std::abs(g)) : 1e300;
      }
    }
    if (solve == 0) {
      EXPECT_EQ(c.data().gp_solve_failures, 0);
    }
  }
  EXPECT_LT(worst_newton, 1e-9);
  EXPECT_GT(worst_fp, 1.0);  // the fixed point has run away
}

// Leg (n = 2 > m = 1): EIC takes the min-norm solution of the row (qdd_a in the
// row space of J = dg/dqdd_a, the D_ua^+ of eq. (5)); PEIC solves for qdd_au only,
// with qdd_aa = v_a^ext.
TEST(GpRowSolve, LegEicMinNormAndPeicBalanceCoordinate) {
  LegNominal model(1.0);
  SlopedResidual res(3, 2, {-0.04, 0.03}, 0.05, 0.0);  // linear in qdd: J constant
  const std::unique_ptr<ResidualWorkspace> res_ws = res.make_workspace();
  RobotModel rm(model, &res);
  VecNd q(3), qd(3);
  q << 0.1, -0.3, 0.05;
  qd << 0.2, 0.1, -0.3;
  for (int law = 0; law < 2; ++law) {
    ControllerConfig cfg = leg_config();
    cfg.u_max = VecNd::Constant(2, 1e9);
    cfg.bem.time_budget_s = 0;
    std::unique_ptr<BalanceController> c;
    if (law == 0) c = std::make_unique<EicController>(rm, cfg);
    else c = std::make_unique<PeicController>(rm, cfg);
    Command out;
    c->step(reading(q, qd, 0.4), 0.4, out);
    const ControllerData& d = c->data();
    MatNd D;
    model.mass(q, D);
    double x[9];
    for (int i = 0; i < 3; ++i) x[i] = q[i], x[3 + i] = qd[i], x[6 + i] = d.qdd_cmd[i];
    const double g = D.row(2).dot(d.qdd_cmd) + 1.0 * std::sin(q[2]) + res.mean_channel(*res_ws, 2, x);
    EXPECT_TRUE(d.gp_solve_ok);
    EXPECT_LT(std::abs(g), 1e-9);
    EXPECT_NEAR(d.qdd_cmd[2], d.v_u_int[0], 1e-12);
    const double J0 = D(2, 0) - 0.04, J1 = D(2, 1) + 0.03;
    if (law == 0) EXPECT_NEAR(J1 * d.qdd_cmd[0] - J0 * d.qdd_cmd[1], 0.0, 1e-9);  // qdd_a parallel to J^T
    else EXPECT_NEAR(d.qdd_cmd[0], d.v_ext[0], 1e-12);
  }
}

// A singular row (dmu_u/dqdd_a cancels Dbar_ua exactly) falls back to the last qdd*.
TEST(GpRowSolve, SingularRowFallsBackToLastCommand) {
  test::FurutaN2 model;
  SlopedResidual res(2, 1, {-0.01}, 0.05, 0.0);  // J = 0.01 - 0.01 = 0
  RobotModel rm(model, &res);
  ControllerConfig cfg = furuta_config();
  cfg.bem.time_budget_s = 0;
  EicController c(rm, cfg);
  VecNd q(2), qd(2);
  q << 0.1, 0.02;
  qd << 0.3, -0.1;
  Command out;
  c.step(reading(q, qd, 0.1), 0.1, out);
  EXPECT_EQ(c.data().gp_solve_failures, 1);
  EXPECT_FALSE(c.data().gp_solve_ok);
  EXPECT_EQ(c.data().qdd_cmd[0], 0.0);  // the last qdd* (reset: 0)
  EXPECT_TRUE(out.u.allFinite());
}

// Decoupled, the m = 3 BEM solve (eq. (20)), its derivatives, the EIC/PEIC laws and the
// Newton row solve must give each pair what a Furuta controller gives it alone.
TEST(ManyUnactuated, ThreeDecoupledFurutasStepAsThreeFurutas) {
  test::TripleFuruta triple;
  FurutaN1 one;
  test::FakeResidual res6(6, 0.1, 0.01, 0.02), res2(2, 0.1, 0.01, 0.02);
  int cases = 0;
  for (bool with_residual : {false, true}) {
    const RobotModel rm6(triple, with_residual ? &res6 : nullptr), rm2(one, with_residual ? &res2 : nullptr);
    for (BemDerivative der : {BemDerivative::kFiltered, BemDerivative::kReference, BemDerivative::kImplicit}) {
      for (int law = 0; law < 2; ++law) {
        ControllerConfig cfg6 = triple_config();
        cfg6.bem_derivative = der;
        std::unique_ptr<BalanceController> c6 = make_law(law, rm6, cfg6), c2[3];
        for (int i = 0; i < 3; ++i) {
          ControllerConfig cfg2 = furuta_config();
          cfg2.bem_derivative = der;
          cfg2.reference = Trajectory({triple_reference(i)});
          c2[i] = make_law(law, rm2, cfg2);
        }
        const std::string what = std::string(law == 0 ? "EIC" : "PEIC") + (with_residual ? " + residual" : "") +
                                 " derivative " + std::to_string(int(der));
        for (int k = 0; k < 40; ++k) {
          const double t = 0.3 + 0.0025 * k;
          VecNd q6(6), qd6(6), q2(2), qd2(2);
          for (int i = 0; i < 3; ++i) {
            q6[i] = 0.2 * std::sin(3 * t + i);
            qd6[i] = 0.6 * std::cos(3 * t + i);
            q6[3 + i] = 0.02 * std::cos(5 * t + 0.5 * i);
            qd6[3 + i] = -0.1 * std::sin(5 * t + 0.5 * i);
          }
          Command out6, out2;
          c6->step(reading(q6, qd6, t), t, out6);
          ASSERT_TRUE(c6->data().bem.ok) << what << " step " << k;
          for (int i = 0; i < 3; ++i) {
            q2 << q6[i], q6[3 + i];
            qd2 << qd6[i], qd6[3 + i];
            c2[i]->step(reading(q2, qd2, t), t, out2);
            const double u = out2.u_unsaturated[0];
            ASSERT_NEAR(out6.u_unsaturated[i], u, 1e-8 * (1 + std::abs(u))) << what << " step " << k << " pair " << i;
            ASSERT_NEAR(c6->data().qe[i], c2[i]->data().qe[0], 1e-10) << what << " step " << k << " pair " << i;
            ASSERT_NEAR(c6->data().qe_dot[i], c2[i]->data().qe_dot[0], 1e-7) << what << " step " << k << " pair " << i;
          }
        }
        EXPECT_EQ(c6->data().bem_failures, 0) << what;
        EXPECT_EQ(c6->data().implicit_failures, 0) << what;
        EXPECT_EQ(c6->data().gp_solve_failures, 0) << what;
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 12);
}

// Coupled (Dbar_uu and Dbar_ua full): Gamma(qhat_u^e) = 0 at the estimate, and the implicit
// derivative is the derivative of the estimate along a state that obeys the external loop.
TEST(ManyUnactuated, CoupledBemSolvesEq20AndItsImplicitDerivativeIsExact) {
  test::TripleFuruta model(0.004);
  RobotModel rm(model);
  ControllerConfig cfg = triple_config();
  cfg.reference.set_ramp(1.0);
  cfg.bem_derivative = BemDerivative::kImplicit;
  PeicController c(rm, cfg);
  const ExternalLoopPath path{cfg, 10, 3, {0.1, 0.05, -0.08}, {-0.2, 0.3, 0.1}, {0.01, 0.02, 0.03}, {-0.1, -0.1, -0.1}};
  const double h = 1e-4;
  for (double t : {0.4, 0.75, 1.7}) {
    VecNd before, after, q, qd;
    ASSERT_TRUE(path.step_around(c, t, h, before, after)) << t;
    path.state(t, q, qd);
    const ControllerData& d = c.data();
    // eq. (20) independently: [Dbar_ua v^ext + Hbar]_u at (q_a, qhat_u^e), qd_u = 0
    VecNd qb = q, qdb = qd, H;
    MatNd D;
    qb.tail(3) = d.qe_solve;
    qdb.tail(3).setZero();
    model.mass(qb, D);
    model.bias(qb, qdb, H);
    const VecNd gamma = H.tail(3) + D.block(3, 0, 3, 3) * d.v_ext;
    EXPECT_LT(gamma.cwiseAbs().maxCoeff(), 1e-10) << t;
    for (int i = 0; i < 3; ++i) {
      const double fd = (after[i] - before[i]) / (2 * h);
      EXPECT_NEAR(d.qe_dot[i], fd, 1e-5 * (1 + std::abs(fd))) << t << " coordinate " << i;
      EXPECT_GT(std::abs(d.qe_dot[i]), 1e-3) << t << " coordinate " << i;
    }
    EXPECT_EQ(d.implicit_failures, 0);
  }
}

// Coupled, with a residual whose rows depend on qdd: the Newton solve satisfies all three
// unactuated rows at the returned qdd* (EIC: three unknowns qdd_a; PEIC: qdd_au = qdd_a).
TEST(ManyUnactuated, NewtonSatisfiesThreeCoupledRows) {
  test::TripleFuruta model(0.004);
  SlopedResidual res(6, 3, {-0.03, 0.01, 0.02}, -0.5, 0.002);
  const std::unique_ptr<ResidualWorkspace> res_ws = res.make_workspace();
  RobotModel rm(model, &res);
  for (int law = 0; law < 2; ++law) {
    ControllerConfig cfg = triple_config();
    cfg.u_max = VecNd::Constant(3, 1e9);
    std::unique_ptr<BalanceController> c = make_law(law, rm, cfg);
    for (int k = 0; k < 20; ++k) {
      const double t = 0.0025 * k;
      VecNd q(6), qd(6);
      for (int i = 0; i < 3; ++i) {
        q[i] = 0.2 * std::sin(3 * t + i);
        qd[i] = 0.6 * std::cos(3 * t + i);
        q[3 + i] = 0.02 * std::cos(5 * t + i);
        qd[3 + i] = -0.1 * std::sin(5 * t + i);
      }
      Command out;
      c->step(reading(q, qd, t), t, out);
      const ControllerData& d = c->data();
      ASSERT_TRUE(d.gp_solve_ok) << law << " step " << k;
      MatNd D;
      VecNd H;
      model.mass(q, D);
      model.bias(q, qd, H);
      double x[18];
      for (int i = 0; i < 6; ++i) x[i] = q[i], x[6 + i] = qd[i], x[12 + i] = d.qdd_cmd[i];
      for (int i = 3; i < 6; ++i) {
        const double g = D.row(i).dot(d.qdd_cmd) + H[i] + res.mean_channel(*res_ws, i, x);
        EXPECT_LT(std::abs(g), 1e-9) << law << " step " << k << " row " << i;
      }
      EXPECT_TRUE(d.qdd_cmd.tail(3).isApprox(d.v_u_int, 1e-12));
    }
    EXPECT_EQ(c->data().gp_solve_failures, 0);
  }
}

// The BEM budget is measured in thread CPU time, checked once per cost
// evaluation; the check costs a small fraction of one evaluation.
TEST(Bem, CpuClockOverhead) {
  const int K = 20000;
  double t0 = detail::thread_cpu_seconds(), sink = 0.0;
  for (int k = 0; k < K; ++k) sink += detail::thread_cpu_seconds();
  const double per_call = (detail::thread_cpu_seconds() - t0) / K;
  FurutaN1 model;
  test::FakeResidual res(2, 0.1, 0.01, 0.0);
  RobotModel rm(model, &res);
  const std::unique_ptr<ResidualWorkspace> ws = res.make_workspace();
  BemOptions opt;
  opt.time_budget_s = 0;
  VecNd q(2), qd(2), v(1), qe = VecNd::Zero(1);
  q << 0.1, 0.05;
  qd << 0.2, 0.0;
  int evals = 0;
  t0 = detail::thread_cpu_seconds();
  for (int k = 0; k < 2000; ++k) {
    v << 5.0 * std::sin(0.01 * k);
    evals += solve_bem(rm, ws.get(), opt, q, qd, v, qe).iterations + 1;
  }
  const double per_eval = (detail::thread_cpu_seconds() - t0) / evals;
  std::printf("thread CPU clock: %.3f us per call; BEM (analytic toy model): %.3f us per cost evaluation\n",
              1e6 * per_call, 1e6 * per_eval);
  EXPECT_GT(sink, 0.0);
  EXPECT_LT(per_call, 5e-6);
}

// A preempted (sleeping) thread does not use up the CPU-time budget.
TEST(Bem, BudgetIgnoresPreemption) {
  const double c0 = detail::thread_cpu_seconds();
  timespec ts{0, 20000000};  // 20 ms asleep
  nanosleep(&ts, nullptr);
  EXPECT_LT(detail::thread_cpu_seconds() - c0, 5e-3);
}

}  // namespace
}  // namespace peic::control
