// peic_model_info: exit codes and messages on good and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "temp_dir.hpp"

namespace {

const std::string kBinary = std::string(PEIC_BINARY_DIR) + "/apps/peic_model_info";
const std::string kModels = std::string(PEIC_SOURCE_DIR) + "/models/";

struct Result {
  int exit_code;
  std::string out, err;
};

Result run(const std::string& args) {
  const peic::test::ScopedTempDir dir("peic_model_info_test");  // cases run as parallel processes
  const std::string out = (dir / "stdout").string();
  const std::string err = (dir / "stderr").string();
  const int status = std::system((kBinary + " " + args + " >" + out + " 2>" + err).c_str());
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

int count_lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

TEST(ModelInfo, BinaryExists) { ASSERT_TRUE(std::filesystem::exists(kBinary)) << kBinary; }

TEST(ModelInfo, Help) {
  const Result r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("usage: peic_model_info"), std::string::npos);
}

TEST(ModelInfo, FurutaCatalogJsonAndMjcfCheck) {
  const Result r = run("--urdf " + kModels + "furuta/furuta.urdf --mjcf " + kModels +
                       "furuta/furuta.xml --motor furuta-catalog --q 0,0 --qd 0,0");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);  // throws on malformed JSON
  EXPECT_EQ(j.at("robot"), "furuta");
  EXPECT_EQ(j.at("mjcf").at("matches_urdf"), true) << r.out;
  EXPECT_NEAR(j.at("D").at(0).at(0).get<double>(), 0.07775, 1e-5) << r.out;
}

TEST(ModelInfo, LegWithExplicitJoints) {
  const Result r =
      run("--urdf " + kModels + "leg/leg.urdf --mjcf " + kModels + "leg/leg.xml --actuated yaw,hip --unactuated top");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("model").at("unactuated"), nlohmann::json::array({"top"})) << r.out;
}

TEST(ModelInfo, CartPoleWithAPrismaticJoint) {
  const std::string dir = std::string(PEIC_SOURCE_DIR) + "/test/data/robots/cartpole/";
  const Result r = run("--urdf " + dir + "cartpole.urdf --mjcf " + dir + "cartpole.xml --q 0.1,0.2 --qd 0.5,1");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("chain").at(0).at("type"), "prismatic") << r.out;
  EXPECT_EQ(j.at("chain").at(1).at("type"), "revolute") << r.out;
  EXPECT_EQ(j.at("mjcf").at("matches_urdf"), true) << r.out;
  // D11 = cart + pole mass, independent of where the cart is
  EXPECT_NEAR(j.at("D").at(0).at(0).get<double>(), 0.95, 1e-12) << r.out;
}

// A robot file: its joints, map and drives, its MJCF checked, and its nominal models at the same state.
TEST(ModelInfo, PendubotFromItsRobotFile) {
  const std::string dir = std::string(PEIC_SOURCE_DIR) + "/test/data/robots/pendubot/";
  const Result r = run("--robot " + dir + "robot.yaml --q 0.1,0.05");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("model").at("actuated"), nlohmann::json::array({"shoulder"})) << r.out;
  EXPECT_EQ(j.at("model").at("joint_from_model").at(1), nlohmann::json::array({-1.0, 1.0})) << r.out;
  EXPECT_EQ(j.at("mjcf").at("matches_urdf"), true) << r.out;
  EXPECT_EQ(j.at("nominal_models").at("rough").at("name"), "pendubot-rough") << r.out;
  // q2 is link 2's absolute angle: D22 is link 2's inertia about the elbow, whatever the shoulder
  EXPECT_NEAR(j.at("D").at(1).at(1).get<double>(), 0.002 + 0.15 * 0.2 * 0.2, 1e-12) << r.out;
  // the rough model: 0.2 kg at 0.2 m, I = 0.002
  EXPECT_NEAR(j.at("nominal_models").at("rough").at("D").at(1).at(1).get<double>(), 0.002 + 0.2 * 0.2 * 0.2, 1e-12);
}

TEST(ModelInfo, UsageErrorsExitWithTwoAndOneLine) {
  for (const std::string& args : {std::string(""), std::string("--bogus 1"), std::string("--urdf"),
                                 "--urdf " + kModels + "leg/leg.urdf --q 1,x",
                                 "--urdf " + kModels + "leg/leg.urdf --q 1,2",
                                 "--urdf " + kModels + "leg/leg.urdf --motor diesel",
                                 "--urdf " + kModels + "leg/leg.urdf --actuated yaw,hip",
                                 "--urdf " + kModels + "leg/leg.urdf --robot x.yaml",
                                 std::string("--robot x.yaml --motor furuta-catalog")}) {
    const Result r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << args << ": " << r.err;
    EXPECT_EQ(r.err.rfind("peic_model_info: ", 0), 0u) << r.err;
  }
}

TEST(ModelInfo, FileAndModelErrorsExitWithOneAndNameTheFile) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "peic_model_info_test";
  std::filesystem::create_directories(dir);
  const std::string bad = (dir / "bad.urdf").string();
  std::ofstream(bad) << "<robot name='x'><link";
  const std::string leg = kModels + "leg/leg.urdf";
  struct Case {
    std::string args, file, problem;
  };
  const std::vector<Case> cases = {
      {"--urdf /no/such/file.urdf", "/no/such/file.urdf", "cannot open"},
      {"--urdf " + bad, bad, "malformed URDF"},
      {"--urdf " + leg + " --actuated yaw,knee --unactuated top", leg, "joint 'knee' not found"},
      {"--urdf " + leg + " --mjcf " + kModels + "furuta/furuta.xml", kModels + "furuta/furuta.xml", "does not match"},
      {"--urdf " + leg + " --mjcf /no/plant.xml", "/no/plant.xml", "cannot open"},
  };
  for (const Case& c : cases) {
    const Result r = run(c.args);
    EXPECT_EQ(r.exit_code, 1) << c.args << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.file), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.problem), std::string::npos) << r.err;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
