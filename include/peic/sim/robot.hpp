// The MuJoCo robot behind peic's device and plant interfaces (rt/device.hpp,
// core/plant.hpp): the plant's physics stepped one MJCF timestep per write,
// read through the sensor model (quantized encoders, filtered velocities). What
// peic_plant runs in its rt::PlantLoop and the in-process loops close.
#pragma once

#include "peic/core/plant.hpp"
#include "peic/sim/plant.hpp"
#include "peic/sim/sensors.hpp"

namespace peic::sim {

class MujocoRobot final : public Plant {
 public:
  /// Not owning: plant and sensors outlive it. Throws peic::Error if their sizes differ.
  MujocoRobot(MujocoPlant& plant, SensorModel& sensors);

  int num_joints() const noexcept override { return plant_.dof(); }
  int num_inputs() const noexcept override { return plant_.num_inputs(); }
  /// One sensor sample of the true state (never waits).
  bool read(rt::DeviceReading& reading, std::int64_t until_ns) noexcept override;
  /// u over one physics step.
  void write(const VecNd& u) noexcept override;
  /// "the simulation became non-finite" once it has.
  const char* fault() noexcept override;

  int substeps_per_period(double rate_hz, const std::string& who) const override;
  void reset(const Eigen::VectorXd& q0) override;
  void true_state(Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const override;
  /// sim::divergence (balance, joint range within 1 mrad of the MJCF's, non-finite).
  std::string failure(const Eigen::MatrixXd& model_from_joint, double balance_limit) const override;

  MujocoPlant& plant() noexcept { return plant_; }
  SensorModel& sensors() noexcept { return sensors_; }

 private:
  MujocoPlant& plant_;
  SensorModel& sensors_;
  Eigen::VectorXd q_, qd_, qm_, qdm_;
};

}  // namespace peic::sim
