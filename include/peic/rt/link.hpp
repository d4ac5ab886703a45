// The transport seams of the two loops: what a controller's loop (rt::ControlLoop)
// and a plant's loop (rt::PlantLoop) call to move states and commands, whatever
// carries them (peic::lcm implements both over LCM; a test, over memory). A state
// goes from plant to controller, a command, echoing the state it answers, back.
// Implementations run on the real-time path: no allocation, no blocking beyond
// the deadline they are given, no exception.
#pragma once

#include <cstdint>

#include "peic/core/types.hpp"

namespace peic::rt {

/// Status bits of a robot state (the values of lcmt_robot_state's STATUS_*).
enum StateStatus : int {
  kStatusWatchdogZeroInput = 1,  ///< no fresh command: the input forced to zero
  kStatusInputSaturated = 2,
  kStatusJointLimit = 4,
  kStatusSensorFault = 8,        ///< a reading is invalid or missing (the device silent)
  kStatusPlantFault = 16,        ///< the plant cannot go on (a simulation non-finite, a device fault)
  kStatusEndOfRun = 32,          ///< the plant's last state: no further states follow
};

/// A command's mode (the values of lcmt_robot_command's MODE_*).
enum class CommandMode : int {
  kRun = 0,       ///< apply the input
  kSafeStop = 1,  ///< the controller's safe reaction: zero input
  kShutdown = 2,  ///< the controller is leaving: zero input
};

/// A robot state as the loops see it. The controller's link delivers q and qd in the
/// controller's (model) coordinates; the plant's loop publishes joint coordinates.
struct RobotState {
  std::int64_t utime = 0;       ///< plant time of the sample [us]
  std::int64_t sequence = 0;    ///< +1 per published state
  std::int64_t receive_ns = 0;  ///< its arrival, on the receiver's clock
  int status = 0;               ///< StateStatus bits
  bool finite = true;           ///< every reading finite
  VecNd q, qd;                  ///< positions, velocity estimates
  VecNd u;                      ///< the input the plant applied (plant side)
};

/// A command as the plant's loop reads it.
struct RobotCommand {
  std::int64_t sequence = 0;    ///< the sequence of the state it answers
  std::int64_t receive_ns = 0;  ///< its arrival, on the plant's clock
  CommandMode mode = CommandMode::kRun;
  VecNd u;                      ///< the input (kRun)
};

/// The controller's side of the transport.
class ControlLink {
 public:
  virtual ~ControlLink() = default;
  /// A state newer than the last one returned, into `state`; it may wait for one until
  /// the absolute time until_ns (never when until_ns is past). false: none.
  virtual bool receive(RobotState& state, std::int64_t until_ns) noexcept = 0;
  /// The command answering `answering` (its utime and sequence are echoed). kSafeStop and
  /// kShutdown send zero input (u is not read).
  virtual void send(const RobotState& answering, CommandMode mode, const VecNd& u) noexcept = 0;
};

/// The plant's side of the transport.
class PlantLink {
 public:
  virtual ~PlantLink() = default;
  /// Publishes a state; repeat: the same state again (a lockstep re-send), not a new one.
  virtual void publish(const RobotState& state, bool repeat) noexcept = 0;
  /// The newest command newer than the last one returned, into `command`; never waits.
  virtual bool receive(RobotCommand& command) noexcept = 0;
};

}  // namespace peic::rt
