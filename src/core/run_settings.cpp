// The shared part of an experiment file (configs/README.md).
#include "peic/core/run_settings.hpp"

#include "core/config_reader.hpp"

namespace peic {
namespace detail {

std::pair<YAML::Node, RunSettings> open_experiment_file(const ConfigReader& r) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(r.path());
  } catch (const YAML::BadFile&) {
    throw FileError(r.path(), "cannot open the experiment config");
  } catch (const YAML::Exception& e) {
    throw FileError(r.path(), std::string("YAML syntax: ") + e.what());
  }
  r.check_keys(root, "", experiment_top_level_keys());
  RunSettings s;
  s.path = r.path();
  s.name = r.str(r.need(root, "", "name"), "name");
  s.robot = r.str(r.need(root, "", "robot"), "robot");
  try {
    s.description = robot_description(s.robot);
  } catch (const Error&) {
    r.fail("robot", "expected " + known_robots() + ", got '" + s.robot + "'");
  }
  s.n = s.description.num_actuated;
  s.m = s.description.dof() - s.n;
  s.rate_hz = r.num(r.need(root, "", "rate_hz"), "rate_hz");
  if (!(s.rate_hz > 0)) r.fail("rate_hz", "must be positive");
  s.duration_s = r.num(r.need(root, "", "duration_s"), "duration_s");
  s.balance_loss_limit = r.num(r.need(root, "", "balance_loss_limit"), "balance_loss_limit");
  s.input_limits = r.numbers(r.need(root, "", "input_limits"), "input_limits");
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
