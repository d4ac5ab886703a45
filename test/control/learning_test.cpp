// The learning pipeline's held-out validation (experiment/learning.hpp): the
// split into contiguous training and held-out blocks, the validation section of
// a config, and learn() accepting a good fit, refitting a channel beyond its
// bound and refusing a fit that stays beyond it or has too few held-out blocks.
// The learn() cases run a short Furuta collection (20 s) and a small GP (seconds,
// deterministic).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>
#include <string>

#include "peic/core/error.hpp"
#include "peic/experiment/config.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/experiment/learning.hpp"
#include "peic/gp/model_file.hpp"

namespace peic {
namespace {

const std::string kRepo = PEIC_SOURCE_DIR;

// ---- the split ----------------------------------------------------------------

Eigen::VectorXd times(int rows, double t0, double rate) {
  Eigen::VectorXd t(rows);
  for (int r = 0; r < rows; ++r) t[r] = t0 + r / rate;
  return t;
}

TEST(HoldoutSplit, DisjointBlocksWithGuardsCoverEveryRow) {
  const Eigen::VectorXd t = times(12000, 0.3, 400.0);  // 30 s at 400 Hz
  const double block = 1.0, guard = 0.1;
  const int every = 5;
  const experiment::HoldoutSplit sp = experiment::holdout_split(t, block, every, guard);

  // every row is in exactly one of train, validation, guard
  std::set<int> tr(sp.train.begin(), sp.train.end()), va(sp.validation.begin(), sp.validation.end());
  EXPECT_EQ(tr.size(), sp.train.size());
  EXPECT_EQ(va.size(), sp.validation.size());
  for (int r : sp.train) EXPECT_EQ(va.count(r), 0u) << r;
  EXPECT_EQ(int(sp.train.size() + sp.validation.size()) + sp.guard_rows, 12000);
  EXPECT_TRUE(std::is_sorted(sp.train.begin(), sp.train.end()));
  EXPECT_TRUE(std::is_sorted(sp.validation.begin(), sp.validation.end()));

  // held out: exactly the rows of blocks 4, 9, 14, ... (t - t_0 in [4, 5), [9, 10), ...)
  for (int r = 0; r < 12000; ++r) {
    const double s = (t[r] - t[0]) / block;
    const long b = long(std::floor(s + 1e-9));
    EXPECT_EQ(va.count(r) == 1, b % every == every - 1) << "row " << r << ", t - t0 = " << t[r] - t[0];
  }
  // 6 blocks of 400 rows in 30 s
  EXPECT_EQ(sp.validation.size(), 6u * 400u);
  EXPECT_EQ(sp.blocks, 6);
  // no training row within the guard of a held-out row; the guard rows are exactly those
  int guard_rows = 0;
  for (int r = 0; r < 12000; ++r) {
    if (va.count(r)) continue;
    double d = std::numeric_limits<double>::infinity();
    for (int v : sp.validation) d = std::min(d, std::abs(t[r] - t[v]));
    if (tr.count(r)) EXPECT_GT(d, guard) << "training row " << r << " is " << d << " s from a held-out row";
    else {
      EXPECT_LE(d, guard + 1e-9) << "row " << r << " in neither set but " << d << " s from a held-out row";
      ++guard_rows;
    }
  }
  EXPECT_EQ(guard_rows, sp.guard_rows);
  // 40 guard rows (0.1 s) on each side of the 5 inner blocks, one side of the last
  EXPECT_EQ(sp.guard_rows, 11 * 40);
  EXPECT_EQ(sp.train.front(), 0);  // the first block is trained on
}

TEST(HoldoutSplit, NoGuardAndAShortRecord) {
  const Eigen::VectorXd t = times(100, 0.0, 10.0);  // 10 s at 10 Hz
  const experiment::HoldoutSplit sp = experiment::holdout_split(t, 2.0, 2, 0.0);
  EXPECT_EQ(sp.guard_rows, 0);
  ASSERT_EQ(sp.validation.size(), 40u);  // blocks 1 and 3: [2, 4) and [6, 8)
  EXPECT_EQ(sp.validation.front(), 20);
  EXPECT_EQ(sp.validation.back(), 79);
  EXPECT_EQ(sp.train.size(), 60u);
  EXPECT_EQ(sp.blocks, 2);
  // a record shorter than one block holds nothing out
  const experiment::HoldoutSplit none = experiment::holdout_split(times(5, 0.0, 10.0), 1.0, 5, 0.1);
  EXPECT_TRUE(none.validation.empty());
  EXPECT_EQ(none.blocks, 0);
}

TEST(HoldoutSplit, RefusesBadArguments) {
  const Eigen::VectorXd t = times(100, 0.0, 10.0);
  EXPECT_THROW(experiment::holdout_split(t, 0.0, 5, 0.1), Error);
  EXPECT_THROW(experiment::holdout_split(t, 1.0, 1, 0.1), Error);
  EXPECT_THROW(experiment::holdout_split(t, 1.0, 5, -0.1), Error);
  Eigen::VectorXd bad = t;
  bad[50] = bad[49];
  EXPECT_THROW(experiment::holdout_split(bad, 1.0, 5, 0.1), Error);
}

// ---- the config -----------------------------------------------------------------

std::string config_variant(const std::string& from, const std::string& to) {
  std::ifstream in(kRepo + "/configs/furuta_eic_gp_n1.yaml");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) s.replace(p, from.size(), to);
  static int calls = 0;  // one file per process and call (ctest runs cases in parallel processes)
  const std::string path = std::string(PEIC_BINARY_DIR) + "/learning_test_config_" + std::to_string(::getpid()) + "_" +
                           std::to_string(++calls) + ".yaml";
  std::ofstream(path) << s;
  return path;
}

const char* kValidationLine = "  validation:";

TEST(ValidationConfig, ShippedConfigsAndDefaults) {
  const ExperimentConfig f = load_experiment_config(kRepo + "/configs/furuta_eic_gp_n1.yaml");
  const ValidationConfig& v = f.excitation.validation;
  EXPECT_DOUBLE_EQ(v.block_s, 1.0);
  EXPECT_EQ(v.every, 5);
  EXPECT_GE(v.attempts, 1);
  const Eigen::VectorXd b = experiment::validation_bounds(f, {});
  ASSERT_EQ(b.size(), 2);
  for (int c = 0; c < 2; ++c) EXPECT_GT(b[c], 0.0);
  // a bound given on the command line replaces the config's, one value for every channel
  EXPECT_EQ(experiment::validation_bounds(f, {0.5}), Eigen::Vector2d(0.5, 0.5));
  EXPECT_EQ(experiment::validation_bounds(f, {0.1, 0.7}), Eigen::Vector2d(0.1, 0.7));
  EXPECT_THROW(experiment::validation_bounds(f, {0.1, 0.2, 0.3}), Error);
  EXPECT_THROW(experiment::validation_bounds(f, {-0.1}), Error);
  EXPECT_THROW(experiment::validation_bounds(f, {std::numeric_limits<double>::infinity()}), Error);
  // without a validation section: the documented defaults
  const ExperimentConfig d = load_experiment_config(config_variant(kValidationLine, "  # validation:"));
  EXPECT_DOUBLE_EQ(d.excitation.validation.block_s, 1.0);
  EXPECT_EQ(d.excitation.validation.every, 5);
  EXPECT_EQ(d.excitation.validation.attempts, 3);
  EXPECT_EQ(experiment::validation_bounds(d, {}), Eigen::Vector2d::Constant(kDefaultMaxValidationError));
}

void expect_file_error(const std::string& path, const std::string& key) {
  try {
    load_experiment_config(path);
    FAIL() << "no error for " << key;
  } catch (const FileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(key), std::string::npos) << what;
  }
}

