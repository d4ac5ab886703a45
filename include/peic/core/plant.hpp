// A plant a loop closes in-process (experiment::run_closed_loop, the learning
// pipeline's excitation): the device seam of rt/device.hpp -- read the sensors,
// write the input a substep at a time -- plus what only a simulation has: a reset,
// the true state for evaluation, its own failure check. MuJoCo sits behind
// sim::MujocoRobot; a plant of one's own (another simulator, a model) implements
// this and runs every in-process loop of peic unchanged.
#pragma once

#include <Eigen/Core>

#include <string>

#include "peic/rt/device.hpp"

namespace peic {

class Plant : public rt::Device {
 public:
  /// Device writes (physics steps) per control period at rate_hz; throws peic::Error naming
  /// `who` unless the period is a whole multiple of the plant's own step.
  virtual int substeps_per_period(double rate_hz, const std::string& who) const = 0;
  /// At rest at q0 (joint coordinates), time 0, zero input, the sensors restarted.
  virtual void reset(const Eigen::VectorXd& q0) = 0;
  /// The true state after the last write, joint coordinates: for evaluation only, never
  /// for a controller (which sees read()).
  virtual void true_state(Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const = 0;
  /// Why the true state ends a run, or "": non-finite, |q_u| beyond balance_limit in model
  /// coordinates q = J^-1 theta (model_from_joint = J^-1; empty: J = I), or a limit of the
  /// plant's own (a joint range).
  virtual std::string failure(const Eigen::MatrixXd& model_from_joint, double balance_limit) const = 0;
};

}  // namespace peic
