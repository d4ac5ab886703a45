// A controller built from the controller's part of an experiment file, with the
// models it points to, owned together (the models outlive the controller).
#pragma once

#include <memory>
#include <string>

#include "peic/control/config.hpp"
#include "peic/control/controller.hpp"
#include "peic/control/residual_model.hpp"
#include "peic/dynamics/model.hpp"
#include "peic/gp/gp_model.hpp"
#include "peic/gp/local.hpp"

namespace peic::control {

struct ControllerStack {
  std::unique_ptr<DynamicsModel> model;     ///< physical or nominal
  std::unique_ptr<gp::GpModel> gp;          ///< model: gp, a single-GP model file
  std::unique_ptr<gp::LocalGpModel> local_gp;  ///< model: gp, a local-experts model file (gp/local.hpp)
  std::unique_ptr<ResidualModel> residual;  ///< model: gp
  std::unique_ptr<BalanceController> controller;
};

/// The nominal model controller.nominal names (a robot file's, else a built-in one);
/// throws peic::FileError naming the config (or the robot file) and the key.
std::unique_ptr<DynamicsModel> make_nominal(const ControllerSetup& setup);

/// Builds the controller; paths are relative to repo_root. Throws peic::FileError
/// naming the config or the model file.
ControllerStack make_controller(const ControllerSetup& setup, const std::string& repo_root);

}  // namespace peic::control