TEST(ValidationConfig, BadValuesNameTheKey) {
  const std::string line = kValidationLine;
  expect_file_error(config_variant(line, line + " {every: 1, block_s: 1.0} #"), "excitation.validation.every");
  expect_file_error(config_variant(line, line + " {block_s: 0} #"), "excitation.validation.block_s");
  expect_file_error(config_variant(line, line + " {attempts: 0} #"), "excitation.validation.attempts");
  expect_file_error(config_variant(line, line + " {max_error: -0.1} #"), "excitation.validation.max_error");
  expect_file_error(config_variant(line, line + " {max_error: [0.1, 0.2, 0.3]} #"), "excitation.validation.max_error");
  expect_file_error(config_variant(line, line + " {max_error: .nan} #"), "excitation.validation.max_error");
  expect_file_error(config_variant(line, line + " {bound: 0.1} #"), "excitation.validation.bound");
}

// ---- learn() ----------------------------------------------------------------------

/// The Furuta S^n1 config, shortened: `seconds` of collection, a small GP.
ExperimentConfig short_config(double seconds = 20.0) {
  ExperimentConfig cfg = load_experiment_config(kRepo + "/configs/furuta_eic_gp_n1.yaml");
  cfg.excitation.duration_s = seconds;
  cfg.excitation.max_points = 400;
  cfg.excitation.num_basis = 40;
  cfg.excitation.restarts = 1;
  cfg.excitation.max_iterations = 40;
  return cfg;
}

