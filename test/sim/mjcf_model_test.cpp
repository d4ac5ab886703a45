// MuJoCo model loading, joint look-up and the URDF/MJCF consistency check;
// the plants' documented properties (actuators, timestep, deviations).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "peic/dynamics/physical_model.hpp"
#include "peic/dynamics/urdf_loader.hpp"
#include "peic/sim/mjcf_model.hpp"
#include "peic/sim/plant.hpp"
#include "temp_dir.hpp"

namespace peic::sim {
namespace {

std::string model_path(const std::string& rel) { return std::string(PEIC_SOURCE_DIR) + "/models/" + rel; }

std::string read(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

class TempDir : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // Copy of a model file with `from` replaced by `to` (must occur).
  std::string broken_copy(const std::string& original, const std::string& from, const std::string& to) {
    std::string text = read(original);
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return write("broken.xml", text);
  }
  peic::test::ScopedTempDir tmp_{"peic_mjcf_test"};
  const std::filesystem::path& dir_ = tmp_.path();
};

void expect_file_error(const std::function<void()>& f, const std::string& file, const std::string& problem) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected '" << problem << "'";
  } catch (const FileError& e) {
    EXPECT_EQ(e.path(), file);
    EXPECT_EQ(std::string(e.what()).rfind(file + ": ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find(problem), std::string::npos) << e.what();
  }
}

TEST(MjcfModel, LoadsBothPlants) {
  for (const char* rel : {"furuta/furuta.xml", "leg/leg.xml"}) {
    MjModelPtr m = load_mjcf(model_path(rel));
    ASSERT_TRUE(m);
    MjDataPtr d = make_data(*m);
    mj_step(m.get(), d.get());
    EXPECT_TRUE(std::isfinite(d->qpos[0]));
  }
}

// Unforced, the inverted links fall over (the plants are unstable at upright) and stay finite.
TEST(MjcfModel, UnforcedPlantsFallFromUpright) {
  for (const char* rel : {"furuta/furuta.xml", "leg/leg.xml"}) {
    MjModelPtr m = load_mjcf(model_path(rel));
    MjDataPtr d = make_data(*m);
    const int last = m->nq - 1;  // the unactuated joint
    d->qpos[last] = 0.05;
    const int steps = static_cast<int>(1.0 / m->opt.timestep);
    double max_tilt = 0.0;
    for (int k = 0; k < steps; ++k) {
      mj_step(m.get(), d.get());
      max_tilt = std::max(max_tilt, std::abs(d->qpos[last]));
      ASSERT_TRUE(std::isfinite(d->qpos[last])) << rel;
    }
    EXPECT_GT(max_tilt, 0.5) << rel;
    // Stopped by the joint limit; MuJoCo limits are soft, so allow a small penetration on impact.
    EXPECT_LT(max_tilt, m->jnt_range[2 * last + 1] + 0.15) << rel;
  }
}

TEST(MjcfModel, JointIndex) {
  MjModelPtr m = load_mjcf(model_path("leg/leg.xml"));
  EXPECT_EQ(joint_index(*m, "yaw"), 0);
  EXPECT_EQ(joint_index(*m, "hip"), 1);
  EXPECT_EQ(joint_index(*m, "top"), 2);
  try {
    joint_index(*m, "knee");
    ADD_FAILURE() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("joint 'knee' not found"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("yaw, hip, top"), std::string::npos) << e.what();
  }
}

TEST(MjcfModel, PlantsMatchTheirUrdfWithinTheDocumentedErrors) {
  for (const char* robot : {"furuta/furuta", "leg/leg"}) {
    const RigidBodyChain chain = load_urdf_chain(model_path(std::string(robot) + ".urdf"));
    MjModelPtr m = load_mjcf(model_path(std::string(robot) + ".xml"));
    EXPECT_TRUE(compare_with_urdf(*m, chain, 0.15).empty()) << robot;
    EXPECT_NO_THROW(check_matches_urdf(*m, chain, 0.15, model_path(std::string(robot) + ".xml")));
    // The plants are NOT the catalog: some deviation exceeds 5 %.
    EXPECT_FALSE(compare_with_urdf(*m, chain, 0.05).empty()) << robot;
  }
}

TEST(MjcfModel, FurutaPlantIsTheDocumentedVoltageDrivenMotor) {
  MjModelPtr m = load_mjcf(model_path("furuta/furuta.xml"));
  ASSERT_EQ(m->nu, 1);
  EXPECT_STREQ(mj_id2name(m.get(), mjOBJ_ACTUATOR, 0), "arm");
  EXPECT_EQ(m->actuator_trnid[0], joint_index(*m, "arm"));
  EXPECT_EQ(m->actuator_biastype[0], mjBIAS_AFFINE);
  const double Kv_true = 0.90 * furuta_catalog::kVoltageGain;  // documented -10 % motor gain
  EXPECT_NEAR(m->actuator_gainprm[0], Kv_true, 1e-8);
  EXPECT_NEAR(m->actuator_biasprm[2], -Kv_true * furuta_catalog::kBackEmf, 1e-8);
  EXPECT_TRUE(m->actuator_ctrllimited[0]);
  EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[0], -furuta_catalog::kVoltageLimit);
  EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[1], furuta_catalog::kVoltageLimit);
  EXPECT_NEAR(m->dof_armature[0], 1.12 * furuta_catalog::kJeq, 1e-9);
  EXPECT_NEAR(m->dof_frictionloss[0], 0.1, 1e-12);
  EXPECT_GT(m->dof_damping[1], 2.4e-3);  // unmodelled extra damping
  // At least 4 physics steps per 400 Hz control period.
  EXPECT_GE(1.0 / 400.0 / m->opt.timestep, 4.0);
  // Stall torque: 10 V gives 10 Kv at rest.
  MjDataPtr d = make_data(*m);
  d->ctrl[0] = 10.0;
  mj_forward(m.get(), d.get());
  EXPECT_NEAR(d->actuator_force[0], 10.0 * Kv_true, 1e-7);
  d->ctrl[0] = 50.0;  // clamped to the voltage limit
  mj_forward(m.get(), d.get());
  EXPECT_NEAR(d->actuator_force[0], 10.0 * Kv_true, 1e-7);
}

