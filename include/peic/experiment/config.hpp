// One experiment = one YAML file (configs/*.yaml, schema: configs/README.md),
// read in three parts: the controller's (control/config.hpp), the plant's
// (sim/plant_setup.hpp) and the learning pipeline's (the excitation, below).
// The programs that run both sides in one process read all three here; the
// controller and plant processes each read only their own part.
#pragma once

#include <string>
#include <vector>

#include "peic/control/config.hpp"
#include "peic/control/trajectory.hpp"
#include "peic/core/run_settings.hpp"
#include "peic/sim/plant_setup.hpp"

namespace peic {

/// Held-out validation of a GP fit (excitation.validation; experiment/learning.hpp,
/// configs/README.md "Held-out validation"). Every `every`-th block of `block_s`
/// seconds of the usable rows is held out (never trained on); each channel's RMS
/// error on those rows, relative to its RMS target there, must be <= its bound.
struct ValidationConfig {
  double block_s = 1.0;   ///< held-out block length [s]
  int every = 5;          ///< every k-th block is held out (k >= 2): 1/k of the data
  /// Bound on the relative validation error per channel: one value (every channel) or
  /// one per channel (H_a^e first, then H_u^e). Empty: kDefaultMaxValidationError.
  std::vector<double> max_error;
  int attempts = 3;       ///< fits per channel before the model is refused (>= 1)
};

/// Default bound when excitation.validation.max_error is not given: loose, it refuses a
/// GP that learned next to nothing (relative error ~1: at its prior mean). The shipped
/// GP configs set measured per-channel bounds (configs/README.md, "Held-out validation").
inline constexpr double kDefaultMaxValidationError = 0.5;

/// Excitation for the learning pipeline (Sec. III-A data; see configs/README.md).
struct ExcitationConfig {
  bool present = false;
  std::string mode;                        ///< "open_loop" | "closed_loop" (on top of a stabilizing controller)
  std::vector<control::SumOfSines> input;  ///< sum-of-sines input added to u, n entries
  double duration_s = 0.0;
  double reference_scale = 1.0;            ///< closed_loop: scale of the tracking reference
  double savgol_window_s = 0.05;           ///< Savitzky-Golay window for qdd estimation
  int savgol_order = 3;
  int max_points = 400;                    ///< training points kept (subsampled)
  std::string stabilizer;                  ///< closed_loop: config whose controller stabilizes the collection
  std::vector<control::SumOfSines> reference;  ///< closed_loop: collection reference (empty: trajectory x reference_scale)
  double settle_s = 1.0;                   ///< initial transient dropped from the data
  std::string sparse = "sod";              ///< GP: none | sod | vfe (peic::gp::SparseMethod)
  int num_basis = 300;                     ///< GP: M basis points per channel (sod / vfe)
  int restarts = 2;                        ///< GP: optimizer starts per channel
  int max_iterations = 200;                ///< GP: L-BFGS iterations per start
  bool normalize = true;                   ///< GP: normalize inputs and targets
  std::string qdd_inputs = "auto";         ///< GP: which qdd entries of x each channel uses: auto | own | all (learning.hpp)
  int experts = 1;                         ///< GP: > 1: local GP experts over regions of (q, qd) (gp/local.hpp), num_basis each
  int active_experts = 2;                  ///< GP: experts blended per query (experts > 1)
  ValidationConfig validation;             ///< held-out validation and its bound
};

struct ExperimentConfig {
  control::ControllerSetup controller;  ///< with its copy of the shared run settings
  sim::PlantSetup plant;                ///< with its copy of the shared run settings
  ExcitationConfig excitation;          ///< present: false unless the file has one
  /// The shared settings as the file gives them (both parts hold a copy; change
  /// one part's to change what that side does).
  const RunSettings& run() const { return controller.run; }
};

/// Parse and validate all three parts; throws peic::FileError("<path>: <key>: <what>").
ExperimentConfig load_experiment_config(const std::string& path);

}  // namespace peic