TEST(LearnValidation, AGoodFitPassesAndIsTheModelValidated) {
  const ExperimentConfig cfg = short_config();
  experiment::LearnOptions lo;
  const experiment::LearningReport rep = experiment::learn(cfg, kRepo, lo);
  const experiment::ValidationReport& v = rep.validation_report;
  ASSERT_TRUE(v.accepted);
  // [4, 5), [9, 10), [14, 15) s after the first usable row, and [19, 19.9) up to the last
  EXPECT_EQ(v.blocks, 4);
  EXPECT_GT(v.validation_rows, 3 * 400);
  EXPECT_LT(v.validation_rows, 4 * 400);
  EXPECT_EQ(v.validation_rows, int(rep.validation.t.size()));
  EXPECT_EQ(v.train_rows + v.validation_rows + v.guard_rows, int(rep.data.X.rows()));
  EXPECT_EQ(v.bound, experiment::validation_bounds(cfg, {}));
  // the model returned is the one validated: its held-out error is the reported one
  const Eigen::VectorXd e = experiment::rms_error(rep.model, rep.validation);
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(v.attempts[c], 1) << c;
    EXPECT_NEAR(v.error[c], e[c] / v.target_rms[c], 1e-12) << c;
    EXPECT_LE(v.error[c], v.bound[c]) << c;
    EXPECT_GT(v.error[c], 0.0) << c;
  }
  // no training row is held out
  std::set<double> held(rep.validation.t.data(), rep.validation.t.data() + rep.validation.t.size());
  for (Eigen::Index r = 0; r < rep.train.t.size(); ++r) EXPECT_EQ(held.count(rep.train.t[r]), 0u) << rep.train.t[r];
}

