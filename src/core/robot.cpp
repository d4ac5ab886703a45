#include "peic/core/robot.hpp"

#include "peic/core/error.hpp"
#include "peic/dynamics/coordinate_map.hpp"  // header-only: the checks of J

namespace peic {

std::string known_robots() { return "furuta or leg"; }

RobotDescription robot_description(const std::string& robot) {
  RobotDescription d;
  d.robot = robot;
  if (robot == "furuta") {
    d.joints = {"arm", "pendulum"};
    d.num_actuated = 1;
    d.drives = {furuta_catalog_drive()};
    d.joint_from_model = Eigen::MatrixXd::Identity(2, 2);
  } else if (robot == "leg") {
    d.joints = {"yaw", "hip", "top"};
    d.num_actuated = 2;
    // q3 = absolute top-link angle from the vertical = hip + top joint, the
    // coordinate of the paper's leg model (D23 ~ cos(theta2 - theta3)): top joint = q3 - q2.
    d.joint_from_model.resize(3, 3);
    d.joint_from_model << 1, 0, 0, 0, 1, 0, 0, -1, 1;
  } else {
    throw Error("unknown robot '" + robot + "' (expected " + known_robots() + ")");
  }
  check_joint_from_model(d.joint_from_model, d.dof(), d.num_actuated, "robot " + robot);
  d.model_from_joint = inverse_map(d.joint_from_model);
  return d;
}

}  // namespace peic
