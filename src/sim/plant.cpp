#include "peic/sim/plant.hpp"

#include <cmath>
#include <cstdio>

#include "peic/core/error.hpp"

namespace peic::sim {

MujocoPlant::MujocoPlant(const std::string& mjcf_path, const std::vector<std::string>& joints, int num_actuated)
    : model_(load_mjcf(mjcf_path)), data_(make_data(*model_)) {
  if (num_actuated <= 0 || num_actuated > static_cast<int>(joints.size()))
    throw FileError(mjcf_path, "MujocoPlant: num_actuated out of range");
  if (model_->nv != static_cast<int>(joints.size()))
    throw FileError(mjcf_path, "MujocoPlant: the model has " + std::to_string(model_->nv) +
                                   " degrees of freedom, expected " + std::to_string(joints.size()));
  for (std::size_t k = 0; k < joints.size(); ++k) {
    const int j = joint_index(*model_, joints[k]);
    if (model_->jnt_type[j] != mjJNT_HINGE && model_->jnt_type[j] != mjJNT_SLIDE)
      throw FileError(mjcf_path, "joint '" + joints[k] + "' is neither a hinge nor a slide");
    joint_id_.push_back(j);
    qpos_adr_.push_back(model_->jnt_qposadr[j]);
    dof_adr_.push_back(model_->jnt_dofadr[j]);
    if (static_cast<int>(k) < num_actuated) {
      int act = -1;
      for (int a = 0; a < model_->nu; ++a)
        if (model_->actuator_trntype[a] == mjTRN_JOINT && model_->actuator_trnid[2 * a] == j) act = a;
      if (act < 0) throw FileError(mjcf_path, "no actuator drives the actuated joint '" + joints[k] + "'");
      actuator_.push_back(act);
    }
  }
}

double MujocoPlant::input_limit(int i) const {
  const int a = actuator_[i];
  if (!model_->actuator_ctrllimited[a]) return 1e300;
  return std::min(-model_->actuator_ctrlrange[2 * a], model_->actuator_ctrlrange[2 * a + 1]);
}

bool MujocoPlant::prismatic(int i) const { return model_->jnt_type[joint_id_[i]] == mjJNT_SLIDE; }

bool MujocoPlant::joint_range(int i, double& lo, double& hi) const {
  const int j = joint_id_[i];
  if (!model_->jnt_limited[j]) return false;
  lo = model_->jnt_range[2 * j];
  hi = model_->jnt_range[2 * j + 1];
  return true;
}

void MujocoPlant::reset(const Eigen::VectorXd& q0) {
  mj_resetData(model_.get(), data_.get());
  for (int i = 0; i < dof(); ++i) data_->qpos[qpos_adr_[i]] = q0.size() > i ? q0[i] : 0.0;
  mj_forward(model_.get(), data_.get());
}

void MujocoPlant::set_input(const Eigen::Ref<const Eigen::VectorXd>& u) noexcept {
  for (int i = 0; i < num_inputs(); ++i) data_->ctrl[actuator_[i]] = u[i];
}

void MujocoPlant::step(int substeps) {
  for (int k = 0; k < substeps; ++k) mj_step(model_.get(), data_.get());
}

Eigen::VectorXd MujocoPlant::q() const {
  Eigen::VectorXd v;
  q(v);
  return v;
}
Eigen::VectorXd MujocoPlant::qd() const {
  Eigen::VectorXd v;
  qd(v);
  return v;
}
Eigen::VectorXd MujocoPlant::qdd() const {
  Eigen::VectorXd v;
  qdd(v);
  return v;
}
void MujocoPlant::q(Eigen::VectorXd& v) const {
  v.resize(dof());
  for (int i = 0; i < dof(); ++i) v[i] = data_->qpos[qpos_adr_[i]];
}
void MujocoPlant::qd(Eigen::VectorXd& v) const {
  v.resize(dof());
  for (int i = 0; i < dof(); ++i) v[i] = data_->qvel[dof_adr_[i]];
}
void MujocoPlant::qdd(Eigen::VectorXd& v) const {
  v.resize(dof());
  for (int i = 0; i < dof(); ++i) v[i] = data_->qacc[dof_adr_[i]];
}

int substeps_per_period(const MujocoPlant& plant, double rate_hz, const std::string& who) {
  const double T = 1.0 / rate_hz;
  const int substeps = static_cast<int>(std::lround(T / plant.timestep()));
  if (substeps < 1 || std::abs(substeps * plant.timestep() - T) > 1e-9)
    throw Error(who + ": the control period " + std::to_string(T) + " s is not a multiple of the MJCF timestep " +
                std::to_string(plant.timestep()) + " s");
  return substeps;
}

std::string divergence(const MujocoPlant& plant, const Eigen::MatrixXd& model_from_joint, double balance_limit) {
  const Eigen::VectorXd theta = plant.q();
  if (!theta.allFinite() || !plant.qd().allFinite()) return "non-finite state";
  const Eigen::VectorXd q = model_from_joint.size() ? Eigen::VectorXd(model_from_joint * theta) : theta;
  char buf[96];
  for (int i = plant.num_inputs(); i < q.size(); ++i)
    if (std::abs(q[i]) > balance_limit) {
      std::snprintf(buf, sizeof buf, "lost balance: |q_%d| > %g rad", i + 1, balance_limit);
      return buf;
    }
  for (int i = 0; i < theta.size(); ++i) {
    double lo, hi;
    if (plant.joint_range(i, lo, hi) && (theta[i] < lo + 1e-3 || theta[i] > hi - 1e-3)) {
      std::snprintf(buf, sizeof buf, "left the joint range: joint %d at %.4f rad, range [%g, %g]", i + 1, theta[i], lo, hi);
      return buf;
    }
  }
  return "";
}

}  // namespace peic::sim
