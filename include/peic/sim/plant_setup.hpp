// The plant's part of an experiment file (configs/*.yaml, schema:
// configs/README.md): the MJCF, the initial state, the sensors, and the shared
// run settings. What the plant process reads; no control/ header here.
#pragma once

#include <string>
#include <vector>

#include "peic/core/run_settings.hpp"
#include "peic/sim/plant.hpp"
#include "peic/sim/sensors.hpp"

namespace peic::sim {

struct PlantSetup {
  RunSettings run;
  std::string mjcf;               ///< relative to the repository
  std::vector<double> initial_q;  ///< plant start, model coordinates (empty: zeros)
  SensorOptions sensors;          ///< dt = 1 / rate_hz
};

/// Parse and validate the plant's part; throws peic::FileError("<path>: <key>: <what>").
PlantSetup load_plant_setup(const std::string& path);

/// The MuJoCo plant of the setup (joints of the robot, model order); paths relative to repo_root.
MujocoPlant make_plant(const PlantSetup& setup, const std::string& repo_root);

}  // namespace peic::sim
