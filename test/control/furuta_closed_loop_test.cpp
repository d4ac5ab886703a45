// Furuta, physical-model-based EIC (the paper's comparison row) on the MuJoCo
// plant through the sensor model, 30 s of the reference: stays up.
#include <gtest/gtest.h>

#include <cstdio>

#include "peic/experiment/closed_loop.hpp"

namespace peic {
namespace {

TEST(FurutaClosedLoop, PhysicalModelEicStaysUpAndTracks) {
  const std::string repo = PEIC_SOURCE_DIR;
  ExperimentConfig cfg = load_experiment_config(repo + "/configs/furuta_eic_physical.yaml");
  // Deterministic: no wall-clock BEM deadline (on a loaded machine preemption
  // turned it into BEM "failures" and run-to-run differences).
  cfg.controller.bem.time_budget_s = 0.0;
  auto stack = control::make_controller(cfg.controller, repo);
  sim::MujocoPlant plant = sim::make_plant(cfg.plant, repo);
  sim::SensorModel sensors(cfg.plant.sensors);
  experiment::RunOptions opt;
  opt.duration_s = cfg.run().duration_s;
  opt.rate_hz = cfg.run().rate_hz;
  opt.balance_loss_limit = cfg.run().balance_loss_limit;
  const experiment::RunLog log = experiment::run_closed_loop(plant, sensors, *stack.controller, opt);
  const experiment::ErrorStats s = experiment::error_stats(log);
  std::printf("furuta model-based EIC: |e1| %.4f +- %.4f, |e2| %.4f +- %.4f rad, max |theta2| %.4f\n",
              s.mean_abs_ea[0], s.std_abs_ea[0], s.mean_abs_eu[0], s.std_abs_eu[0], s.max_abs_qu);
  EXPECT_FALSE(log.failed) << log.fail_reason;
  EXPECT_EQ(log.steps, 12000);
  EXPECT_LT(s.max_abs_qu, 0.3);
  EXPECT_EQ(log.bem_failures, 0);
  // the controller saw quantized angles only: they are multiples of 2 pi / 4096
  const double d = 2 * M_PI / 4096;
  EXPECT_NEAR(std::remainder(log.q_meas(500, 1), d), 0.0, 1e-12);
}

}  // namespace
}  // namespace peic
