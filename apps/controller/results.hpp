// peic_controller's end: the exit status and reason from the loop's report, and the
// results JSON (--results).
#pragma once

#include <cstdint>
#include <string>

#include "common/summary_json.hpp"
#include "peic/control/config.hpp"
#include "peic/lcm/transport.hpp"
#include "peic/rt/control_loop.hpp"
#include "peic/rt/realtime.hpp"

namespace peic::apps {

inline constexpr const char* kEndOfRun = "the plant ended the run";

struct ControllerExit {
  int code = 0;  ///< 0: stopped or the plant ended the run; 3: a safety exit
  std::string reason;
};
/// What the report's cause means for the program (state_channel and wait_first_s name the
/// missing first state).
ControllerExit controller_exit(const rt::ExitReport& report, const std::string& state_channel, double wait_first_s);

/// Everything the results JSON is made of.
struct ControllerRun {
  const control::ControllerSetup& cfg;
  const std::string& trigger;
  const rt::LoopOptions& loop;
  const rt::SafetyOptions& safety;
  const rt::RealtimeOptions& realtime;
  const rt::RealtimeStatus& realtime_status;
  const rt::ExitReport& report;
  const control::ControllerData& data;
  const lcm::ListenerCounters& states;
  std::uint64_t telemetry_dropped;
  const ControllerExit& exit;
};
cli::Json controller_results(const ControllerRun& run);

}  // namespace peic::apps
