// The MuJoCo plant: an MJCF model stepped at its own timestep, with the input
// held constant between control updates (zero-order hold). Coordinates are
// in the controller's order (actuated first), given by joint names; inputs
// are the actuators of the actuated joints, in the same order.
// The true state (q, qd, qdd) is for the sensors and for evaluation only; a
// controller must receive only SensorModel outputs.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "peic/sim/mjcf_model.hpp"

namespace peic::sim {

class MujocoPlant {
 public:
  /// joints: model-order joint names (actuated first, n of them have an
  /// actuator). Throws peic::FileError / peic::Error on a bad file or name.
  MujocoPlant(const std::string& mjcf_path, const std::vector<std::string>& joints, int num_actuated);

  int dof() const { return static_cast<int>(qpos_adr_.size()); }
  int num_inputs() const { return static_cast<int>(actuator_.size()); }
  double timestep() const { return model_->opt.timestep; }
  double time() const { return data_->time; }
  /// Actuator control range of input i (MuJoCo clamps ctrl to it).
  double input_limit(int i) const;

  /// True if coordinate i is a slide joint (metres), false for a hinge (radians).
  bool prismatic(int i) const;
  /// The MJCF range of coordinate i; false if the joint is not limited.
  bool joint_range(int i, double& lo, double& hi) const;

  /// Rest at q0 (model order), time 0, zero input.
  void reset(const Eigen::VectorXd& q0);
  /// Hold u (model units) until the next call.
  void set_input(const Eigen::Ref<const Eigen::VectorXd>& u) noexcept;
  /// Advance `substeps` physics steps (mj_step, the MJCF integrator).
  void step(int substeps);

  Eigen::VectorXd q() const;    ///< true angles (evaluation / sensors only)
  Eigen::VectorXd qd() const;   ///< true velocities (evaluation only)
  Eigen::VectorXd qdd() const;  ///< true accelerations of the last step (evaluation only)
  /// The same into out (sized dof(); no allocation once it is).
  void q(Eigen::VectorXd& out) const;
  void qd(Eigen::VectorXd& out) const;
  void qdd(Eigen::VectorXd& out) const;

  const mjModel& mj_model() const { return *model_; }

 private:
  MjModelPtr model_;
  MjDataPtr data_;
  std::vector<int> joint_id_, qpos_adr_, dof_adr_, actuator_;
};

/// One control period of the plant, the stepping core of every loop that runs one
/// (peic_plant, the in-process closed loop, the learning pipeline's excitation):
/// `substeps` physics steps, each with the input input_at(j) returns for substep
/// j = 0 .. substeps - 1 held over it (zero-order hold). The closed loop's latency is the
/// previous input for the first substeps; the real-time plant paces the wall clock and
/// takes the newest command in input_at before each substep.
template <class InputAt>
void step_period(MujocoPlant& plant, int substeps, InputAt&& input_at) {
  for (int j = 0; j < substeps; ++j) {
    plant.set_input(input_at(j));
    plant.step(1);
  }
}

/// Physics substeps per control period; throws peic::Error (naming `who`) unless the period
/// is a whole multiple of the MJCF timestep.
int substeps_per_period(const MujocoPlant& plant, double rate_hz, const std::string& who);

/// Why the plant's true state ends a run, or "" when it does not: a non-finite
/// state; |q_u| > balance_limit for an unactuated model coordinate (q = J^-1 theta,
/// model_from_joint = J^-1; empty: J = I); a joint within 1 mrad of its MJCF range.
/// One check for every loop that steps a plant (peic_plant, the in-process closed
/// loop, the learning pipeline's excitation).
std::string divergence(const MujocoPlant& plant, const Eigen::MatrixXd& model_from_joint, double balance_limit);

}  // namespace peic::sim
