// The experiment-config loader: the shipped configs load; an unknown key, a
// missing field and a wrong type each throw peic::FileError naming file and key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "peic/experiment/config.hpp"
#include "peic/core/error.hpp"

namespace peic {
namespace {

const std::string kDir = PEIC_SOURCE_DIR "/configs/";

TEST(Config, FurutaPhysicalLoads) {
  const ExperimentConfig c = load_experiment_config(kDir + "furuta_eic_physical.yaml");
  EXPECT_EQ(c.run().robot, "furuta");
  EXPECT_EQ(c.controller.law, control::ControlLaw::kEic);
  EXPECT_EQ(c.controller.model, ControllerModelKind::kPhysical);
  EXPECT_DOUBLE_EQ(c.run().rate_hz, 400);
  ASSERT_EQ(c.controller.gains.kp2.size(), 1u);
  EXPECT_DOUBLE_EQ(c.controller.gains.kp2[0](0.1), 1050);  // 1000 + 500 * 0.1
  VecNd q, qd, qdd;
  c.controller.trajectory.eval(4.0, q, qd, qdd);  // after the 3 s ramp: the paper's reference itself
  EXPECT_NEAR(q[0], 0.5 * std::sin(4.0) + 0.3 * std::sin(6.0), 1e-15);
}

TEST(Config, LegPeicLoadsWithBroadcastGains) {
  const ExperimentConfig c = load_experiment_config(kDir + "leg_peic_physical.yaml");
  EXPECT_EQ(c.controller.law, control::ControlLaw::kPeic);
  EXPECT_EQ(c.controller.balance_coords, std::vector<int>{1});
  EXPECT_EQ(c.controller.gains.kp1.size(), 2u);
  EXPECT_EQ(c.controller.gains.kp2.size(), 1u);
  EXPECT_DOUBLE_EQ(c.controller.trajectory.ramp(), 1.0);  // reference_ramp_s
  EXPECT_DOUBLE_EQ(c.controller.controller_config().reference.ramp(), 1.0);
  // Table I: the model-based row ramps in as the GP rows do
  EXPECT_DOUBLE_EQ(load_experiment_config(kDir + "furuta_eic_physical.yaml").controller.trajectory.ramp(), 3.0);
}

std::string variant(const std::string& from, const std::string& to) {
  std::ifstream in(kDir + "furuta_eic_physical.yaml");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  s.replace(p, from.size(), to);
  // one file per process and call: ctest runs the cases of this file in parallel processes
  static int calls = 0;
  const std::string path = std::string(PEIC_BINARY_DIR) + "/config_test_variant_" + std::to_string(::getpid()) + "_" +
                           std::to_string(++calls) + ".yaml";
  std::ofstream(path) << s;
  return path;
}

void expect_error(const std::string& path, const std::string& key) {
  try {
    load_experiment_config(path);
    FAIL() << "no error for " << key;
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

TEST(Config, UnknownKeyMissingFieldWrongType) {
  expect_error(variant("rate_hz: 400", "rate_hz: 400\nrate_khz: 1"), "rate_khz");
  expect_error(variant("rate_hz: 400", ""), "rate_hz");
  expect_error(variant("rate_hz: 400", "rate_hz: fast"), "rate_hz");
  expect_error(variant("kd2: {k0: 100", "kd2: {kx: 1, k0: 100"), "controller.gains.kd2.kx");
  expect_error(variant("law: eic", "law: pid"), "controller.law");
  expect_error("/nonexistent/x.yaml", "cannot open");
}

// law: lqr takes its weights (controller.lqr), not EIC gains; the shipped LQR file loads.
TEST(Config, LqrWeights) {
  expect_error(variant("law: eic", "law: lqr"), "controller.gains: law lqr takes controller.lqr");
  const ExperimentConfig c = load_experiment_config(kDir + "furuta_lqr_physical.yaml");
  EXPECT_EQ(c.controller.law, control::ControlLaw::kLqr);
  EXPECT_EQ(c.controller.lqr_q.size(), 4);
  EXPECT_EQ(c.controller.lqr_r.size(), 1);
  std::ifstream in(kDir + "furuta_lqr_physical.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = text;
    const auto p = s.find(from);
    EXPECT_NE(p, std::string::npos) << from;
    s.replace(p, from.size(), to);
    const std::string path = std::string(PEIC_BINARY_DIR) + "/config_test_lqr_" + std::to_string(::getpid()) + ".yaml";
    std::ofstream(path) << s;
    return path;
  };
  expect_error(with("q: [", "q: [1, "), "controller.lqr.q");
  expect_error(with("r: [", "r: [-1, "), "controller.lqr.r");
  expect_error(with("lqr:", "lqz:"), "controller.lqz");
}

TEST(Config, GpQddBeyondData) {
  EXPECT_TRUE(load_experiment_config(kDir + "leg_peic_gp.yaml").controller.gp_linear_qdd);  // the default
  EXPECT_FALSE(load_experiment_config(variant("law: eic", "law: eic\n  gp_qdd_beyond_data: decay")).controller.gp_linear_qdd);
  EXPECT_TRUE(load_experiment_config(variant("law: eic", "law: eic\n  gp_qdd_beyond_data: linear")).controller.gp_linear_qdd);
  expect_error(variant("law: eic", "law: eic\n  gp_qdd_beyond_data: clamp"), "controller.gp_qdd_beyond_data");
}

TEST(Config, BemDerivativeAndFilter) {
  const ExperimentConfig c = load_experiment_config(variant("derivative: neglect}", "derivative: reference, filter_hz: 20}"));
  EXPECT_EQ(c.controller.bem_derivative, control::BemDerivative::kReference);
  EXPECT_EQ(c.controller.controller_config().bem_filter_hz, 20.0);
  expect_error(variant("derivative: neglect}", "derivative: exact}"), "controller.bem.derivative");
  expect_error(variant("derivative: neglect}", "derivative: neglect, filter_hz: 200}"), "controller.bem.filter_hz");
  expect_error(variant("derivative: neglect}", "derivative: neglect, filter_hz: -1}"), "controller.bem.filter_hz");
}

TEST(Config, BemDerivativeImplicit) {
  const ExperimentConfig c = load_experiment_config(variant("derivative: neglect}", "derivative: implicit}"));
  EXPECT_EQ(c.controller.bem_derivative, control::BemDerivative::kImplicit);
  EXPECT_EQ(c.controller.controller_config().bem_derivative, control::BemDerivative::kImplicit);
  const std::string bad = variant("derivative: neglect}", "derivative: implicitly}");
  try {
    load_experiment_config(bad);
    FAIL() << "no error for derivative: implicitly";
  } catch (const FileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(bad), std::string::npos) << what;
    EXPECT_NE(what.find("controller.bem.derivative"), std::string::npos) << what;
    EXPECT_NE(what.find("neglect, filtered, reference or implicit"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace peic
