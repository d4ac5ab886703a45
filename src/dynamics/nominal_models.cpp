#include "peic/dynamics/nominal_models.hpp"

#include <Eigen/Cholesky>

#include "peic/core/error.hpp"

namespace peic {

std::unique_ptr<DynamicsModel> make_nominal_model(const std::string& name) {
  if (name == "furuta_n1") return std::make_unique<NominalFurutaN1>();
  if (name == "furuta_n2") return std::make_unique<NominalFurutaN2>();
  if (name == "leg_nominal") return std::make_unique<NominalLeg>();
  throw Error("unknown nominal model '" + name + "' (expected furuta_n1, furuta_n2 or leg_nominal)");
}

ConstantInertiaModel::ConstantInertiaModel(const Eigen::MatrixXd& D0, int num_actuated,
                                           std::unique_ptr<PhysicalModel> gravity, std::string name)
    : num_actuated_(num_actuated), gravity_(std::move(gravity)), name_(std::move(name)) {
  if (D0.rows() != D0.cols() || D0.rows() < 2 || D0.rows() > kMaxDof)
    throw Error("ConstantInertiaModel: D0 must be square, 2 to " + std::to_string(kMaxDof) + " coordinates");
  if (!D0.allFinite() || !D0.isApprox(D0.transpose(), 1e-12) || Eigen::LLT<Eigen::MatrixXd>(D0).info() != Eigen::Success)
    throw Error("ConstantInertiaModel: D0 must be finite, symmetric and positive definite");
  if (num_actuated < 1 || num_actuated >= D0.rows()) throw Error("ConstantInertiaModel: need 1 <= n < n + m");
  if (gravity_ && (gravity_->dof() != D0.rows() || gravity_->num_actuated() != num_actuated))
    throw Error("ConstantInertiaModel: the gravity model's coordinates do not match D0");
  D0_ = D0;
}

std::unique_ptr<DynamicsModel> make_nominal_model(const std::string& name, const RobotDescription& robot) {
  const auto it = robot.nominal_models.find(name);
  if (it == robot.nominal_models.end()) {
    if (robot.nominal_models.empty()) return make_nominal_model(name);
    std::string known;
    for (const auto& kv : robot.nominal_models) known += (known.empty() ? "" : ", ") + kv.first;
    throw Error("unknown nominal model '" + name + "' (robot " + robot.robot + " has " + known +
                "; built in: furuta_n1, furuta_n2, leg_nominal)");
  }
  const NominalModelSpec& spec = it->second;
  const std::string label = robot.robot + "-" + name;
  if (!spec.urdf.empty()) return make_physical_model(robot, spec.urdf, label);
  std::unique_ptr<PhysicalModel> gravity;
  if (!spec.gravity_urdf.empty()) gravity = make_physical_model(robot, spec.gravity_urdf, label + "-gravity");
  try {
    return std::make_unique<ConstantInertiaModel>(spec.inertia, robot.num_actuated, std::move(gravity), label);
  } catch (const Error& e) {
    throw FileError(robot.source, "nominal_models." + name + ": " + e.what());
  }
}

}  // namespace peic