TEST(MjcfModel, LegPlantActuators) {
  MjModelPtr m = load_mjcf(model_path("leg/leg.xml"));
  ASSERT_EQ(m->nu, 2);
  EXPECT_STREQ(mj_id2name(m.get(), mjOBJ_ACTUATOR, 0), "yaw");
  EXPECT_STREQ(mj_id2name(m.get(), mjOBJ_ACTUATOR, 1), "hip");
  EXPECT_EQ(m->actuator_trnid[0], joint_index(*m, "yaw"));
  EXPECT_EQ(m->actuator_trnid[2], joint_index(*m, "hip"));  // trnid is nu x 2
  EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[1], 5.0);
  EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[3], 15.0);
  EXPECT_GE(1.0 / 200.0 / m->opt.timestep, 4.0);
  // The hip motor holds the links statically at the worst configuration with margin.
  MjDataPtr d = make_data(*m);
  d->qpos[1] = 1.2;
  d->qpos[2] = M_PI / 2 - 1.2;  // top link horizontal
  mj_forward(m.get(), d.get());
  EXPECT_LT(std::abs(d->qfrc_bias[1]) * 1.8, m->actuator_ctrlrange[3]);
}

// A robot with a prismatic joint (test/data/robots/cartpole): the slide joint matches the URDF's
// prismatic one, a hinge in its place is refused, and the plant pushes the cart along its rail.
TEST(MjcfModel, CartPoleSlideJointMatchesTheUrdfAndMoves) {
  const std::string dir = std::string(PEIC_SOURCE_DIR) + "/test/data/robots/cartpole/";
  const RigidBodyChain chain = load_urdf_chain(dir + "cartpole.urdf");
  MjModelPtr m = load_mjcf(dir + "cartpole.xml");
  const std::vector<std::string> problems = compare_with_urdf(*m, chain, 0.15);
  EXPECT_TRUE(problems.empty()) << problems.front();
  const std::vector<std::string> tight = compare_with_urdf(*m, chain, 0.05);  // the documented +10 % masses
  ASSERT_FALSE(tight.empty());
  EXPECT_NE(tight.front().find("moved mass 0.88 kg"), std::string::npos) << tight.front();

  MujocoPlant plant(dir + "cartpole.xml", {"cart", "pole"}, 1);
  EXPECT_DOUBLE_EQ(plant.input_limit(0), 15.0);
  double lo = 0, hi = 0;
  ASSERT_TRUE(plant.joint_range(0, lo, hi));
  EXPECT_DOUBLE_EQ(hi, 0.8);
  // 5 N on the cart for 0.1 s from rest at upright: x = F t^2 / (2 M) less friction, damping and the
  // pole's reaction; the pole (pivot pushed forward) tips backward
  plant.reset(Eigen::Vector2d::Zero());
  plant.set_input(Eigen::VectorXd::Constant(1, 5.0));
  plant.step(100);
  const double free_push = 0.5 * 5.0 * 0.1 * 0.1 / (0.88 + 0.165);
  EXPECT_GT(plant.q()[0], 0.5 * free_push);
  EXPECT_LT(plant.q()[0], 1.2 * free_push);
  EXPECT_LT(plant.q()[1], 0.0);
}