TEST(LearnLocalExperts, ExpertsShareTheValidatedHyperparametersAndAreValidated) {
  ExperimentConfig cfg = short_config();
  cfg.excitation.experts = 3;
  cfg.excitation.active_experts = 2;
  cfg.excitation.num_basis = 20;
  experiment::LearnOptions lo;
  const experiment::LearningReport rep = experiment::learn(cfg, kRepo, lo);
  ASSERT_TRUE(rep.local);
  const gp::LocalGpModel& m = *rep.local;
  EXPECT_EQ(m.num_experts(), 3);
  EXPECT_EQ(m.active_experts(), 2);
  // the gate sees (q, qd), not qdd
  for (int i = 0; i < 4; ++i) EXPECT_GT(m.gate_scale()[i], 0.0) << i;
  for (int i = 4; i < 6; ++i) EXPECT_EQ(m.gate_scale()[i], 0.0) << i;
  for (const gp::GpModel& e : m.experts())
    for (int c = 0; c < 2; ++c) {
      // the same, up to the rounding of the fit's normalized units and back
      EXPECT_TRUE(e.hyper(c).lengthscales.isApprox(rep.model.hyper(c).lengthscales, 1e-12)) << c;
      EXPECT_NEAR(e.hyper(c).noise_var, rep.model.hyper(c).noise_var, 1e-12 * rep.model.hyper(c).noise_var) << c;
      EXPECT_LE(e.num_basis(c), 20);
      EXPECT_EQ(e.channel(c).sqrt_w[5], 0.0);  // qdd_u masked, as in the single GP
    }
  const Eigen::VectorXd err = experiment::rms_error(m, rep.validation);
  for (int c = 0; c < 2; ++c) {
    EXPECT_NEAR(rep.local_validation_error[c], err[c] / rep.validation_report.target_rms[c], 1e-12) << c;
    EXPECT_LE(rep.local_validation_error[c], rep.validation_report.bound[c]) << c;
  }
  // the controller loads the file as local experts (make_controller, as peic_controller)
  const std::string file = std::string(PEIC_BINARY_DIR) + "/learning_test_local_" + std::to_string(::getpid()) + ".gpm";
  gp::save_model(m, file);
  control::ControllerSetup setup = cfg.controller;
  setup.gp_model = file;
  const control::ControllerStack stack = control::make_controller(setup, kRepo);
  std::remove(file.c_str());
  EXPECT_TRUE(stack.local_gp);
  EXPECT_FALSE(stack.gp);
  control::SensorReading reading;
  reading.q = VecNd::Zero(2);
  reading.qd = VecNd::Zero(2);
  control::Command cmd;
  stack.controller->step(reading, 0.0, cmd);
  EXPECT_TRUE(cmd.u.allFinite());
  // refit: the same rows and hyperparameters, another M
  const gp::GpModel r = experiment::refit(rep, cfg, 30);
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(r.num_basis(c), 30);
    EXPECT_TRUE(r.hyper(c).lengthscales.isApprox(rep.model.hyper(c).lengthscales, 1e-12));
  }
}

TEST(LearnLocalExperts, BadValuesNameTheKey) {
  const std::string line = kValidationLine;
  expect_file_error(config_variant(line, "  experts: 0\n" + line), "excitation.experts");
  expect_file_error(config_variant(line, "  experts: 4\n  active_experts: 0\n" + line), "excitation.active_experts");
  expect_file_error(config_variant(line, "  experts: 40\n  active_experts: 9\n" + line), "excitation.active_experts");
}

experiment::FitRefused refused(const ExperimentConfig& cfg, const experiment::LearnOptions& lo) {
  try {
    experiment::learn(cfg, kRepo, lo);
  } catch (const experiment::FitRefused& e) {
    return e;
  }
  ADD_FAILURE() << "the fit was accepted";
  return experiment::FitRefused("", {});
}

TEST(LearnValidation, BoundZeroIsRefusedAfterEveryAttempt) {
  experiment::LearnOptions lo;
  lo.max_validation_error = {0.0};
  lo.attempts = 2;
  const experiment::FitRefused e = refused(short_config(), lo);
  const experiment::ValidationReport& v = e.report();
  EXPECT_FALSE(v.accepted);
  ASSERT_EQ(v.attempt_errors.size(), 2u);
  const std::string what = e.what();
  for (const char* name : {"He_a0", "He_u0"})
    EXPECT_NE(what.find(std::string(name) + ": the RMS error of its GP on the " + std::to_string(v.validation_rows) +
                        " held-out rows (1 s of every 5 s, never trained on)"),
              std::string::npos)
        << what;
  EXPECT_NE(what.find("beyond the bound 0,"), std::string::npos) << what;
  EXPECT_NE(what.find("after 2 fits"), std::string::npos) << what;
  EXPECT_NE(what.find("excitation.validation.max_error"), std::string::npos) << what;
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(v.attempts[c], 2);
    // the second fit is another fit (other seed, one more restart), the best one is reported
    EXPECT_NE(v.attempt_errors[0][c], v.attempt_errors[1][c]) << c;
    EXPECT_EQ(v.error[c], std::min(v.attempt_errors[0][c], v.attempt_errors[1][c])) << c;
  }
}

