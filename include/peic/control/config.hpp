// The controller's part of an experiment file (configs/*.yaml, schema:
// configs/README.md): law, model, gains, trajectory, BEM options, and the
// shared run settings. What the controller process reads; the plant's part is
// in sim/plant_setup.hpp. Loading is strict: an unknown key, a missing field or a
// wrong type throws peic::FileError naming the file and the key.
#pragma once

#include <string>
#include <vector>

#include "peic/control/controller.hpp"
#include "peic/core/run_settings.hpp"

namespace peic {

/// Which model the controller uses.
enum class ControllerModelKind {
  kPhysical,  ///< the physical (URDF rigid-body) model: the paper's "model-based" EIC
  kNominal,   ///< a nominal model alone (zero GP error)
  kGp,        ///< S^gp: nominal model + trained GP, eq. (16)
};

namespace control {

struct ControllerSetup {
  RunSettings run;
  ControlLaw law = ControlLaw::kEic;
  ControllerModelKind model = ControllerModelKind::kPhysical;
  std::string nominal;   ///< nominal model name (model: nominal | gp)
  std::string gp_model;  ///< GP model file, relative to the repository (model: gp)
  /// model: gp -- beyond the data's qdd range the mean is linear in qdd (true, "linear") or the
  /// plain GP's, decaying to the prior mean (false, "decay"); control/gp_residual.hpp.
  bool gp_linear_qdd = true;
  std::string urdf;  ///< the physical model's URDF, relative to the repository (model: physical)
  Trajectory trajectory;
  GainSchedule gains;
  BemOptions bem;
  BemDerivative bem_derivative = BemDerivative::kNeglect;
  double bem_derivative_cutoff_hz = 5.0;
  double bem_filter_hz = 0.0;  ///< low-pass on the BEM estimate eq. (21) tracks; 0: off
  std::vector<int> balance_coords;  ///< PEIC q_au (indices within q_a)
  Eigen::VectorXd lqr_q, lqr_r;     ///< law lqr: diagonal weights (controller.hpp, ControllerConfig)

  /// The controller's settings.
  ControllerConfig controller_config() const;
};

/// Parse and validate the controller's part; throws peic::FileError("<path>: <key>: <what>").
ControllerSetup load_controller_setup(const std::string& path);

}  // namespace control

const char* to_string(control::ControlLaw law);
const char* to_string(ControllerModelKind kind);

}  // namespace peic
