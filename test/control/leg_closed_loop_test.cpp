// Three-link leg, physical-model controllers on the MuJoCo plant (friction,
// armature, mass errors) through the sensor model, 200 Hz, the paper's
// reference theta1^d = 0.5 sin t, theta2^d = 0.4 sin 3t (Sec. V), ramped in
// over 1 s (configs/leg_*_physical.yaml). Model coordinates: q3 = absolute
// top-link angle. PEIC (eqs. (23)-(25)) stays up and tracks; plain EIC
// (eqs. (3)-(6)) leaves p_a2 = V_2^T q_a uncontrolled (eq. (12b)) and falls.
#include <gtest/gtest.h>

#include <cstdio>

#include "peic/control/analysis.hpp"
#include "peic/experiment/closed_loop.hpp"

namespace peic {
namespace {

struct LegRun {
  experiment::RunLog log;
  experiment::ErrorStats stats;  // from t = 2 s
  double max_abs_pa2 = 0.0;      // p_a2 = V_2^T q_a, eq. (8), V from the controller's D_ua
};

LegRun run(const std::string& config) {
  const std::string repo = PEIC_SOURCE_DIR;
  ExperimentConfig cfg = load_experiment_config(repo + "/configs/" + config);
  // No wall-clock BEM deadline here: on a loaded test machine it turns
  // preemption into BEM "failures"; the iteration cap and the limit still apply.
  cfg.bem.time_budget_s = 0.0;
  auto stack = experiment::make_controller(cfg, repo);
  sim::MujocoPlant plant = experiment::make_plant(cfg, repo);
  sim::SensorModel sensors(experiment::sensor_options(cfg));
  LegRun r;
  r.log = experiment::run_closed_loop(plant, sensors, *stack.controller, experiment::run_options(cfg));
  r.stats = experiment::error_stats(r.log, 2.0);
  for (int k = 0; k < r.log.steps; ++k) {
    const VecNd q = r.log.q_true.row(k).transpose();
    r.max_abs_pa2 = std::max(r.max_abs_pa2, std::abs(control::actuated_in_svd_coordinates(*stack.model, q)[1]));
  }
  const auto& s = r.stats;
  std::printf("%s: %s, %d steps, BEM failures %ld, saturated %ld; after 2 s |e1| %.4f +- %.4f (max %.4f), "
              "|e2| %.4f +- %.4f (max %.4f), |e_u| %.4f +- %.4f, max |q3| %.4f; max |p_a2| %.3f\n",
              config.c_str(), r.log.failed ? ("FAILED at " + std::to_string(r.log.fail_time) + " s: " + r.log.fail_reason).c_str()
                                           : "bounded",
              r.log.steps, r.log.bem_failures, r.log.saturations, s.mean_abs_ea[0], s.std_abs_ea[0], s.max_abs_ea[0],
              s.mean_abs_ea[1], s.std_abs_ea[1], s.max_abs_ea[1], s.mean_abs_eu[0], s.std_abs_eu[0], s.max_abs_qu,
              r.max_abs_pa2);
  return r;
}

TEST(LegClosedLoop, PhysicalModelPeicStaysUpAndTracks) {
  const LegRun r = run("leg_peic_physical.yaml");
  ASSERT_FALSE(r.log.failed) << r.log.fail_reason << " at " << r.log.fail_time;
  EXPECT_EQ(r.log.steps, 6000);
  EXPECT_EQ(r.log.bem_failures, 0);
  // the top link balanced about the estimated BEM, well inside the balance limit
  EXPECT_LT(r.stats.max_abs_qu, 0.15);
  EXPECT_LT(r.stats.max_abs_eu[0], 0.2);
  // tracking after 2 s (mean |e|, as Table I): |e1| <= 0.05, |e2| <= 0.15 rad.
  // The maxima (0.083, 0.25 rad) exceed these: the plant's Coulomb friction,
  // unknown to the physical model (configs/README.md).
  EXPECT_LT(r.stats.mean_abs_ea[0], 0.05);
  EXPECT_LT(r.stats.mean_abs_ea[1], 0.15);
  EXPECT_LT(r.stats.max_abs_ea[0], 0.1);
  EXPECT_LT(r.stats.max_abs_ea[1], 0.3);
}

TEST(LegClosedLoop, PhysicalModelEicLeavesPa2UncontrolledAndFalls) {
  const LegRun r = run("leg_eic_physical.yaml");
  // eq. (12b): no control on p_a2; the run leaves the joint range / balance within seconds
  EXPECT_TRUE(r.log.failed);
  EXPECT_LT(r.log.fail_time, 5.0);
  EXPECT_GT(r.max_abs_pa2, 0.5);
}

}  // namespace
}  // namespace peic
