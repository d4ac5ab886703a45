// A recorded run read back from an LCM log (lcm-logger's file of a run's traffic):
// the plant's states in order -- encoder angles, velocity estimates and the input
// applied over the period before each sample, all in joint coordinates -- for the
// learning pipeline (peic_learn --from-log).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace peic::lcm {

struct RecordedStates {
  std::vector<std::int64_t> utime;     ///< plant time of each sample [us]
  std::vector<std::int64_t> sequence;  ///< the plant's state sequence
  Eigen::MatrixXd position;            ///< samples x joints [rad or m]
  Eigen::MatrixXd velocity;            ///< samples x joints, the plant's velocity estimates
  Eigen::MatrixXd applied_input;       ///< samples x joints: the input applied before the sample
  long skipped = 0;                    ///< malformed or invalid state events (counted, not used)
};

/// True if the file starts with an LCM log event's sync word.
bool is_lcm_log(const std::string& path);

/// The states on `channel` (lcmt_robot_state, decoded and validated) in log order, without
/// the end-of-run repeats (STATUS_END_OF_RUN).
/// Throws peic::FileError naming the file: unreadable, no state on the channel, or
/// states of different joint counts.
RecordedStates read_state_log(const std::string& path, const std::string& channel = "PEIC_STATE");

}  // namespace peic::lcm
