// The part of an experiment file (configs/*.yaml, schema: configs/README.md)
// that both processes of a run read: name, robot, rate, duration, limits.
// Each side has its own loader of the rest: the controller's in control/config.hpp,
// the plant's in sim/plant_setup.hpp, the learning pipeline's and the whole file's in
// experiment/config.hpp. Every loader checks the file's top-level keys strictly.
#pragma once

#include <string>
#include <vector>

#include "peic/core/robot.hpp"

namespace peic {

struct RunSettings {
  std::string path;  ///< the file it came from
  std::string name;
  std::string robot;  ///< a name robot_description() knows
  RobotDescription description;
  int n = 0, m = 0;   ///< actuated and unactuated coordinates of the robot
  double rate_hz = 400.0;
  double duration_s = 30.0;
  double balance_loss_limit = 0.3;  ///< |q_u| above this [rad] ends the run as "fell"
  std::vector<double> input_limits;  ///< n entries, > 0
};

/// Reads only the shared part; throws peic::FileError("<path>: <key>: <what>").
RunSettings load_run_settings(const std::string& path);

/// A path of an experiment file made absolute against the repository root.
std::string resolve_data_path(const std::string& repo_root, const std::string& rel);

}  // namespace peic
