// Three-link leg on the MuJoCo plant (friction, armature, mass errors) through
// the sensor model, 200 Hz, the paper's reference theta1^d = 0.5 sin t,
// theta2^d = 0.4 sin 3t (Sec. V). Model coordinates: q3 = absolute top-link
// angle. PEIC (eqs. (23)-(25)) stays up and tracks; plain EIC (eqs. (3)-(6))
// leaves p_a2 = V_2^T q_a uncontrolled (eq. (12b)) and falls. First with the
// physical model (configs/leg_*_physical.yaml, 1 s ramp), then with S^gp
// (configs/leg_*_gp.yaml, 3 s ramp): each GP case runs the learning pipeline
// itself (collection on the physical PEIC + sum-of-sines torque, GP fit with
// the given seed) and loads the saved model as the controller would.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>

#include "peic/control/analysis.hpp"
#include "peic/experiment/closed_loop.hpp"
#include "peic/experiment/learning.hpp"
#include "peic/gp/model_file.hpp"

namespace peic {
namespace {

struct LegRun {
  experiment::RunLog log;
  experiment::ErrorStats stats;  // from t = 2 s
  double max_abs_pa2 = 0.0;      // p_a2 = V_2^T q_a, eq. (8), V from the controller's D_ua
};

const std::string kRepo = PEIC_SOURCE_DIR;

ExperimentConfig load(const std::string& config) { return load_experiment_config(kRepo + "/configs/" + config); }

LegRun run(ExperimentConfig cfg, const std::string& label) {
  const std::string& repo = kRepo;
  // No wall-clock BEM deadline here: on a loaded test machine it turns
  // preemption into BEM "failures"; the iteration cap and the limit still apply.
  cfg.controller.bem.time_budget_s = 0.0;
  auto stack = control::make_controller(cfg.controller, repo);
  sim::MujocoPlant plant = sim::make_plant(cfg.plant, repo);
  sim::SensorModel sensors(cfg.plant.sensors);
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
              label.c_str(), r.log.failed ? ("FAILED at " + std::to_string(r.log.fail_time) + " s: " + r.log.fail_reason).c_str()
                                           : "bounded",
              r.log.steps, r.log.bem_failures, r.log.saturations, s.mean_abs_ea[0], s.std_abs_ea[0], s.max_abs_ea[0],
              s.mean_abs_ea[1], s.std_abs_ea[1], s.max_abs_ea[1], s.mean_abs_eu[0], s.std_abs_eu[0], s.max_abs_qu,
              r.max_abs_pa2);
  return r;
}
LegRun run(const std::string& config) { return run(load(config), config); }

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

/// The GP model of configs/leg_peic_gp.yaml learned with this seed (once per process).
std::string learned_model(std::uint64_t seed) {
  static std::map<std::uint64_t, std::string> files;
  auto it = files.find(seed);
  if (it != files.end()) return it->second;
  const ExperimentConfig cfg = load("leg_peic_gp.yaml");
  experiment::LearnOptions lo;
  lo.seed = seed;
  const experiment::LearningReport rep = experiment::learn(cfg, kRepo, lo);
  EXPECT_FALSE(rep.collection.failed) << rep.collection.fail_reason;
  EXPECT_EQ(rep.model.input_dim(), 9);
  EXPECT_EQ(rep.model.num_outputs(), 3);
  const std::string dir = std::string(PEIC_BINARY_DIR) + "/test_output";
  std::filesystem::create_directories(dir);
  // per process: ctest runs the cases in parallel processes, each learning its own model
  const std::string file = dir + "/leg_gp_test_seed" + std::to_string(seed) + "_" + std::to_string(::getpid()) + ".gpm";
  gp::save_model(rep.model, file);
  std::printf("  seed %llu: collection %.1f s, training %.1f s (wall), N = %ld, M <= %d\n",
              static_cast<unsigned long long>(seed), rep.collect_seconds, rep.train_seconds, long(rep.train.X.rows()),
              rep.model.max_basis());
  return files[seed] = file;
}

class LegGp : public ::testing::TestWithParam<int> {};

// The bands: bounded, |e1| <= 0.05 and |e2| <= 0.15 rad throughout after 2 s,
// the top link balanced about the estimated BEM.
TEST_P(LegGp, PeicStaysUpAndTracksWithinTheBands) {
  ExperimentConfig cfg = load("leg_peic_gp.yaml");
  cfg.controller.gp_model = learned_model(GetParam());
  const LegRun r = run(cfg, "leg_peic_gp seed " + std::to_string(GetParam()));
  ASSERT_FALSE(r.log.failed) << r.log.fail_reason << " at " << r.log.fail_time;
  EXPECT_EQ(r.log.steps, 6000);
  EXPECT_EQ(r.log.saturations, 0);
  EXPECT_LT(r.stats.max_abs_ea[0], 0.05);
  EXPECT_LT(r.stats.max_abs_ea[1], 0.15);
  EXPECT_LT(r.stats.max_abs_qu, 0.15);       // top link near upright
  EXPECT_LT(r.stats.mean_abs_eu[0], 0.03);   // ... and about the estimated BEM
  // the learned model tracks better than the physical one (paper: the GP's purpose)
  const LegRun phys = run("leg_peic_physical.yaml");
  EXPECT_LT(r.stats.mean_abs_ea[0], phys.stats.mean_abs_ea[0]);
  EXPECT_LT(r.stats.mean_abs_ea[1], phys.stats.mean_abs_ea[1]);
}

INSTANTIATE_TEST_SUITE_P(Seeds, LegGp, ::testing::Values(1, 2));

// A host stall as the real-time plant meets it (the 30-minute soak's fall,
// configs/README.md "Leg: recovery from a host stall"): the controller is silent
// for 50 ms, the plant holds the last input for 3 periods and then its watchdog
// zeroes it for 7; the real-time loop's input acts 1 ms (1 substep) after the
// sample. At 12 phases of the reference period 2 pi, the GP-PEIC recovers and
// tracks again. The plain GP (decaying to its prior mean beyond the data's qdd)
// is run alongside for the record, not asserted.
TEST(LegGpStall, PeicRecoversFromA50msHostStallAtEveryPhase) {
  ExperimentConfig cfg = load("leg_peic_gp.yaml");
  cfg.controller.gp_model = learned_model(1);
  cfg.controller.bem.time_budget_s = 0.0;
  cfg.plant.run.duration_s = 14.0;  // the plant side runs the loop
  int recovered = 0, recovered_plain = 0;
  for (int i = 0; i < 12; ++i) {
    const double t0 = 4.0 + i * (2.0 * M_PI / 12.0);
    for (bool linear : {true, false}) {
      cfg.controller.gp_linear_qdd = linear;
      auto stack = control::make_controller(cfg.controller, kRepo);
      sim::MujocoPlant plant = sim::make_plant(cfg.plant, kRepo);
      sim::SensorModel sensors(cfg.plant.sensors);
      experiment::RunOptions opt = experiment::run_options(cfg);
      opt.input_delay_substeps = 1;
      opt.outages.push_back({t0, 3, 7});
      const experiment::RunLog log = experiment::run_closed_loop(plant, sensors, *stack.controller, opt);
      if (!linear) {
        recovered_plain += !log.failed;
        continue;
      }
      EXPECT_FALSE(log.failed) << "stall at t = " << t0 << " s: " << log.fail_reason << " at " << log.fail_time;
      if (log.failed) continue;
      ++recovered;
      // tracking again within 2 s of the stall, as before it
      const experiment::ErrorStats after = experiment::error_stats(log, t0 + 2.0);
      EXPECT_LT(after.max_abs_ea[0], 0.05) << "stall at t = " << t0;
      EXPECT_LT(after.max_abs_ea[1], 0.15) << "stall at t = " << t0;
      EXPECT_LT(after.max_abs_qu, 0.15) << "stall at t = " << t0;
    }
  }
  std::printf("50 ms stall, input 1 ms after the sample: recovered %d of 12 (linear in qdd beyond the data), "
              "%d of 12 (plain GP)\n", recovered, recovered_plain);
}

// Fig. 4(c)/(e): plain EIC with the same S^gp leaves p_a2 uncontrolled and leaves the range.
TEST(LegGpEic, PlainEicWithTheLearnedModelFalls) {
  ExperimentConfig cfg = load("leg_eic_gp.yaml");
  cfg.controller.gp_model = learned_model(1);
  const LegRun r = run(cfg, "leg_eic_gp seed 1");
  EXPECT_TRUE(r.log.failed);
  EXPECT_LT(r.log.fail_time, 5.0);
  EXPECT_GT(r.max_abs_pa2, 0.3);
}

}  // namespace
}  // namespace peic