TEST(LearnValidation, OnlyTheChannelBeyondItsBoundIsRefitAndNamed) {
  experiment::LearnOptions lo;
  lo.max_validation_error = {1e9, 0.0};  // He_a0 passes, He_u0 cannot
  lo.attempts = 3;
  const experiment::FitRefused e = refused(short_config(), lo);
  const experiment::ValidationReport& v = e.report();
  EXPECT_EQ(v.attempts[0], 1);
  EXPECT_EQ(v.attempts[1], 3);
  ASSERT_EQ(v.attempt_errors.size(), 3u);
  EXPECT_TRUE(std::isnan(v.attempt_errors[1][0]));  // not refit
  const std::string what = e.what();
  EXPECT_EQ(what.find("He_a0"), std::string::npos) << what;
  EXPECT_EQ(what.rfind("channel He_u0: the RMS error", 0), 0u) << what;
}

TEST(LearnValidation, ARefitWithinTheBoundIsAccepted) {
  // the errors of three fits of each channel (bound 0: every fit is tried) ...
  const ExperimentConfig cfg = short_config();
  experiment::LearnOptions lo;
  lo.max_validation_error = {0.0};
  lo.attempts = 3;
  const experiment::ValidationReport all = refused(cfg, lo).report();
  ASSERT_EQ(all.attempt_errors.size(), 3u);
  // ... then a bound only a later fit of He_a0 meets: that fit is the one kept
  const Eigen::VectorXd& e = all.attempt_errors[0];
  int later = all.attempt_errors[1][0] <= all.attempt_errors[2][0] ? 1 : 2;
  const double b = all.attempt_errors[later][0];
  if (!(b < e[0])) GTEST_SKIP() << "no later fit of He_a0 is better than the first (" << e[0] << ")";
  lo.max_validation_error = {b, 1e9};
  const experiment::LearningReport rep = experiment::learn(cfg, kRepo, lo);
  const experiment::ValidationReport& v = rep.validation_report;
  ASSERT_TRUE(v.accepted);
  EXPECT_EQ(v.attempts[0], later + 1);
  EXPECT_EQ(v.attempts[1], 1);
  EXPECT_EQ(v.error[0], b);
  EXPECT_EQ(v.seed[0], 1 + experiment::kRefitSeedStride * std::uint64_t(later));
  EXPECT_NEAR(experiment::rms_error(rep.model, rep.validation)[0] / v.target_rms[0], b, 1e-12);
}

TEST(LearnValidation, TooFewHeldOutBlocksAreRefusedWithoutAFit) {
  // 12 s of collection: 2 held-out blocks, fewer than the 4 a validation needs
  const ExperimentConfig cfg = short_config(12.0);
  experiment::LearnOptions lo;
  const experiment::FitRefused e = refused(cfg, lo);
  EXPECT_EQ(e.report().blocks, 2);
  EXPECT_EQ(e.report().min_blocks, experiment::kMinValidationBlocks);
  EXPECT_TRUE(e.report().attempt_errors.empty());  // no fit
  EXPECT_EQ(e.report().attempts, Eigen::Vector2i::Zero());
  const std::string what = e.what();
  EXPECT_NE(what.find("hold out only 2 blocks of 1 s"), std::string::npos) << what;
  EXPECT_NE(what.find("needs at least 4"), std::string::npos) << what;
  EXPECT_NE(what.find("Collect at least 20 s"), std::string::npos) << what;
  // the same data with 2 blocks allowed: fitted and validated
  lo.min_validation_blocks = 2;
  const experiment::LearningReport rep = experiment::learn(cfg, kRepo, lo);
  EXPECT_TRUE(rep.validation_report.accepted);
  EXPECT_EQ(rep.validation_report.blocks, 2);
  lo.min_validation_blocks = 0;
  EXPECT_THROW(experiment::learn(cfg, kRepo, lo), Error);
}

}  // namespace
}  // namespace peic
