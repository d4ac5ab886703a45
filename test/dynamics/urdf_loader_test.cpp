// load_urdf_chain: the robots' chains, and every kind of bad input gives a
// peic::FileError naming the file and the problem (never a crash).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "peic/dynamics/urdf_loader.hpp"
#include "test_models.hpp"
#include "temp_dir.hpp"

namespace peic {
namespace {

TEST(UrdfLoader, FurutaChain) {
  const RigidBodyChain chain = load_urdf_chain(test::furuta_urdf());
  EXPECT_EQ(chain.robot_name(), "furuta");
  EXPECT_EQ(chain.source(), test::furuta_urdf());
  ASSERT_EQ(chain.dof(), 2);
  EXPECT_EQ(chain.body(0).joint_name, "arm");
  EXPECT_EQ(chain.body(1).joint_name, "pendulum");
  EXPECT_EQ(chain.joint_index("pendulum"), 1);
  EXPECT_EQ(chain.joint_index("nope"), -1);
  EXPECT_TRUE(chain.body(0).axis.isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(chain.body(1).axis.isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_DOUBLE_EQ(chain.body(1).placement_translation.x(), 0.2159);
  EXPECT_DOUBLE_EQ(chain.body(1).mass, 0.127);
  EXPECT_DOUBLE_EQ(chain.body(1).com.z(), 0.156);
  EXPECT_DOUBLE_EQ(chain.body(1).inertia_com(0, 0), 1.2e-3);
  EXPECT_DOUBLE_EQ(chain.body(0).damping, 2.4e-3);
  EXPECT_DOUBLE_EQ(chain.body(1).damping, 2.4e-3);
  EXPECT_NEAR(chain.body(1).lower, -M_PI / 2, 1e-6);
}

TEST(UrdfLoader, LegChain) {
  const RigidBodyChain chain = load_urdf_chain(test::leg_urdf());
  ASSERT_EQ(chain.dof(), 3);
  EXPECT_EQ(chain.body(0).joint_name, "yaw");
  EXPECT_EQ(chain.body(1).joint_name, "hip");
  EXPECT_EQ(chain.body(2).joint_name, "top");
  EXPECT_TRUE(chain.body(1).axis.isApprox(-Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(chain.body(2).axis.isApprox(chain.body(1).axis));
  EXPECT_NEAR(chain.body(1).upper, 1.2, 1e-12);
}

class BadUrdf : public ::testing::Test {
 protected:

  std::string write(const std::string& text) {
    const std::string path = (dir_ / "robot.urdf").string();
    std::ofstream(path) << text;
    return path;
  }
  // A copy of the Furuta URDF with `from` replaced by `to` (must occur).
  std::string furuta_with(const std::string& from, const std::string& to) {
    std::ifstream in(test::furuta_urdf());
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return write(text);
  }
  void expect_error(const std::string& path, const std::string& problem) {
    try {
      load_urdf_chain(path);
      ADD_FAILURE() << "no exception; expected '" << problem << "'";
    } catch (const FileError& e) {
      EXPECT_EQ(e.path(), path);
      EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find(problem), std::string::npos) << e.what();
    }
  }
  peic::test::ScopedTempDir tmp_{"peic_urdf_loader_test"};
  const std::filesystem::path& dir_ = tmp_.path();
};

TEST_F(BadUrdf, MissingFile) { expect_error((dir_ / "absent.urdf").string(), "cannot open"); }

TEST_F(BadUrdf, MalformedXml) {
  expect_error(write("<robot name='x'><link name='a'></robot"), "malformed URDF");
  expect_error(write("not xml at all"), "malformed URDF");
  expect_error(write(""), "malformed URDF");
}

TEST_F(BadUrdf, MalformedUrdfStructureCarriesUrdfdomsMessage) {
  // A joint whose child link does not exist: urdfdom rejects it with its own message, passed on.
  expect_error(furuta_with("<child link=\"pendulum_link\"/>", "<child link=\"ghost\"/>"), "ghost");
}

TEST_F(BadUrdf, FloatingJointIsNotSupported) {
  expect_error(furuta_with("<joint name=\"pendulum\" type=\"revolute\">", "<joint name=\"pendulum\" type=\"floating\">"),
               "joint 'pendulum' has type 'floating': not supported (peic models revolute, continuous and prismatic");
}

TEST_F(BadUrdf, ZeroMass) {
  expect_error(furuta_with("<mass value=\"0.127\"/>", "<mass value=\"0\"/>"), "mass must be positive");
  expect_error(furuta_with("<mass value=\"0.127\"/>", "<mass value=\"-0.1\"/>"), "mass must be positive");
}

TEST_F(BadUrdf, NonPositiveDefiniteInertia) {
  expect_error(furuta_with("ixx=\"1.2e-3\" ixy=\"0\"", "ixx=\"1.2e-3\" ixy=\"5e-3\""), "not positive definite");
  expect_error(furuta_with("izz=\"1.4e-6\"", "izz=\"-1e-6\""), "not positive definite");
}

TEST_F(BadUrdf, MovingLinkWithoutInertial) {
  const std::string path = write(R"(<robot name="r"><link name="a"/>
    <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint><link name="b"/></robot>)");
  expect_error(path, "link 'b' moves but has no <inertial>");
}

TEST_F(BadUrdf, NonSerialTree) {
  const std::string inertial =
      R"(<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>)";
  const std::string path = write("<robot name='r'><link name='a'/>"
                                 "<joint name='j1' type='continuous'><parent link='a'/><child link='b'/></joint>"
                                 "<joint name='j2' type='continuous'><parent link='a'/><child link='c'/></joint>"
                                 "<link name='b'>" + inertial + "</link><link name='c'>" + inertial +
                                 "</link></robot>");
  expect_error(path, "not a serial chain");
}

TEST_F(BadUrdf, NoMovableJoint) {
  expect_error(write("<robot name='r'><link name='a'/></robot>"), "no movable");
}

}  // namespace
}  // namespace peic
