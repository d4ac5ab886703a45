#include "controller/results.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/gains_json.hpp"
#include "common/lcm_cli.hpp"

namespace peic::apps {

ControllerExit controller_exit(const rt::ExitReport& r, const std::string& state_channel, double wait_first_s) {
  switch (r.cause) {
    case rt::ExitCause::kEndOfRun:
      return {0, kEndOfRun};
    case rt::ExitCause::kNoFirstState:
      return {3, "no state from the plant on " + state_channel + " within " + std::to_string(wait_first_s) + " s"};
    case rt::ExitCause::kGraceExceeded:
      return {3, std::string("safety: ") + rt::reason_text(r.exit_reasons) + " for longer than the grace period"};
    case rt::ExitCause::kNone:
      break;
  }
  return {0, "stopped by signal"};
}

cli::Json controller_results(const ControllerRun& run) {
  using cli::Json;
  const control::ControllerSetup& cfg = run.cfg;
  const rt::ExitReport& r = run.report;
  const control::ControllerData& d = run.data;
  const RobotDescription& rd = cfg.run.description;
  Json j;
  j["config"] = cfg.run.name;
  j["trigger"] = run.trigger;
  j["rate_hz"] = cfg.run.rate_hz;
  j["robot"] = cfg.run.robot;
  {  // what the figures need to label a run of any robot: joints, units, input limits
    std::vector<std::string> units;
    for (int i = 0; i < rd.dof(); ++i) units.push_back(rd.unit(i));
    j["robot_name"] = rd.robot;
    j["joints"] = rd.joints;
    j["coordinate_units"] = units;
    j["input_limits"] = cfg.run.input_limits;
  }
  j["law"] = peic::to_string(cfg.law);
  j["model"] = peic::to_string(cfg.model);
  j["nominal"] = cfg.nominal;
  j["n"] = rd.num_actuated;
  j["m"] = rd.dof() - rd.num_actuated;
  j["balance_loss_limit"] = cfg.run.balance_loss_limit;
  j["reference_ramp_s"] = cfg.trajectory.ramp();
  j["gains"] = cli::gains_json(cfg.gains);
  const char* policy = run.realtime.policy == rt::RealtimePolicy::kRequired  ? "required"
                       : run.realtime.policy == rt::RealtimePolicy::kIgnore ? "ignore"
                                                                            : "preferred";
  j["realtime"] = {{"fifo", run.realtime_status.fifo},
                   {"memory_locked", run.realtime_status.memory_locked},
                   {"policy", policy},
                   {"priority", run.realtime.fifo_priority}};
  j["cycles"] = r.cycles;
  j["steps"] = r.steps;
  j["deadline_misses"] = r.deadline_misses;
  j["no_new_state"] = r.cycles_without_fresh_state;
  j["safe_stops"] = r.safe_events;
  j["safe_cycles"] = r.safe_cycles;
  j["safety_seen"] = r.reasons_seen;
  j["bad_commands"] = r.bad_commands;
  j["grace_s"] = run.safety.grace_s;
  const double stale_ms = static_cast<double>(std::llround(run.safety.stale_s * 1e9)) * 1e-6;  // whole ns, as the loop
  j["stale_ms"] = stale_ms;
  j["safety"] = {{"stale_ms", stale_ms},
                 {"grace_s", run.safety.grace_s},
                 {"wait_first_s", run.safety.wait_first_s},
                 {"velocity_limit", run.safety.velocity_limit}};
  if (run.loop.trigger == rt::Trigger::kArrival) j["arrival_slack_ms"] = run.loop.arrival_slack_ns * 1e-6;
  j["skipped_periods"] = r.skipped_periods;
  // Each of the first events: plant time of the last state, the primary reason, the time
  // from that state's arrival to the first zero command, and how late this loop woke for it
  // (the host's share of that time).
  Json ev = Json::array();
  for (int i = 0; i < std::min<std::int64_t>(r.safe_events, rt::ExitReport::kEventsKept); ++i) {
    const rt::SafetyEventRecord& e = r.events[i];
    ev.push_back({{"t_s", e.t_s}, {"reason", rt::reason_name(e.reasons)}, {"reaction_ms", e.reaction_ms},
                  {"wake_late_ms", e.wake_late_ms}, {"planned_ms", e.planned_ms}, {"age_ms", e.age_ms},
                  {"cycles", e.cycles}});
  }
  j["safety_events"] = ev;
  j["bem_failures"] = d.bem_failures;
  j["bem_timeouts"] = d.bem_timeouts;
  j["saturations"] = d.saturations;
  j["states"] = cli::counters_json(run.states);
  j["telemetry_dropped"] = run.telemetry_dropped;
  j["step_us"] = cli::percentiles(r.step_us);
  j["wake_latency_us"] = cli::percentiles(r.wake_latency_us);
  j["state_age_us"] = cli::percentiles(r.state_age_us);
  j["exit_code"] = run.exit.code;
  j["exit_reason"] = run.exit.reason;
  return j;
}

}  // namespace peic::apps
