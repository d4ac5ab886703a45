// sim::divergence, the one check every plant loop ends a run on: a non-finite
// state, |q_u| beyond the balance limit in model coordinates, a joint at the
// edge of its MJCF range.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "peic/core/robot.hpp"
#include "peic/sim/plant.hpp"

namespace peic::sim {
namespace {

std::string model_path(const std::string& rel) { return std::string(PEIC_SOURCE_DIR) + "/models/" + rel; }

std::string after_reset(MujocoPlant& plant, const Eigen::VectorXd& theta, const Eigen::MatrixXd& model_from_joint) {
  plant.reset(theta);
  return divergence(plant, model_from_joint, 0.3);
}

TEST(Divergence, FurutaBalanceIsOnThePendulumEitherSide) {
  MujocoPlant plant(model_path("furuta/furuta.xml"), {"arm", "pendulum"}, 1);
  const Eigen::MatrixXd identity;  // empty: J = I
  EXPECT_EQ(after_reset(plant, Eigen::Vector2d(1.0, 0.29), identity), "");  // the arm is not a balance coordinate
  EXPECT_EQ(after_reset(plant, Eigen::Vector2d(0.0, 0.31), identity), "lost balance: |q_2| > 0.3 rad");
  EXPECT_EQ(after_reset(plant, Eigen::Vector2d(0.0, -0.31), identity), "lost balance: |q_2| > 0.3 rad");
}

TEST(Divergence, AJointAtTheEdgeOfItsRangeEndsTheRun) {
  MujocoPlant plant(model_path("furuta/furuta.xml"), {"arm", "pendulum"}, 1);
  const std::string why = after_reset(plant, Eigen::Vector2d(3.14159265 - 5e-4, 0.0), Eigen::MatrixXd());
  EXPECT_EQ(why.rfind("left the joint range: joint 1 at 3.1411 rad", 0), 0u) << why;
  EXPECT_EQ(after_reset(plant, Eigen::Vector2d(3.14159265 - 2e-3, 0.0), Eigen::MatrixXd()), "");
}

TEST(Divergence, ANonFiniteStateIsNamedFirst) {
  MujocoPlant plant(model_path("furuta/furuta.xml"), {"arm", "pendulum"}, 1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(after_reset(plant, Eigen::Vector2d(nan, 0.5), Eigen::MatrixXd()), "non-finite state");
}

// The leg's balance coordinate is the top link's absolute angle q3 = hip + top:
// two joints each within the limit can lose balance together, and cancel.
TEST(Divergence, TheLegsBalanceIsInModelCoordinates) {
  const RobotDescription rd = robot_description("leg");
  MujocoPlant plant(model_path("leg/leg.xml"), rd.joints, rd.num_actuated);
  EXPECT_EQ(after_reset(plant, Eigen::Vector3d(0.0, 0.2, 0.15), rd.model_from_joint), "lost balance: |q_3| > 0.3 rad");
  EXPECT_EQ(after_reset(plant, Eigen::Vector3d(0.0, 0.2, -0.15), rd.model_from_joint), "");
}

}  // namespace
}  // namespace peic::sim
