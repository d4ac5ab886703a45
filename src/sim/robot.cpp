#include "peic/sim/robot.hpp"

#include "peic/core/error.hpp"

namespace peic::sim {

MujocoRobot::MujocoRobot(MujocoPlant& plant, SensorModel& sensors) : plant_(plant), sensors_(sensors) {
  if (sensors.size() != plant.dof()) throw Error("MujocoRobot: the sensor model's size does not match the plant");
  if (plant.dof() > kMaxDof) throw Error("MujocoRobot: more joints than peic's kMaxDof");
  q_.setZero(plant.dof());
  qd_.setZero(plant.dof());
  qm_.setZero(plant.dof());
  qdm_.setZero(plant.dof());
}

bool MujocoRobot::read(rt::DeviceReading& r, std::int64_t) noexcept {
  plant_.q(q_);
  sensors_.sample(q_, qm_, qdm_);  // encoders on the joints
  r.q = qm_;
  r.qd = qdm_;
  r.status = 0;
  return true;
}

void MujocoRobot::write(const VecNd& u) noexcept {
  plant_.set_input(u);
  plant_.step(1);
}

const char* MujocoRobot::fault() noexcept {
  plant_.q(q_);
  plant_.qd(qd_);
  return q_.allFinite() && qd_.allFinite() ? nullptr : "the simulation became non-finite";
}

int MujocoRobot::substeps_per_period(double rate_hz, const std::string& who) const {
  return sim::substeps_per_period(plant_, rate_hz, who);
}

void MujocoRobot::reset(const Eigen::VectorXd& q0) {
  plant_.reset(q0);
  sensors_.reset(plant_.q());
}

void MujocoRobot::true_state(Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const {
  plant_.q(q);
  plant_.qd(qd);
  plant_.qdd(qdd);
}

std::string MujocoRobot::failure(const Eigen::MatrixXd& model_from_joint, double balance_limit) const {
  return divergence(plant_, model_from_joint, balance_limit);
}

}  // namespace peic::sim
