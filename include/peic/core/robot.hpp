// What a robot is, as both processes of a run see it: its joints (model order,
// actuated first), the drive of each input, and the map between model
// coordinates q (controllers, models, GPs, logs) and joint coordinates theta
// (URDF/MJCF joints, encoders, LCM states): theta = J q, J constant
// (peic/dynamics/coordinate_map.hpp). Inputs act on the actuated joints in both
// (J^T B = B). No MuJoCo, no Ceres, no control/ here: target peic::core.
#pragma once

#include <Eigen/Core>

#include <map>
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

/// A nominal model given as data (a robot file's `nominal_models`): either the
/// rigid-body model of a rough URDF (with the robot's drives), or a constant
/// inertia matrix D (model coordinates) with H = 0 or H = the gravity of a
/// rough URDF. Paths are absolute.
struct NominalModelSpec {
  std::string urdf;          ///< a rough URDF: its rigid-body model is the nominal model
  Eigen::MatrixXd inertia;   ///< else: constant D, N x N, symmetric positive definite
  std::string gravity_urdf;  ///< with `inertia`: H(q) = G(q) of this URDF (empty: H = 0)
};

/// Joint names (model order, actuated first), drives and model coordinates of a robot.
/// A robot file (load_robot_file) gives the rest too; a built-in robot leaves
/// those fields empty and the experiment file gives them.
struct RobotDescription {
  std::string robot;
  std::vector<std::string> joints;
  int num_actuated = 0;
  std::vector<DriveParameters> drives;  ///< for the physical model (empty: torque input)
  Eigen::MatrixXd joint_from_model;     ///< J, N x N (furuta: I; leg: theta3 absolute, top joint = q3 - q2)
  Eigen::MatrixXd model_from_joint;     ///< J^-1

  std::string source;                 ///< the robot file (empty: built in)
  std::string urdf, mjcf;             ///< physical model and plant, absolute paths (empty: built in)
  std::vector<double> input_limits;   ///< n entries (empty: built in)
  /// Encoder quantization step per joint (joint order as `joints`): 2 pi / counts per
  /// revolution, or 1 / counts per metre for a prismatic joint; 0 = none (empty: built in).
  std::vector<double> encoder_resolution;
  std::vector<bool> prismatic;        ///< per joint: the robot file's encoder is linear (counts per metre)
  double velocity_cutoff_hz = 0.0;    ///< derivative filter of the velocity estimates (0: built in)
  double balance_loss_limit = 0.0;    ///< |q_u| beyond this ends a run as "fell" (0: built in)
  std::map<std::string, NominalModelSpec> nominal_models;  ///< by name (controller.nominal)

  int dof() const { return static_cast<int>(joints.size()); }
  /// The unit of model coordinate i: "m" for a robot file's prismatic joint (the actuated
  /// rows of J are [I 0], so an actuated coordinate is its joint), else "rad".
  const char* unit(int i) const {
    return i >= 0 && i < static_cast<int>(prismatic.size()) && prismatic[static_cast<std::size_t>(i)] ? "m" : "rad";
  }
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

/// Reads a robot file (schema: docs/new-robot.md): joints in model order (actuated
/// first), drives, input limits, coordinate map, encoders, velocity filter, balance
/// limit, URDF and MJCF, nominal models; relative paths from the file's directory.
/// Strict: throws peic::FileError("<path>: <key path>: <what>").
RobotDescription load_robot_file(const std::string& path);

/// True if an experiment file's `robot:` value names a robot file rather than a
/// built-in robot (it ends in .yaml or .yml).
bool is_robot_file(const std::string& robot);

}  // namespace peic
