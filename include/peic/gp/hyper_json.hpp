// JSON used by the peic_gp tool: hyperparameter files and `info` output.
//   hyper.json: {"outputs": [{"name", "lengthscales", "signal_var", "noise_var"}, ...]}
#pragma once

#include <string>
#include <vector>

#include "peic/gp/gp_model.hpp"
#include "peic/gp/local.hpp"

namespace peic::gp {

struct NamedHyper {
  std::string name;
  ChannelHyper hyper;
};

/// Reads hyper.json; throws peic::FileError naming the entry and field at fault.
std::vector<NamedHyper> read_hyper_json(const std::string& path);

/// {"outputs": [{"name", "lengthscales", "signal_var", "noise_var", "log_marginal_likelihood",
///   "prior_mean", "jitter", "n_basis"}], "inputs", "n_train", "n_basis", "sparse", "normalize_inputs",
///   "normalize_targets", "format_version"}; hyperparameters in raw units.
std::string model_info_json(const GpModel& model);
/// {"format_version", "kind": "local", "experts", "active_experts", "gate_scale", "centers",
///  "expert_models": [each expert's model_info_json]} (local.hpp).
std::string model_info_json(const LocalGpModel& model);

/// hyper.json text for the model's hyperparameters (round trip with read_hyper_json).
std::string hyper_json(const GpModel& model);

}  // namespace peic::gp
