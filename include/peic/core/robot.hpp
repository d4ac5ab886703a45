// What a robot is, as both processes of a run see it: its joints (model order,
// actuated first), the drive of each input, and the map between model
// coordinates q (controllers, models, GPs, logs) and joint coordinates theta
// (URDF/MJCF joints, encoders, LCM states): theta = J q, J constant
// (peic/dynamics/coordinate_map.hpp). Inputs act on the actuated joints in both
// (J^T B = B). No MuJoCo, no Ceres, no control/ here: target peic::core.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "peic/core/types.hpp"

namespace peic {

/// Motor/drive parameters of one actuated joint. Defaults: pure torque input.
struct DriveParameters {
  double gain = 1.0;      ///< output torque per unit input [N m / u]
  double back_emf = 0.0;  ///< input units per joint rad/s subtracted from u (back-EMF) [u s/rad]
  double armature = 0.0;  ///< reflected rotor + gear inertia added to D_ii [kg m^2]
  double damping = 0.0;   ///< drive viscous damping on top of the URDF joint damping [N m s/rad]
};

/// Quanser SRV02 (high gear) catalog values, Quanser config_srv02.m (2010)
/// (models/README.md).
namespace furuta_catalog {
inline constexpr double kRm = 2.6;          ///< armature resistance [ohm]
inline constexpr double kKt = 7.68e-3;      ///< motor torque constant [N m/A]
inline constexpr double kKm = 7.68e-3;      ///< back-EMF constant [V s/rad]
inline constexpr double kKg = 70.0;         ///< total gear ratio, high gear (14 x 5)
inline constexpr double kEtaG = 0.90;       ///< gearbox efficiency
inline constexpr double kEtaM = 0.69;       ///< motor efficiency
inline constexpr double kJeq = 2.08e-3;     ///< reflected motor + gear inertia at the output [kg m^2]
inline constexpr double kVoltageLimit = 10.0;           ///< amplifier output range [V]
inline constexpr int kEncoderCountsPerRev = 4096;       ///< 1024 lines, quadrature
/// Stall torque per volt K_v = eta_g Kg eta_m kt / Rm = 0.1284 N m/V.
inline constexpr double kVoltageGain = kEtaG * kKg * kEtaM * kKt / kRm;
/// Back-EMF at the output Kg km = 0.5376 V s/rad.
inline constexpr double kBackEmf = kKg * kKm;
}  // namespace furuta_catalog

/// The SRV02 catalog drive: voltage input, back-EMF, armature Jeq.
inline DriveParameters furuta_catalog_drive() {
  DriveParameters d;
  d.gain = furuta_catalog::kVoltageGain;
  d.back_emf = furuta_catalog::kBackEmf;
  d.armature = furuta_catalog::kJeq;
  return d;
}

/// Joint names (model order, actuated first), drives and model coordinates of a robot.
struct RobotDescription {
  std::string robot;
  std::vector<std::string> joints;
  int num_actuated = 0;
  std::vector<DriveParameters> drives;  ///< for the physical model (empty: torque input)
  Eigen::MatrixXd joint_from_model;     ///< J, N x N (furuta: I; leg: theta3 absolute, top joint = q3 - q2)
  Eigen::MatrixXd model_from_joint;     ///< J^-1

  int dof() const { return static_cast<int>(joints.size()); }
  /// q = J^-1 theta; the same for velocities (J is constant).
  Eigen::VectorXd to_model(const Eigen::VectorXd& joint) const { return model_from_joint * joint; }
  /// theta = J q.
  Eigen::VectorXd to_joint(const Eigen::VectorXd& model) const { return joint_from_model * model; }
  /// Allocation-free q = J^-1 theta for the real-time path (sizes N).
  void to_model(const VecNd& joint, VecNd& model) const noexcept {
    const int N = static_cast<int>(model_from_joint.rows());
    model.resize(N);
    for (int i = 0; i < N; ++i) {
      double s = 0.0;
      for (int j = 0; j < N; ++j) s += model_from_joint(i, j) * joint[j];
      model[i] = s;
    }
  }
};

/// "furuta": arm, pendulum, SRV02 catalog voltage drive, J = I;
/// "leg": yaw, hip, top, torque, q3 = hip + top (absolute top-link angle).
/// Throws peic::Error for any other name.
RobotDescription robot_description(const std::string& robot);
/// The robots robot_description() knows, for error messages: "furuta or leg".
std::string known_robots();

}  // namespace peic
