// The shared part of an experiment file (configs/README.md).
#include "peic/core/run_settings.hpp"

#include "core/config_reader.hpp"

namespace peic {
namespace detail {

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
