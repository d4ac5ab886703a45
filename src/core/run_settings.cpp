// The shared part of an experiment file (configs/README.md).
#include "peic/core/run_settings.hpp"

#include <cmath>

#include "core/config_reader.hpp"

namespace peic {
namespace detail {
namespace {

double positive(const ConfigReader& r, const YAML::Node& n, const std::string& where, const std::string& key,
                double def) {
  const double v = r.num_or(n, where, key, def);
  if (!(v > 0) || !std::isfinite(v)) r.fail(ConfigReader::join(where, key), "must be a positive number");
  return v;
}

std::string word(const ConfigReader& r, const YAML::Node& n, const std::string& where, const std::string& key,
                 const std::string& def, const std::vector<std::string>& allowed) {
  if (!n[key]) return def;
  const std::string v = r.str(n[key], ConfigReader::join(where, key));
  for (const std::string& a : allowed)
    if (v == a) return v;
  std::string list;
  for (const std::string& a : allowed) list += (list.empty() ? "" : " | ") + a;
  r.fail(ConfigReader::join(where, key), "expected " + list + ", got '" + v + "'");
}

SafetySettings read_safety(const ConfigReader& r, const YAML::Node& n) {
  SafetySettings s;
  if (!n) return s;
  const std::string w = "safety";
  r.check_keys(n, w, {"stale_periods", "grace_s", "wait_first_s", "velocity_limit", "watchdog_ms",
                      "controller_silence_s", "missing_readings", "device_lost_s"});
  s.stale_periods = positive(r, n, w, "stale_periods", s.stale_periods);
  s.grace_s = r.num_or(n, w, "grace_s", s.grace_s);
  if (!(s.grace_s >= 0) || !std::isfinite(s.grace_s)) r.fail("safety.grace_s", "must be >= 0");
  s.wait_first_s = positive(r, n, w, "wait_first_s", s.wait_first_s);
  s.velocity_limit = r.num_or(n, w, "velocity_limit", s.velocity_limit);
  if (!(s.velocity_limit > 0)) r.fail("safety.velocity_limit", "must be > 0 (.inf: no limit)");
  s.watchdog_ms = positive(r, n, w, "watchdog_ms", s.watchdog_ms);
  s.controller_silence_s = positive(r, n, w, "controller_silence_s", s.controller_silence_s);
  if (n["missing_readings"]) {
    s.missing_readings = r.int32(n["missing_readings"], "safety.missing_readings");
    if (s.missing_readings < 1) r.fail("safety.missing_readings", "must be >= 1 (periods)");
  }
  s.device_lost_s = positive(r, n, w, "device_lost_s", s.device_lost_s);
  return s;
}

ProcessRealtime read_process(const ConfigReader& r, const YAML::Node& n, const std::string& w, ProcessRealtime p) {
  if (!n) return p;
  r.check_keys(n, w, {"policy", "priority", "cpu"});
  p.policy = word(r, n, w, "policy", p.policy, {"ignore", "preferred", "required"});
  if (n["priority"]) {
    p.priority = r.int32(n["priority"], w + ".priority");
    if (p.priority < 1 || p.priority > 99) r.fail(w + ".priority", "must be in [1, 99] (SCHED_FIFO)");
  }
  if (n["cpu"]) {
    p.cpu = r.int32(n["cpu"], w + ".cpu");
    if (p.cpu < -1) r.fail(w + ".cpu", "must be >= 0 (-1: no pinning)");
  }
  return p;
}

RealtimeSettings read_realtime(const ConfigReader& r, const YAML::Node& n) {
  RealtimeSettings s;
  if (!n) return s;
  const std::string w = "realtime";
  r.check_keys(n, w, {"controller", "plant", "trigger", "arrival_slack_periods", "phase_lock_us", "stall_ms",
                      "stall_policy"});
  s.controller = read_process(r, n["controller"], "realtime.controller", s.controller);
  s.plant = read_process(r, n["plant"], "realtime.plant", s.plant);
  s.trigger = word(r, n, w, "trigger", s.trigger, {"arrival", "clock", "state"});
  s.arrival_slack_periods = r.num_or(n, w, "arrival_slack_periods", s.arrival_slack_periods);
  if (!(s.arrival_slack_periods >= 0 && s.arrival_slack_periods < 1))
    r.fail("realtime.arrival_slack_periods", "must be in [0, 1) (periods)");
  s.phase_lock_us = r.num_or(n, w, "phase_lock_us", s.phase_lock_us);
  if (!(s.phase_lock_us >= 0) || !std::isfinite(s.phase_lock_us)) r.fail("realtime.phase_lock_us", "must be >= 0");
  s.stall_ms = positive(r, n, w, "stall_ms", s.stall_ms);
  s.stall_policy = word(r, n, w, "stall_policy", s.stall_policy, {"pause", "catch-up"});
  return s;
}

}  // namespace

std::pair<YAML::Node, RunSettings> open_experiment_file(const ConfigReader& r) {
  const YAML::Node root = r.load("the experiment config");
  r.check_keys(root, "", experiment_top_level_keys());
  RunSettings s;
  s.path = r.path();
  s.name = r.str(r.need(root, "", "name"), "name");
  s.robot = r.str(r.need(root, "", "robot"), "robot");
  if (is_robot_file(s.robot)) {
    // A robot file, relative to this file's directory (the robot's files travel together).
    s.description = load_robot_file(beside_file(r.path(), s.robot));  // its own errors name it
  } else {
    try {
      s.description = robot_description(s.robot);
    } catch (const Error&) {
      r.fail("robot", "expected " + known_robots() + " or a robot file (*.yaml), got '" + s.robot + "'");
    }
  }
  const RobotDescription& d = s.description;
  s.n = d.num_actuated;
  s.m = d.dof() - s.n;
  s.rate_hz = r.num(r.need(root, "", "rate_hz"), "rate_hz");
  if (!(s.rate_hz > 0)) r.fail("rate_hz", "must be positive");
  s.duration_s = r.num(r.need(root, "", "duration_s"), "duration_s");
  // A robot file gives the balance limit and the input limits; the experiment may override them.
  s.balance_loss_limit = root["balance_loss_limit"] || d.balance_loss_limit <= 0
                             ? r.num(r.need(root, "", "balance_loss_limit"), "balance_loss_limit")
                             : d.balance_loss_limit;
  if (!(s.balance_loss_limit > 0)) r.fail("balance_loss_limit", "must be positive");
  s.input_limits = root["input_limits"] || d.input_limits.empty()
                       ? r.numbers(r.need(root, "", "input_limits"), "input_limits")
                       : d.input_limits;
  if (int(s.input_limits.size()) != s.n) r.fail("input_limits", "expected n = " + std::to_string(s.n) + " entries");
  for (double v : s.input_limits)
    if (!(v > 0)) r.fail("input_limits", "entries must be positive");
  s.safety = read_safety(r, root["safety"]);
  s.realtime = read_realtime(r, root["realtime"]);
  if (s.realtime.phase_lock_us * 1e-6 >= 1.0 / s.rate_hz)
    r.fail("realtime.phase_lock_us", "must be shorter than the control period");
  return {root, s};
}

}  // namespace detail

RunSettings load_run_settings(const std::string& path) {
  return detail::with_yaml_errors(path, [&] { return detail::open_experiment_file(detail::ConfigReader(path)).second; });
}

std::string resolve_data_path(const std::string& repo_root, const std::string& rel) {
  if (rel.empty() || rel[0] == '/') return rel;
  return repo_root + "/" + rel;
}

}  // namespace peic
