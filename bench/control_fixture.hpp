// Fixtures of the control benchmarks: each case is an experiment config as it ships, its
// controller built as peic_controller builds it, and the sensor readings of that
// controller's own balanced closed-loop run on the MuJoCo plant (30 s, sensor model).
//
//   furuta_eic_gp : EIC on S^gp, nominal furuta_n1 (configs/furuta_eic_gp_n1.yaml)
//   leg_peic_gp   : PEIC on S^gp, nominal leg_nominal (configs/leg_peic_gp.yaml)
//   leg_peic_model: PEIC with the physical (URDF) model (configs/leg_peic_physical.yaml; the
//                   leg's EIC falls, the paper's point, so it has no balanced run to replay)
//
// The GP of a GP case is trained in the setup by the learning pipeline peic_learn runs
// (experiment::learn: the config's excitation, Savitzky-Golay qdd, H^e targets, VFE fit,
// --seed 1), so M is the config's num_basis (furuta 200, leg 150). A case whose own run
// loses its balance is an error: the benchmark measures the step on states the
// controller itself produces.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "peic/control/controller.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/experiment/closed_loop.hpp"
#include "peic/gp/gp_model.hpp"

namespace peic::bench {

struct ControlFixture {
  std::string name;
  ExperimentConfig cfg;                          ///< the benchmarked controller's experiment
  control::ControllerStack stack;                ///< model, GP, residual, controller
  std::vector<control::SensorReading> readings;  ///< its own run's sensor inputs (model coordinates)
  // BEM inputs of each replayed step, as the loop had them: q, qd, v^ext and the warm start
  std::vector<VecNd> bem_q, bem_qd, bem_v, bem_qe0;
  double train_seconds = 0.0, setup_seconds = 0.0;
};

/// Builds (once per process, cached) the fixture of a case; throws on an unknown name or
/// when the case's own closed-loop run falls.
ControlFixture& control_fixture(const std::string& name);

/// The three case names, in benchmark order.
const std::vector<std::string>& control_cases();

/// The repository root (PEIC_REPO environment variable, else the source tree).
std::string repo_root();

}  // namespace peic::bench
