// The device seam: a robot's sensors and actuators as rt::PlantLoop drives them.
// On a robot a driver implements it ("read the encoders", "write the amplifier";
// examples/device_driver/); in simulation MuJoCo sits behind it (sim::MujocoRobot).
// Everything else -- pacing, the command watchdog, the link to the controller,
// the safe stop, the end of run -- is the plant loop's. Called on the real-time
// path: no allocation, no exception, no waiting beyond the deadline given.
#pragma once

#include <cstdint>

#include "peic/core/types.hpp"

namespace peic::rt {

/// One reading of the robot's sensors, in joint coordinates (encoder angles [rad] or
/// positions [m], velocity estimates).
struct DeviceReading {
  VecNd q, qd;
  int status = 0;  ///< StateStatus bits the device reports (kStatusSensorFault, kStatusJointLimit, ...)
};

class Device {
 public:
  virtual ~Device() = default;
  virtual int num_joints() const noexcept = 0;
  virtual int num_inputs() const noexcept = 0;
  /// Reads the sensors into `reading` (num_joints entries), waiting for the device at most
  /// until the absolute time until_ns of the loop's clock. false: no reading this time (the
  /// device did not answer, or its answer was broken).
  virtual bool read(DeviceReading& reading, std::int64_t until_ns) noexcept = 0;
  /// Applies u (num_inputs entries, the device's units: V, N*m) until the next call. The plant
  /// loop calls it `substeps` times a period, each at its time; a simulation steps its
  /// physics over it.
  virtual void write(const VecNd& u) noexcept = 0;
  /// Checked after each period: nullptr, or why the device cannot go on (a simulation
  /// became non-finite, a device reports a fault); the plant loop then ends the run.
  virtual const char* fault() noexcept { return nullptr; }
};

}  // namespace peic::rt
