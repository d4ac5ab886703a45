// The whole experiment file: the controller's and the plant's parts through
// their own loaders, and the learning pipeline's excitation (configs/README.md).
#include "peic/experiment/config.hpp"

#include <algorithm>
#include <cmath>

#include "control/sines_reader.hpp"
#include "core/config_reader.hpp"
#include "peic/gp/local.hpp"

namespace peic {
namespace {

using peic::detail::ConfigReader;

ExcitationConfig load_excitation(const std::string& path) {
  const ConfigReader r(path);
  auto [root, run] = peic::detail::open_experiment_file(r);
  const int n = run.n;
  ExcitationConfig x;
  if (!root["excitation"]) return x;
  const YAML::Node e = root["excitation"];
  r.check_keys(e, "excitation", {"mode", "input", "duration_s", "reference_scale", "savgol_window_s", "savgol_order",
                                 "max_points", "stabilizer", "reference", "settle_s", "sparse", "num_basis",
                                 "restarts", "max_iterations", "normalize", "qdd_inputs", "experts", "active_experts",
                                 "validation"});
  x.present = true;
  x.mode = r.str(r.need(e, "excitation", "mode"), "excitation.mode");
  if (x.mode != "open_loop" && x.mode != "closed_loop") r.fail("excitation.mode", "expected open_loop or closed_loop");
  x.input = peic::detail::read_sines_list(r, r.need(e, "excitation", "input"), "excitation.input");
  if (int(x.input.size()) != n) r.fail("excitation.input", "expected n entries");
  x.duration_s = r.num(r.need(e, "excitation", "duration_s"), "excitation.duration_s");
  x.reference_scale = r.num_or(e, "excitation", "reference_scale", 1.0);
  x.savgol_window_s = r.num_or(e, "excitation", "savgol_window_s", x.savgol_window_s);
  if (e["savgol_order"]) x.savgol_order = r.int32(e["savgol_order"], "excitation.savgol_order");
  if (e["max_points"]) x.max_points = r.int32(e["max_points"], "excitation.max_points");
  if (e["stabilizer"]) x.stabilizer = r.str(e["stabilizer"], "excitation.stabilizer");
  if (x.mode == "closed_loop" && x.stabilizer.empty())
    r.fail("excitation.stabilizer", "closed_loop excitation needs the stabilizing controller's config");
  if (e["reference"]) {
    x.reference = peic::detail::read_sines_list(r, e["reference"], "excitation.reference");
    if (int(x.reference.size()) != n) r.fail("excitation.reference", "expected n entries");
  }
  x.settle_s = r.num_or(e, "excitation", "settle_s", x.settle_s);
  if (e["sparse"]) {
    x.sparse = r.str(e["sparse"], "excitation.sparse");
    if (x.sparse != "none" && x.sparse != "sod" && x.sparse != "vfe") r.fail("excitation.sparse", "expected none, sod or vfe");
  }
  if (e["num_basis"]) x.num_basis = r.int32(e["num_basis"], "excitation.num_basis");
  if (e["restarts"]) x.restarts = r.int32(e["restarts"], "excitation.restarts");
  if (e["max_iterations"]) x.max_iterations = r.int32(e["max_iterations"], "excitation.max_iterations");
  if (e["normalize"]) x.normalize = r.as<bool>(e["normalize"], "excitation.normalize", "a boolean");
  if (e["qdd_inputs"]) {
    x.qdd_inputs = r.str(e["qdd_inputs"], "excitation.qdd_inputs");
    if (x.qdd_inputs != "auto" && x.qdd_inputs != "own" && x.qdd_inputs != "all")
      r.fail("excitation.qdd_inputs", "expected auto, own or all");
  }
  if (e["experts"]) x.experts = r.int32(e["experts"], "excitation.experts");
  if (x.experts < 1 || x.experts > gp::kMaxExperts)
    r.fail("excitation.experts", "expected 1.." + std::to_string(gp::kMaxExperts));
  if (e["active_experts"]) x.active_experts = r.int32(e["active_experts"], "excitation.active_experts");
  x.active_experts = std::min(x.active_experts, x.experts);
  if (x.active_experts < 1 || x.active_experts > gp::kMaxActiveExperts)
    r.fail("excitation.active_experts", "expected 1.." + std::to_string(gp::kMaxActiveExperts));
  if (e["validation"]) {
    const YAML::Node v = e["validation"];
    r.check_keys(v, "excitation.validation", {"block_s", "every", "max_error", "attempts"});
    ValidationConfig& val = x.validation;
    val.block_s = r.num_or(v, "excitation.validation", "block_s", val.block_s);
    if (v["every"]) val.every = r.int32(v["every"], "excitation.validation.every");
    if (v["attempts"]) val.attempts = r.int32(v["attempts"], "excitation.validation.attempts");
    if (v["max_error"]) {
      if (v["max_error"].IsSequence()) val.max_error = r.numbers(v["max_error"], "excitation.validation.max_error");
      else val.max_error = {r.num(v["max_error"], "excitation.validation.max_error")};
    }
    if (!(val.block_s > 0) || !std::isfinite(val.block_s)) r.fail("excitation.validation.block_s", "must be positive");
    if (val.every < 2) r.fail("excitation.validation.every", "must be >= 2 (every k-th block is held out)");
    if (val.attempts < 1) r.fail("excitation.validation.attempts", "must be >= 1");
    const std::size_t dof = static_cast<std::size_t>(run.n + run.m);
    if (v["max_error"] && val.max_error.size() != 1 && val.max_error.size() != dof)
      r.fail("excitation.validation.max_error", "expected one number or " + std::to_string(dof) + " (one per channel)");
    for (double b : val.max_error)
      if (!(b >= 0) || !std::isfinite(b))
        r.fail("excitation.validation.max_error", "bounds must be finite and >= 0 (relative RMS error)");
  }
  if (!(x.duration_s > 0)) r.fail("excitation.duration_s", "must be positive");
  if (!(x.savgol_window_s > 0) || x.savgol_order < 2)
    r.fail("excitation.savgol_order", "qdd needs savgol_order >= 2 and a positive window");
  if (x.max_points < 2 || x.num_basis < 1 || x.restarts < 1 || x.max_iterations < 1)
    r.fail("excitation", "max_points >= 2, num_basis >= 1, restarts >= 1, max_iterations >= 1");
  return x;
}

}  // namespace

ExperimentConfig load_experiment_config(const std::string& path) {
  ExperimentConfig c;
  c.controller = control::load_controller_setup(path);
  c.plant = sim::load_plant_setup(path);
  c.excitation = peic::detail::with_yaml_errors(path, [&] { return load_excitation(path); });
  return c;
}

}  // namespace peic
