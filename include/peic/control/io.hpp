// What a controller reads and what it writes. The controller only ever sees
// a SensorReading (quantized encoder angles and estimated velocities), never
// the simulator's true state, parameters or accelerations.
#pragma once

#include <cstdint>

#include "peic/core/types.hpp"

namespace peic::control {

/// One sample of the robot's sensors, in model coordinates (actuated first).
struct SensorReading {
  double t = 0.0;  ///< sample time [s]
  VecNd q;         ///< joint angles (encoder, quantized) [rad]
  VecNd qd;        ///< joint velocity estimates [rad/s]
};

/// One control output plus what the law wants reported with it.
struct Command {
  VecNd u;                      ///< saturated input (n entries, model units: V for the Furuta, N m for the leg)
  VecNd u_unsaturated;          ///< the law's input before saturation
  bool saturated = false;       ///< some |u_i| hit its limit this step
  bool bem_ok = true;           ///< the BEM solve of this step succeeded (else the last estimate was kept)
};

}  // namespace peic::control