// The Pendubot's MJCF (test/data/robots/pendubot): the URDF's joints and links, its deliberate
// parameter errors at most 15 %, and gravity in the plane of motion: the arm held out
// horizontally needs the torque of both links' weights at the shoulder.
TEST(MjcfModel, PendubotMatchesItsUrdfAndFallsInItsPlane) {
  const std::string dir = std::string(PEIC_SOURCE_DIR) + "/test/data/robots/pendubot/";
  const RigidBodyChain chain = load_urdf_chain(dir + "pendubot.urdf");
  MjModelPtr m = load_mjcf(dir + "pendubot.xml");
  const std::vector<std::string> problems = compare_with_urdf(*m, chain, 0.15);
  EXPECT_TRUE(problems.empty()) << problems.front();
  EXPECT_FALSE(compare_with_urdf(*m, chain, 0.05).empty());  // the documented +10 % masses
  MujocoPlant plant(dir + "pendubot.xml", {"shoulder", "elbow"}, 1);
  EXPECT_DOUBLE_EQ(plant.input_limit(0), 4.0);
  EXPECT_FALSE(plant.prismatic(0));
  MjDataPtr d = make_data(*m);
  d->qpos[0] = M_PI / 2;  // both links horizontal
  mj_forward(m.get(), d.get());
  const double weight_torque = 9.81 * (0.44 * 0.14 + 0.165 * (0.25 + 0.19));
  EXPECT_NEAR(std::abs(d->qfrc_bias[0]), weight_torque, 1e-9);
}

TEST_F(TempDir, AHingeWhereTheUrdfHasAPrismaticJointIsRefused) {
  const std::string dir = std::string(PEIC_SOURCE_DIR) + "/test/data/robots/cartpole/";
  const RigidBodyChain chain = load_urdf_chain(dir + "cartpole.urdf");
  const std::string path = broken_copy(dir + "cartpole.xml", "type=\"slide\"", "type=\"hinge\"");
  MjModelPtr m = load_mjcf(path);
  expect_file_error([&] { check_matches_urdf(*m, chain, 0.15, path); }, path,
                    "joint 'cart' is not a slide (the URDF joint is prismatic)");
}

TEST_F(TempDir, LoadErrorsCarryMujocosMessage) {
  const std::string missing = (dir_ / "absent.xml").string();
  expect_file_error([&] { load_mjcf(missing); }, missing, "cannot open");
  const std::string bad = write("bad.xml", "<mujoco><worldbody><body></mujoco>");
  expect_file_error([&] { load_mjcf(bad); }, bad, "MuJoCo cannot load the model");
  const std::string unknown = write("unknown.xml", "<mujoco><worldbody><bogus/></worldbody></mujoco>");
  expect_file_error([&] { load_mjcf(unknown); }, unknown, "bogus");
}

TEST_F(TempDir, MismatchesAreReportedWithTheFileAndTheProblem) {
  const std::string furuta_xml = model_path("furuta/furuta.xml");
  const RigidBodyChain furuta = load_urdf_chain(model_path("furuta/furuta.urdf"));
  struct Case {
    std::string from, to, problem;
  };
  const std::vector<Case> cases = {
      {"mass=\"0.1397\"", "mass=\"0.2\"", "joint 'pendulum': moved mass 0.2 kg"},
      {"<joint name=\"pendulum\"", "<joint name=\"swing\"", "is 'swing' in MuJoCo but 'pendulum' in the URDF"},
      {"<joint name=\"pendulum\" type=\"hinge\" axis=\"1 0 0\"", "<joint name=\"pendulum\" type=\"hinge\" axis=\"-1 0 0\"",
       "joint 'pendulum': axis differs"},
      {"<body name=\"pendulum_link\" pos=\"0.2159 0 0\">", "<body name=\"pendulum_link\" pos=\"0.3 0 0\">",
       "distance from joint 'arm' to 'pendulum'"},
      {"<inertial pos=\"0 0 0.14352\"", "<inertial pos=\"0 0 0.2\"", "joint-to-COM distance"},
  };
  for (const Case& c : cases) {
    const std::string path = broken_copy(furuta_xml, c.from, c.to);
    MjModelPtr m = load_mjcf(path);
    expect_file_error([&] { check_matches_urdf(*m, furuta, 0.15, path); }, path, c.problem);
    expect_file_error([&] { check_matches_urdf(*m, furuta, 0.15, path); }, path, furuta.source());
  }
  // A different robot altogether.
  MjModelPtr leg = load_mjcf(model_path("leg/leg.xml"));
  expect_file_error([&] { check_matches_urdf(*leg, furuta, 0.15, "leg.xml"); }, "leg.xml", "3 joints");
}

}  // namespace
}  // namespace peic::sim
