// Furuta pendulum, GP-enhanced EIC (paper Sec. V, Table I) on the MuJoCo plant.
// Each case runs the learning pipeline itself (collection on top of the
// physical-model EIC with sum-of-sines voltage, Savitzky-Golay qdd, H^e
// targets, GP fit), saves the model, loads it through make_controller as the
// controller would, and runs 30 s of theta1^d = 0.5 sin t + 0.3 sin 1.5t at
// 400 Hz with the paper's gains. Requirement (Table I's ordering): the pendulum
// stays up (|theta2| < 0.3 rad) and mean |e1| and mean |e2| are smaller than
// those of the physical-model-based EIC on the same plant.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "peic/experiment/closed_loop.hpp"
#include "peic/experiment/learning.hpp"
#include "peic/gp/model_file.hpp"
#include "temp_dir.hpp"

namespace peic {
namespace {

const std::string kRepo = PEIC_SOURCE_DIR;

TEST(SavitzkyGolay, ExactForPolynomialsUpToItsOrder) {
  const double dt = 0.0025;
  const int h = experiment::savgol_half_window(0.05, 400.0, 3);
  EXPECT_EQ(h, 10);
  const int K = 200;
  Eigen::MatrixXd y(K, 1);
  auto f = [](double t) { return 0.3 - 1.2 * t + 0.7 * t * t - 2.1 * t * t * t; };
  for (int k = 0; k < K; ++k) y(k, 0) = f(k * dt);
  const Eigen::MatrixXd y0 = experiment::savgol_filter(y, h, 3, 0, dt);
  const Eigen::MatrixXd y1 = experiment::savgol_filter(y, h, 3, 1, dt);
  const Eigen::MatrixXd y2 = experiment::savgol_filter(y, h, 3, 2, dt);
  for (int k = h; k + h < K; ++k) {
    const double t = k * dt;
    EXPECT_NEAR(y0(k, 0), f(t), 1e-10);
    EXPECT_NEAR(y1(k, 0), -1.2 + 1.4 * t - 6.3 * t * t, 1e-8);
    EXPECT_NEAR(y2(k, 0), 1.4 - 12.6 * t, 1e-6);
  }
  EXPECT_EQ(y2(0, 0), 0.0);  // edges are not estimated
  EXPECT_THROW(experiment::savgol_coefficients(1, 3, 2, dt), Error);  // window 3 < order + 1
}

struct RunResult {
  experiment::RunLog log;
  experiment::ErrorStats stats;
  long gp_solve_failures = 0, gp_solve_unconverged = 0;
};

RunResult run(ExperimentConfig cfg) {
  cfg.controller.bem.time_budget_s = 0.0;  // no CPU-time cut-off: the run must not depend on the host's load
  auto stack = control::make_controller(cfg.controller, kRepo);
  sim::MujocoPlant plant = sim::make_plant(cfg.plant, kRepo);
  sim::SensorModel sensors(cfg.plant.sensors);
  RunResult r;
  r.log = experiment::run_closed_loop(plant, sensors, *stack.controller, experiment::run_options(cfg));
  r.stats = experiment::error_stats(r.log);
  r.gp_solve_failures = stack.controller->data().gp_solve_failures;
  r.gp_solve_unconverged = stack.controller->data().gp_solve_unconverged;
  return r;
}

/// The physical-model EIC on the same plant, sensors and reference (incl. the GP config's ramp-in).
RunResult physical_baseline(const ExperimentConfig& gp_cfg) {
  ExperimentConfig c = load_experiment_config(kRepo + "/configs/furuta_eic_physical.yaml");
  c.controller.trajectory = gp_cfg.controller.trajectory;
  c.plant.run.duration_s = gp_cfg.plant.run.duration_s;  // the plant side runs the loop
  return run(c);
}

void print(const char* what, const RunResult& r) {
  const auto& s = r.stats;
  std::printf("%-28s %s: |e1| %.4f +- %.4f, |e2| %.4f +- %.4f rad, max |theta2| %.4f, bem failures %ld, "
              "saturated steps %ld, row-solve fallbacks %ld, unconverged %ld\n",
              what, r.log.failed ? ("FAILED at " + std::to_string(r.log.fail_time) + " s").c_str() : "bounded",
              s.mean_abs_ea[0], s.std_abs_ea[0], s.mean_abs_eu[0], s.std_abs_eu[0], s.max_abs_qu, r.log.bem_failures,
              r.log.saturations, r.gp_solve_failures, r.gp_solve_unconverged);
}

class FurutaGp : public ::testing::TestWithParam<const char*> {};

TEST_P(FurutaGp, LearnedModelEicBeatsPhysicalModelEic) {
  const std::string nominal = GetParam();
  ExperimentConfig cfg = load_experiment_config(kRepo + "/configs/furuta_eic_gp_" + nominal + ".yaml");
  ASSERT_TRUE(cfg.excitation.present);

  // learn from a collection run, write the model file
  experiment::LearnOptions lo;
  lo.log = [](const std::string& s) { std::printf("  %s\n", s.c_str()); };
  const experiment::LearningReport rep = experiment::learn(cfg, kRepo, lo);
  ASSERT_FALSE(rep.collection.failed) << rep.collection.fail_reason;
  const peic::test::ScopedTempDir dir("peic_furuta_gp_test");
  const std::string file = (dir / ("furuta_gp_test_" + nominal + ".gpm")).string();
  gp::save_model(rep.model, file);
  EXPECT_EQ(rep.model.input_dim(), 6);
  EXPECT_EQ(rep.model.num_outputs(), 2);
  EXPECT_LE(rep.model.max_basis(), 400);  // the loop's budget

  // the controller loads it like any experiment would
  cfg.controller.gp_model = file;
  const RunResult gp = run(cfg);
  const RunResult phys = physical_baseline(cfg);
  print("model-based EIC", phys);
  print(("GP-EIC S^" + nominal).c_str(), gp);
  std::printf("  collection %.1f s, training %.1f s (wall), N = %ld, M = %d\n", rep.collect_seconds, rep.train_seconds,
              long(rep.train.X.rows()), rep.model.max_basis());

  ASSERT_FALSE(phys.log.failed) << phys.log.fail_reason;
  EXPECT_FALSE(gp.log.failed) << gp.log.fail_reason;
  EXPECT_EQ(gp.log.steps, 12000);
  EXPECT_LT(gp.stats.max_abs_qu, 0.3);
  // Table I: the learned model's errors are the smaller ones
  EXPECT_LT(gp.stats.mean_abs_ea[0], phys.stats.mean_abs_ea[0]);
  EXPECT_LT(gp.stats.mean_abs_eu[0], phys.stats.mean_abs_eu[0]);
}

INSTANTIATE_TEST_SUITE_P(Nominal, FurutaGp, ::testing::Values("n1", "n2"));

}  // namespace
}  // namespace peic
