#include "peic/control/controller_stack.hpp"

#include <stdexcept>
#include <vector>

#include "peic/control/gp_residual.hpp"
#include "peic/control/local_gp_residual.hpp"
#include "peic/core/error.hpp"
#include "peic/dynamics/nominal_models.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "peic/gp/model_file.hpp"

namespace peic::control {

std::unique_ptr<DynamicsModel> make_nominal(const ControllerSetup& cfg) {
  try {
    return make_nominal_model(cfg.nominal, cfg.run.description);
  } catch (const FileError&) {
    throw;
  } catch (const Error& e) {
    throw FileError(cfg.run.path, std::string("controller.nominal: ") + e.what());
  }
}

ControllerStack make_controller(const ControllerSetup& cfg, const std::string& repo_root) {
  const RobotDescription& rd = cfg.run.description;
  ControllerStack s;
  if (cfg.model == ControllerModelKind::kPhysical) {
    s.model = make_physical_model(rd, resolve_data_path(repo_root, cfg.urdf));
  } else {
    s.model = make_nominal(cfg);
  }
  if (s.model->dof() != rd.dof() || s.model->num_actuated() != rd.num_actuated)
    throw FileError(cfg.run.path, "controller.nominal: model '" + s.model->name() + "' does not fit robot " + cfg.run.robot);
  if (cfg.model == ControllerModelKind::kGp) {
    const std::string gp_path = resolve_data_path(repo_root, cfg.gp_model);
    try {
      if (gp::model_file_kind(gp_path) == gp::ModelKind::kLocal) {
        s.local_gp = std::make_unique<gp::LocalGpModel>(gp::load_local_model(gp_path));
        s.residual = std::make_unique<LocalGpResidual>(*s.local_gp, s.model->dof(), cfg.gp_linear_qdd);
      } else {
        s.gp = std::make_unique<gp::GpModel>(gp::load_model(gp_path));
        s.residual = std::make_unique<GpResidual>(*s.gp, s.model->dof(), cfg.gp_linear_qdd);
      }
    } catch (const std::invalid_argument& e) {
      throw FileError(gp_path, e.what());
    }
  }
  const RobotModel rm(*s.model, s.residual.get());
  try {
    if (cfg.law == ControlLaw::kEic)
      s.controller = std::make_unique<EicController>(rm, cfg.controller_config());
    else if (cfg.law == ControlLaw::kLqr)
      s.controller = std::make_unique<LqrController>(rm, cfg.controller_config());
    else
      s.controller = std::make_unique<PeicController>(rm, cfg.controller_config());
  } catch (const std::invalid_argument& e) {
    throw FileError(cfg.run.path, e.what());
  }
  return s;
}

}  // namespace peic::control
