// The part of an experiment file (configs/*.yaml, schema: configs/README.md)
// that both processes of a run read: name, robot, rate, duration, limits, and the
// deployment's safety: and realtime: settings (the programs' flags override them).
// Each side has its own loader of the rest: the controller's in control/config.hpp,
// the plant's in sim/plant_setup.hpp, the learning pipeline's and the whole file's in
// experiment/config.hpp. Every loader checks the file's top-level keys strictly.
#pragma once

#include <string>
#include <vector>

#include "peic/core/robot.hpp"

namespace peic {

/// safety: -- the reactions' thresholds (configs/README.md, "Safety and real time").
struct SafetySettings {
  double stale_periods = 2.0;        ///< controller: a state older than this many periods -> safe stop
  double grace_s = 0.25;             ///< controller: one safety event longer than this -> exit 3
  double wait_first_s = 10.0;        ///< controller: no state within this at the start -> exit 3
  double velocity_limit = 100.0;     ///< controller: |qd_i| beyond this [rad/s, m/s] is out of range
  double watchdog_ms = 20.0;         ///< plant (real time): no fresh command this long -> zero input
  double controller_silence_s = 5.0; ///< plant (lockstep): no command this long -> exit 3
  int missing_readings = 2;          ///< device driver: periods without a reading in a row -> sensor fault
  double device_lost_s = 1.0;        ///< device driver: no reading this long -> exit
};

/// One process's real-time request (rt::RealtimeOptions).
struct ProcessRealtime {
  std::string policy = "preferred";  ///< ignore | preferred | required
  int priority = 80;                 ///< SCHED_FIFO priority, 1..99
  int cpu = -1;                      ///< pin to this CPU (-1: no pinning)
};

/// realtime: -- scheduling of the processes and the controller's timing.
struct RealtimeSettings {
  ProcessRealtime controller{"preferred", 80, -1};
  ProcessRealtime plant{"preferred", 70, -1};  ///< the plant process and a device driver
  std::string trigger = "arrival";   ///< controller: arrival | clock | state
  double arrival_slack_periods = 0.5;
  double phase_lock_us = 300.0;
  double stall_ms = 10.0;            ///< plant (real time): a physics step this late -> host stall
  std::string stall_policy = "pause";  ///< plant: pause | catch-up
};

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
  SafetySettings safety;
  RealtimeSettings realtime;
};

/// Reads only the shared part; throws peic::FileError("<path>: <key>: <what>").
RunSettings load_run_settings(const std::string& path);

/// A path of an experiment file made absolute against the repository root.
std::string resolve_data_path(const std::string& repo_root, const std::string& rel);

}  // namespace peic
