// The loops' transport seams over LCM (rt/link.hpp): LcmControlLink for a controller's
// rt::ControlLoop, LcmPlantLink for a plant's rt::PlantLoop. Both encode into
// preallocated buffers and publish the bytes (no allocation on the real-time path);
// receiving goes through the listeners of transport.hpp (decoded, validated and
// filtered on the node's receive thread, the newest handed over lock-free).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "peic/core/robot.hpp"
#include "peic/lcm/transport.hpp"
#include "peic/rt/link.hpp"

namespace peic::lcm {

/// Channels and sender ids of a run.
struct LinkChannels {
  std::string state = "PEIC_STATE";
  std::string command = "PEIC_COMMAND";
};

/// The controller's link: states from plant_id (robot.dof() joints) turned into the
/// controller's coordinates q = J^-1 theta, qd = J^-1 thetad; commands as sender_id.
class LcmControlLink final : public rt::ControlLink {
 public:
  LcmControlLink(Node& node, const LinkChannels& channels, const RobotDescription& robot, std::int32_t sender_id,
                 std::int32_t plant_id);
  bool receive(rt::RobotState& state, std::int64_t until_ns) noexcept override;
  void send(const rt::RobotState& answering, rt::CommandMode mode, const VecNd& u) noexcept override;
  const ListenerCounters& counters() const noexcept { return states_.counters(); }

 private:
  Node& node_;
  std::string command_channel_;
  RobotDescription robot_;
  int N_, n_;
  StateListener states_;
  StateSample sample_;
  std::uint64_t version_ = 0;
  VecNd joint_q_, joint_qd_;
  lcmt_robot_command msg_{};
  std::vector<std::uint8_t> buf_;
};

/// Every state a plant published (not its lockstep re-sends), kept in preallocated memory
/// and written after the run as an LCM log (lcm-logger's format): the sender's own complete
/// record, where an lcm-logger listening beside may miss datagrams.
class StateRecord {
 public:
  /// Room for `states` states of at most `bytes_each` bytes; beyond it states are counted, not kept.
  StateRecord(std::size_t states, std::size_t bytes_each);
  void add(std::int64_t utime, const std::uint8_t* data, int size) noexcept;
  std::size_t size() const noexcept { return utimes_.size(); }
  std::size_t dropped() const noexcept { return dropped_; }
  /// Writes the log (PATH.tmp renamed); throws peic::FileError.
  void write(const std::string& path, const std::string& channel) const;

 private:
  std::vector<std::uint8_t> bytes_;
  std::vector<std::int64_t> utimes_;
  std::vector<std::size_t> ends_;
  std::size_t dropped_ = 0;
};

/// The plant's link: states as sender_id (num_joints joints; applied inputs padded with
/// zeros to num_joints), commands from controller_id (< 0: any) with num_inputs inputs.
class LcmPlantLink final : public rt::PlantLink {
 public:
  LcmPlantLink(Node& node, const LinkChannels& channels, int num_joints, int num_inputs, std::int32_t sender_id,
               std::int32_t controller_id, StateRecord* record = nullptr);
  void publish(const rt::RobotState& state, bool repeat) noexcept override;
  bool receive(rt::RobotCommand& command) noexcept override;
  const ListenerCounters& counters() const noexcept { return commands_.counters(); }

 private:
  Node& node_;
  std::string state_channel_;
  int N_, n_;
  StateRecord* record_;
  CommandListener commands_;
  CommandSample sample_;
  std::uint64_t version_ = 0;
  lcmt_robot_state msg_{};
  std::vector<std::uint8_t> buf_;
  int len_ = 0;
};

}  // namespace peic::lcm
