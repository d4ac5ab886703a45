// One experiment = one YAML file (configs/*.yaml): robot, control law, model,
// gains, trajectory, rates, limits, sensors. Schema: configs/README.md.
// Loading is strict: an unknown key, a missing field or a wrong type throws
// peic::FileError naming the file and the key.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "peic/control/controller.hpp"

namespace peic {

/// Which model the controller uses.
enum class ControllerModelKind {
  kPhysical,  ///< the physical (URDF rigid-body) model: the paper's "model-based" EIC
  kNominal,   ///< a nominal model alone (zero GP error)
  kGp,        ///< S^gp: nominal model + trained GP, eq. (16)
};

struct SensorConfig {
  std::vector<double> counts_per_rev;  ///< encoder counts per revolution, one per coordinate (0: not quantized)
  double velocity_cutoff_hz = 50.0;    ///< derivative filter cutoff (Quanser: 2 pi 50 rad/s)
  double noise_std = 0.0;              ///< extra white noise on the angles [rad]
  std::uint64_t seed = 1;
};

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
  // Added for the learning pipeline (peic/experiment/learning.hpp); all optional.
  std::string stabilizer;                  ///< closed_loop: config whose controller stabilizes the collection
  std::vector<control::SumOfSines> reference;  ///< closed_loop: collection reference (empty: trajectory x reference_scale)
  double settle_s = 1.0;                   ///< initial transient dropped from the data
  std::string sparse = "sod";              ///< GP: none | sod | vfe (peic::gp::SparseMethod)
  int num_basis = 300;                     ///< GP: M basis points per channel (sod / vfe)
  int restarts = 2;                        ///< GP: optimizer starts per channel
  int max_iterations = 200;                ///< GP: L-BFGS iterations per start
  bool normalize = true;                   ///< GP: normalize inputs and targets
  std::string qdd_inputs = "auto";         ///< GP: which qdd entries of x each channel uses: auto | own | all (learning.hpp)
};

struct ExperimentConfig {
  std::string path;  ///< the file it came from
  std::string name;
  std::string robot;  ///< "furuta" | "leg"
  control::ControlLaw law = control::ControlLaw::kEic;
  ControllerModelKind model = ControllerModelKind::kPhysical;
  std::string nominal;   ///< nominal model name (model: nominal | gp)
  std::string gp_model;  ///< GP model file, relative to the repository (model: gp)
  /// model: gp -- beyond the data's qdd range the mean is linear in qdd (true, "linear") or the
  /// plain GP's, decaying to the prior mean (false, "decay"); control/gp_residual.hpp.
  bool gp_linear_qdd = true;
  std::string urdf, mjcf;  ///< relative to the repository
  double rate_hz = 400.0;
  double duration_s = 30.0;
  double balance_loss_limit = 0.3;  ///< |q_u| above this [rad] ends the run as "fell"
  std::vector<double> input_limits;
  std::vector<double> initial_q;    ///< plant start (default: zeros)
  control::Trajectory trajectory;
  control::GainSchedule gains;
  control::BemOptions bem;
  control::BemDerivative bem_derivative = control::BemDerivative::kNeglect;
  double bem_derivative_cutoff_hz = 5.0;
  double bem_filter_hz = 0.0;  ///< low-pass on the BEM estimate eq. (21) tracks; 0: off
  std::vector<int> balance_coords;  ///< PEIC q_au (indices within q_a)
  SensorConfig sensors;
  ExcitationConfig excitation;

  /// The controller's settings from this experiment.
  control::ControllerConfig controller_config() const;
  /// A path of the config made absolute against the repository root.
  static std::string resolve(const std::string& repo_root, const std::string& rel);
};

/// Parse and validate; throws peic::FileError("<path>: <key>: <what>").
ExperimentConfig load_experiment_config(const std::string& path);

const char* to_string(control::ControlLaw law);
const char* to_string(ControllerModelKind kind);

}  // namespace peic
