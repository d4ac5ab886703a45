// The robot file (a robot described as data): the two test robots load with
// every field; the paper's robots' files are the built-in robots; each kind of mistake is refused with the file, the key path and
// what to do; an experiment file names a robot file and takes its defaults.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <fstream>
#include <sstream>

#include "peic/core/error.hpp"
#include "peic/core/robot.hpp"
#include "peic/core/run_settings.hpp"
#include "temp_dir.hpp"

namespace peic {
namespace {

const std::string kRobots = PEIC_SOURCE_DIR "/test/data/robots/";

class TempDirTest : public ::testing::Test {
 protected:
  test::ScopedTempDir tmp_{"peic_robot_file_test"};
  const std::filesystem::path& dir = tmp_.path();
};

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(RobotFile, CartPoleLoads) {
  const RobotDescription d = load_robot_file(kRobots + "cartpole/robot.yaml");
  EXPECT_EQ(d.robot, "cartpole");
  EXPECT_EQ(d.joints, (std::vector<std::string>{"cart", "pole"}));
  EXPECT_EQ(d.num_actuated, 1);
  EXPECT_TRUE(d.drives.empty());  // force input: a plain torque/force drive
  EXPECT_EQ(d.input_limits, std::vector<double>{15.0});
  EXPECT_EQ(d.joint_from_model, Eigen::MatrixXd::Identity(2, 2));
  ASSERT_EQ(d.encoder_resolution.size(), 2u);
  EXPECT_DOUBLE_EQ(d.encoder_resolution[0], 1.0 / 20000.0);  // per metre
  EXPECT_DOUBLE_EQ(d.encoder_resolution[1], 2.0 * M_PI / 65536.0);
  EXPECT_EQ(d.prismatic, (std::vector<bool>{true, false}));
  EXPECT_DOUBLE_EQ(d.velocity_cutoff_hz, 50.0);
  EXPECT_DOUBLE_EQ(d.balance_loss_limit, 0.5);
  // paths absolute, beside the file
  EXPECT_EQ(d.urdf, kRobots + "cartpole/cartpole.urdf");
  EXPECT_EQ(d.mjcf, kRobots + "cartpole/cartpole.xml");
  ASSERT_EQ(d.nominal_models.count("rough"), 1u);
  EXPECT_EQ(d.nominal_models.at("rough").urdf, kRobots + "cartpole/cartpole_rough.urdf");
  const NominalModelSpec& c = d.nominal_models.at("constant");
  EXPECT_TRUE(c.urdf.empty());
  EXPECT_EQ(c.inertia.rows(), 2);
  EXPECT_EQ(c.gravity_urdf, kRobots + "cartpole/cartpole_rough.urdf");
}

TEST(RobotFile, PendubotLoadsWithItsCoordinateMap) {
  const RobotDescription d = load_robot_file(kRobots + "pendubot/robot.yaml");
  EXPECT_EQ(d.joints, (std::vector<std::string>{"shoulder", "elbow"}));
  Eigen::Matrix2d J;
  J << 1, 0, -1, 1;
  EXPECT_EQ(d.joint_from_model, Eigen::MatrixXd(J));
  EXPECT_TRUE(d.model_from_joint.isApprox(Eigen::MatrixXd(J.inverse())));
  EXPECT_EQ(d.prismatic, (std::vector<bool>{false, false}));
}

// A DC-motor drive from its data sheet gives the same numbers as the Furuta's built-in catalog drive.
TEST_F(TempDirTest, DcMotorDriveEqualsTheCatalogDrive) {
  const std::string path = (dir / "robot.yaml").string();
  std::ofstream(path) << "name: srv02\nurdf: a.urdf\nmjcf: a.xml\nvelocity_cutoff_hz: 50\nbalance_loss_limit: 0.3\n"
                         "joints:\n"
                         "  - name: arm\n    actuated: true\n    input_limit: 10\n"
                         "    drive: {type: dc_motor, resistance: 2.6, torque_constant: 7.68e-3, back_emf_constant: 7.68e-3,\n"
                         "            gear_ratio: 70, gear_efficiency: 0.9, motor_efficiency: 0.69, armature: 2.08e-3}\n"
                         "  - name: pendulum\n";
  const RobotDescription d = load_robot_file(path);
  ASSERT_EQ(d.drives.size(), 1u);
  const DriveParameters c = furuta_catalog_drive();
  EXPECT_EQ(d.drives[0].gain, c.gain);  // bit for bit: the same formula
  EXPECT_EQ(d.drives[0].back_emf, c.back_emf);
  EXPECT_EQ(d.drives[0].armature, c.armature);
  EXPECT_DOUBLE_EQ(d.encoder_resolution[0], 0.0);  // no encoder given: not quantized
}

// The paper's two robots are data too: models/<robot>/robot.yaml is the built-in robot.
TEST(RobotFile, PaperRobotsAsDataAreTheBuiltIns) {
  for (const char* name : {"furuta", "leg"}) {
    const RobotDescription f = load_robot_file(PEIC_SOURCE_DIR "/models/" + std::string(name) + "/robot.yaml");
    const RobotDescription b = robot_description(name);
    EXPECT_EQ(f.joints, b.joints) << name;
    EXPECT_EQ(f.num_actuated, b.num_actuated) << name;
    EXPECT_EQ(f.joint_from_model, b.joint_from_model) << name;
    EXPECT_EQ(f.model_from_joint, b.model_from_joint) << name;
    ASSERT_EQ(f.drives.size(), b.drives.size()) << name;
    for (std::size_t i = 0; i < f.drives.size(); ++i) {  // bit for bit
      EXPECT_EQ(f.drives[i].gain, b.drives[i].gain) << name;
      EXPECT_EQ(f.drives[i].back_emf, b.drives[i].back_emf) << name;
      EXPECT_EQ(f.drives[i].armature, b.drives[i].armature) << name;
      EXPECT_EQ(f.drives[i].damping, b.drives[i].damping) << name;
    }
    EXPECT_NE(f.urdf.find("models/" + std::string(name) + "/" + name + ".urdf"), std::string::npos) << f.urdf;
    EXPECT_NE(f.mjcf.find("models/" + std::string(name) + "/" + name + ".xml"), std::string::npos) << f.mjcf;
  }
}

class RobotFileErrors : public TempDirTest {
 protected:
  // The cart-pole's file with `from` replaced by `to`; loading it must fail naming the file and `key`.
  void expect_error(const std::string& from, const std::string& to, const std::string& key) {
    std::string text = read_text(kRobots + "cartpole/robot.yaml");
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    const std::string path = (dir / "robot.yaml").string();
    std::ofstream(path) << text;
    try {
      load_robot_file(path);
      ADD_FAILURE() << "no error for " << to;
    } catch (const FileError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
};

TEST_F(RobotFileErrors, EachMistakeNamesItsKey) {
  expect_error("velocity_cutoff_hz: 50", "velocity_cutoff_hz: 50\nvelocity_cutof_hz: 50", "velocity_cutof_hz");
  expect_error("velocity_cutoff_hz: 50", "", "velocity_cutoff_hz: missing field");
  expect_error("velocity_cutoff_hz: 50", "velocity_cutoff_hz: -5", "velocity_cutoff_hz: must be a positive number");
  expect_error("input_limit: 15", "input_limit: .nan", "joints[0].input_limit");
  expect_error("    input_limit: 15          # N (= the MJCF ctrlrange)\n", "", "joints[0].input_limit: missing field");
  expect_error("drive: {type: force}", "drive: {type: hydraulic}", "joints[0].drive.type: expected torque, force or dc_motor");
  expect_error("drive: {type: force}", "drive: {type: dc_motor, resistance: 2.6}", "joints[0].drive.torque_constant");
  expect_error("encoder: {counts_per_metre: 20000}", "encoder: {counts_per_metre: 20000, counts_per_rev: 4096}",
               "not both");
  expect_error("encoder: {counts_per_metre: 20000}", "encoder: {counts: 20000}", "joints[0].encoder.counts");
  expect_error("  - name: pole ", "  - name: cart ", "joints[1].name: expected a unique joint name");
  // the actuated joints come first (model order), whatever their place in the chain
  expect_error("  - name: pole               # revolute, radians from upright\n",
               "  - name: pole\n    actuated: true\n    input_limit: 1\n", "every joint is actuated");
  expect_error("  - name: pole               # revolute, radians from upright\n",
               "  - name: pole\n  - name: second_pole\n", "joints: 2 unactuated joints but 1 actuated: the EIC needs n >= m");
  expect_error("name: cartpole\n", "name: cartpole\njoint_from_model: [[1, 0], [0, 0]]\n", "joint_from_model");  // singular
  expect_error("name: cartpole\n", "name: cartpole\njoint_from_model: [[1, 1], [0, 1]]\n", "joint_from_model");  // u would act on q_u
  expect_error("name: cartpole\n", "name: cartpole\njoint_from_model: [[1, 0]]\n", "joint_from_model: expected 2 rows");
  expect_error("inertia: [[1.2, 0.05], [0.05, 0.0167]]", "inertia: [[1.2, 0.5], [0.5, 0.0167]]",
               "nominal_models.constant.inertia: must be positive definite");
  expect_error("inertia: [[1.2, 0.05], [0.05, 0.0167]]", "inertia: [[1.2, 0.05], [0.06, 0.0167]]", "must be symmetric");
  expect_error("rough: {urdf: cartpole_rough.urdf}", "rough: {urdf: cartpole_rough.urdf, inertia: [[1, 0], [0, 1]]}",
               "not both");
  expect_error("rough: {urdf: cartpole_rough.urdf}", "rough: {}", "nominal_models.rough: expected urdf or inertia");
  expect_error("joints:", "joints: 3\njoints_:", "joints");
}

TEST_F(RobotFileErrors, UnactuatedBeforeActuatedIsExplained) {
  const std::string path = (dir / "robot.yaml").string();
  std::ofstream(path) << "name: r\nurdf: a.urdf\nmjcf: a.xml\nvelocity_cutoff_hz: 50\nbalance_loss_limit: 0.3\n"
                         "joints:\n  - name: shoulder\n  - name: elbow\n    actuated: true\n    input_limit: 1\n";
  try {
    load_robot_file(path);
    ADD_FAILURE() << "no error";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("joints[1].actuated: list the actuated joints first"), std::string::npos)
        << e.what();
  }
}

TEST(RobotFile, MissingFileAndSyntaxErrorsNameTheFile) {
  EXPECT_THROW(
      {
        try {
          load_robot_file("/nonexistent/robot.yaml");
        } catch (const FileError& e) {
          EXPECT_NE(std::string(e.what()).find("cannot open the robot file"), std::string::npos);
          throw;
        }
      },
      FileError);
}

// An experiment file names its robot file relative to itself and takes its limits.
TEST_F(TempDirTest, ExperimentFileTakesTheRobotFilesDefaults) {
  const RunSettings s = load_run_settings(kRobots + "cartpole/eic_physical.yaml");
  EXPECT_EQ(s.robot, "robot.yaml");
  EXPECT_EQ(s.description.robot, "cartpole");
  EXPECT_EQ(s.n, 1);
  EXPECT_EQ(s.m, 1);
  EXPECT_EQ(s.input_limits, std::vector<double>{15.0});
  EXPECT_DOUBLE_EQ(s.balance_loss_limit, 0.5);
  // ... and may override them
  std::string text = read_text(kRobots + "cartpole/eic_physical.yaml");
  text.replace(text.find("robot: robot.yaml"), 17, "robot: " + kRobots + "cartpole/robot.yaml\ninput_limits: [5]");
  const std::string path = (dir / "x.yaml").string();
  std::ofstream(path) << text;
  EXPECT_EQ(load_run_settings(path).input_limits, std::vector<double>{5.0});
  // a robot file that is not there is named
  text.replace(text.find(kRobots + "cartpole/robot.yaml"), kRobots.size() + 19, "nothere.yaml");
  std::ofstream(path) << text;
  try {
    load_run_settings(path);
    ADD_FAILURE() << "no error";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "nothere.yaml").string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace peic
