// Fixtures of the control benchmarks: a controller as the loop runs it, a GP model of
// M = 256 basis points per channel built in the setup (no model file), and realistic
// sensor inputs recorded from an in-process closed-loop run.
//
//   furuta_eic_gp : EIC on S^gp, nominal furuta_n1      (configs/furuta_eic_gp_n1.yaml)
//   leg_peic_gp   : PEIC on S^gp, nominal leg_nominal   (configs/leg_peic_physical.yaml's
//                   gains/trajectory/rate with controller.model = gp)
//   leg_eic_model : EIC with the physical (URDF) model  (configs/leg_eic_physical.yaml)
//
// The GP: a closed-loop run of the physical-model controller of the same robot
// (furuta_eic_physical / leg_peic_physical, 30 s, MuJoCo plant, sensor model) gives
// x = (q_meas, qd_meas, qdd_true) and noise-free targets H^e = (D_p qdd + H_p) - (Dbar qdd +
// Hbar), physical minus nominal inverse dynamics, so S^gp ~ the physical model (qdd_u inputs
// masked, as the learning pipeline does); 1500 rows, subset of data
// with M = 256 basis points per channel, fixed heuristic hyperparameters (l_i = 3 std of input
// i, sf2 = mean y^2, noise sf2/100; see fit_residual). Replay: a 30 s closed-loop run of the benchmarked controller
// itself on the MuJoCo plant (or, if it loses balance, the physical controller's run).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "peic/control/controller_stack.hpp"
#include "peic/control/controller.hpp"
#include "peic/experiment/closed_loop.hpp"
#include "peic/gp/gp_model.hpp"

namespace peic::bench {

struct ControlFixture {
  std::string name;
  ExperimentConfig cfg;                   ///< the benchmarked controller's experiment
  control::ControllerStack stack;      ///< model, GP, residual, controller
  std::vector<control::SensorReading> readings;  ///< replayed sensor inputs (model coordinates)
  bool replay_self = false;               ///< readings from the benchmarked controller's own closed loop
  // BEM inputs of each replayed step, as the loop had them: q, qd, v^ext and the warm start
  std::vector<VecNd> bem_q, bem_qd, bem_v, bem_qe0;
  double setup_seconds = 0.0;
};

/// Builds (once per process, cached) the fixture of a case; throws on an unknown name.
ControlFixture& control_fixture(const std::string& name);

/// The three case names, in benchmark order.
const std::vector<std::string>& control_cases();

/// The repository root (PEIC_REPO environment variable, else the source tree).
std::string repo_root();

}  // namespace peic::bench
