#include "peic/dynamics/physical_model.hpp"

#include <cmath>
#include <utility>

#include "peic/dynamics/urdf_loader.hpp"

namespace peic {
namespace {

std::string join(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

std::vector<std::string> chain_joint_names(const RigidBodyChain& chain) {
  std::vector<std::string> names;
  for (const auto& b : chain.bodies()) names.push_back(b.joint_name);
  return names;
}

}  // namespace

PhysicalModel::PhysicalModel(RigidBodyChain chain, const std::vector<std::string>& actuated,
                             const std::vector<std::string>& unactuated, const std::vector<DriveParameters>& drives,
                             std::string name, const Eigen::MatrixXd& joint_from_model)
    : chain_(std::move(chain)), num_actuated_(static_cast<int>(actuated.size())), name_(std::move(name)) {
  const std::string& file = chain_.source();
  const int n = chain_.dof();
  joint_names_ = actuated;
  joint_names_.insert(joint_names_.end(), unactuated.begin(), unactuated.end());
  if (actuated.empty()) throw FileError(file, "the physical model needs at least one actuated joint");
  std::vector<bool> used(static_cast<size_t>(n), false);
  for (size_t i = 0; i < joint_names_.size(); ++i) {
    const int c = chain_.joint_index(joint_names_[i]);
    if (c < 0) {
      throw FileError(file, "joint '" + joint_names_[i] + "' not found in the chain (its joints: " +
                                join(chain_joint_names(chain_)) + ")");
    }
    if (used[static_cast<size_t>(c)]) throw FileError(file, "joint '" + joint_names_[i] + "' is listed twice");
    used[static_cast<size_t>(c)] = true;
    chain_index_[i] = c;
  }
  for (int c = 0; c < n; ++c) {
    if (!used[static_cast<size_t>(c)]) {
      throw FileError(file, "joint '" + chain_.body(c).joint_name +
                                "' is in the chain but listed neither as actuated nor as unactuated");
    }
  }
  if (drives.empty()) {
    drives_.assign(actuated.size(), DriveParameters{});
  } else if (drives.size() != actuated.size()) {
    throw FileError(file, "got " + std::to_string(drives.size()) + " drive parameter sets for " +
                              std::to_string(actuated.size()) + " actuated joints");
  } else {
    drives_ = drives;
  }
  input_scale_ = drives_.front().gain;
  for (size_t i = 0; i < drives_.size(); ++i) {
    const DriveParameters& d = drives_[i];
    if (!(d.gain > 0.0) || d.armature < 0.0 || d.damping < 0.0 || d.back_emf < 0.0) {
      throw FileError(file, "drive of joint '" + actuated[i] +
                                "': gain must be positive and back_emf, armature, damping non-negative");
    }
    if (std::abs(d.gain - input_scale_) > 1e-12 * input_scale_) {
      throw FileError(file, "drives with different gains are not supported (D would not be symmetric): joint '" +
                                actuated[i] + "'");
    }
  }
  for (int i = 0; i < n; ++i) {
    viscous_[i] = chain_.body(chain_index_[i]).damping;
    if (i < num_actuated_) {
      const DriveParameters& d = drives_[static_cast<size_t>(i)];
      armature_[i] = d.armature;
      viscous_[i] += d.damping + d.gain * d.back_emf;
    }
  }
  try {
    check_joint_from_model(joint_from_model, n, num_actuated_, "physical model '" + name_ + "'");
  } catch (const Error& e) {
    throw FileError(file, e.what());
  }
  mapped_ = !is_identity_map(joint_from_model);
  J_ = mapped_ ? MatNd(joint_from_model) : MatNd(MatNd::Identity(n, n));
}

std::unique_ptr<PhysicalModel> make_physical_model(const std::string& urdf_path,
                                                   const std::vector<std::string>& actuated_joint_names,
                                                   const std::vector<std::string>& unactuated_joint_names,
                                                   const std::vector<DriveParameters>& drives,
                                                   const std::string& name,
                                                   const Eigen::MatrixXd& joint_from_model) {
  RigidBodyChain chain = load_urdf_chain(urdf_path);
  const std::string model_name =
      name.empty() ? (chain.robot_name().empty() ? "physical" : chain.robot_name() + "-physical") : name;
  return std::make_unique<PhysicalModel>(std::move(chain), actuated_joint_names, unactuated_joint_names, drives,
                                         model_name, joint_from_model);
}

std::unique_ptr<PhysicalModel> make_physical_model(const RobotDescription& robot, const std::string& urdf_path,
                                                   const std::string& name) {
  const std::vector<std::string> act(robot.joints.begin(), robot.joints.begin() + robot.num_actuated);
  const std::vector<std::string> unact(robot.joints.begin() + robot.num_actuated, robot.joints.end());
  return make_physical_model(urdf_path, act, unact, robot.drives, name, robot.joint_from_model);
}

}  // namespace peic
