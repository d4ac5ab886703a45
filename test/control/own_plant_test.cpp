// A plant of one's own behind peic::Plant (core/plant.hpp), no MuJoCo: the Furuta's
// rigid-body model from its URDF integrated by semi-implicit Euler at 0.5 ms, read
// through 4096-count encoders and a 50 Hz derivative filter written here. The
// in-process loops run on it unchanged: experiment::run_closed_loop with the
// physical-model EIC of configs/furuta_eic_physical.yaml balances and tracks, and
// run_open_loop (the learning pipeline's excitation) logs the clamped excitation
// until the pendulum falls.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "peic/core/error.hpp"
#include "peic/core/plant.hpp"
#include "peic/dynamics/forward_dynamics.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "peic/experiment/closed_loop.hpp"

namespace peic {
namespace {

class RigidBodyFuruta final : public Plant {
 public:
  explicit RigidBodyFuruta(std::unique_ptr<PhysicalModel> model) : model_(std::move(model)) { reset(Eigen::VectorXd::Zero(2)); }
  int num_joints() const noexcept override { return 2; }
  int num_inputs() const noexcept override { return 1; }
  bool read(rt::DeviceReading& r, std::int64_t) noexcept override {
    r.q.resize(2);
    r.qd.resize(2);
    for (int i = 0; i < 2; ++i) {
      r.q[i] = std::round(q_[i] / kCount) * kCount;  // the encoder
      v_[i] = a_ * v_[i] + (1 - a_) * (r.q[i] - q_prev_[i]) * rate_hz_;
      q_prev_[i] = r.q[i];
      r.qd[i] = v_[i];
    }
    ++reads;
    return true;
  }
  void write(const VecNd& u) noexcept override {
    VecNd uc = u.cwiseMax(-10.0).cwiseMin(10.0);  // the amplifier's range
    forward_dynamics(*model_, q_, qd_, uc, qdd_);
    qd_ += kStep * qdd_;
    q_ += kStep * qd_;
  }
  int substeps_per_period(double rate_hz, const std::string& who) const override {
    const int s = static_cast<int>(std::lround(1.0 / (rate_hz * kStep)));
    if (s < 1 || std::abs(s * kStep * rate_hz - 1.0) > 1e-9) throw Error(who + ": the period is not a multiple of 0.5 ms");
    rate_hz_ = rate_hz;
    a_ = std::exp(-2 * M_PI * 50.0 / rate_hz);
    return s;
  }
  void reset(const Eigen::VectorXd& q0) override {
    q_ = q0;
    qd_.setZero(2);
    qdd_.setZero(2);
    v_.setZero(2);
    q_prev_ = q_;
  }
  void true_state(Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const override {
    q = q_;
    qd = qd_;
    qdd = qdd_;
  }
  std::string failure(const Eigen::MatrixXd&, double balance_limit) const override {
    if (!q_.allFinite() || !qd_.allFinite()) return "non-finite state";
    return std::abs(q_[1]) > balance_limit ? "lost balance" : "";
  }
  long reads = 0;

 private:
  static constexpr double kStep = 0.0005, kCount = 2 * M_PI / 4096;
  std::unique_ptr<PhysicalModel> model_;
  VecNd q_, qd_, qdd_, v_, q_prev_;
  mutable double rate_hz_ = 400.0, a_ = 0.0;
};

TEST(OwnPlant, TheClosedLoopRunsOnAPlantWithoutMuJoCo) {
  const std::string repo = PEIC_SOURCE_DIR;
  ExperimentConfig cfg = load_experiment_config(repo + "/configs/furuta_eic_physical.yaml");
  cfg.controller.bem.time_budget_s = 0.0;  // deterministic
  auto stack = control::make_controller(cfg.controller, repo);
  RigidBodyFuruta plant(make_physical_model(cfg.run().description, repo + "/models/furuta/furuta.urdf"));
  experiment::RunOptions opt = experiment::run_options(cfg);
  opt.duration_s = 10.0;
  const experiment::RunLog log = experiment::run_closed_loop(plant, *stack.controller, opt);
  const experiment::ErrorStats s = experiment::error_stats(log, 3.0);
  std::printf("physical-model EIC on a rigid-body Furuta of this test's own: |e1| %.4f +- %.4f rad, |e2| %.4f, "
              "max |theta2| %.4f\n", s.mean_abs_ea[0], s.std_abs_ea[0], s.mean_abs_eu[0], s.max_abs_qu);
  EXPECT_FALSE(log.failed) << log.fail_reason;
  EXPECT_EQ(log.steps, 4000);
  EXPECT_EQ(plant.reads, 4000);  // one sensor reading a period
  EXPECT_LT(s.max_abs_qu, 0.1);
  // the model is the controller's own (no friction, no parameter error): it tracks better than on
  // the MuJoCo plant with its unmodelled effects (README, Table I: 0.107 rad)
  EXPECT_LT(s.mean_abs_ea[0], 0.05);
  const double d = 2 * M_PI / 4096;  // the controller saw the encoder's angles only
  EXPECT_NEAR(std::remainder(log.q_meas(1000, 1), d), 0.0, 1e-12);
}

TEST(OwnPlant, TheOpenLoopExcitationRunsOnItUntilThePendulumFalls) {
  const std::string repo = PEIC_SOURCE_DIR;
  const ExperimentConfig cfg = load_experiment_config(repo + "/configs/furuta_eic_physical.yaml");
  RigidBodyFuruta plant(make_physical_model(cfg.run().description, repo + "/models/furuta/furuta.urdf"));
  experiment::RunOptions opt = experiment::run_options(cfg);
  opt.duration_s = 5.0;
  opt.q0 = Eigen::Vector2d(0.0, 0.01);
  opt.excitation = {control::SumOfSines{0.0, {{20.0, 6.0, 0.0}}}};  // 20 V: clamped to the 10 V limit
  const experiment::RunLog log = experiment::run_open_loop(plant, {10.0}, opt);
  EXPECT_TRUE(log.failed);  // an inverted pendulum without a controller
  EXPECT_EQ(log.fail_reason, "lost balance");
  ASSERT_GT(log.steps, 10);
  EXPECT_LT(log.steps, 2000);
  for (int k = 0; k < log.steps; ++k) {
    const double x = 20.0 * std::sin(6.0 * log.t[k]);
    EXPECT_DOUBLE_EQ(log.u(k, 0), std::clamp(x, -10.0, 10.0)) << k;
  }
  EXPECT_THROW(experiment::run_open_loop(plant, {10.0, 1.0}, opt), Error);  // one limit per input
  opt.rate_hz = 300.0;  // not a multiple of the plant's step
  EXPECT_THROW(experiment::run_open_loop(plant, {10.0}, opt), Error);
}

}  // namespace
}  // namespace peic
