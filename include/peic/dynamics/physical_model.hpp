// The "physical model" of the paper's model-based EIC controller (Sec. V):
// the URDF rigid body + per-joint viscous damping from the URDF <dynamics
// damping> + a drive model per actuated joint, in the form of eq. (1)-(2)
//   D(q) qdd + H(q, qd) = B u,  B = [I_n 0]^T,  actuated coordinates first.
//
// Drive of actuated joint i (torque tau_i applied to the joint):
//   tau_i = gain (u_i - back_emf qd_i) - damping qd_i,  plus armature on D_ii.
// With gain != 1 the whole equation is divided by gain (all drives must share
// it, so D stays symmetric): for the Furuta with the catalog DC motor, u is the
// motor voltage and D, H are in "voltage units" like the paper's nominal models.
//
// Optional model coordinates q != joint coordinates theta (coordinate_map.hpp):
// theta = J q, D_q = J^T D_th(Jq) J, H_q = J^T H_th(Jq, J qd). Drives, armature
// and damping act on the joints, so they are part of D_th, H_th and map with
// the same J. Without J (or J = I) the model is in joint coordinates.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "peic/core/robot.hpp"
#include "peic/dynamics/coordinate_map.hpp"
#include "peic/dynamics/model.hpp"
#include "peic/dynamics/rigid_body.hpp"

namespace peic {

// DriveParameters and the Furuta catalog drive: peic/core/robot.hpp.

class PhysicalModel : public DynamicsModelImpl<PhysicalModel> {
 public:
  /// Coordinates: actuated joints (in the given order) then unactuated ones;
  /// together they must be exactly the chain's joints. drives: one per actuated
  /// joint, or empty for pure torque. joint_from_model: J of theta = J q, theta
  /// the joints in the order actuated, unactuated (empty: q = theta). Throws
  /// peic::FileError (file = chain.source()), also for a J that
  /// check_joint_from_model refuses.
  PhysicalModel(RigidBodyChain chain, const std::vector<std::string>& actuated,
                const std::vector<std::string>& unactuated, const std::vector<DriveParameters>& drives,
                std::string name, const Eigen::MatrixXd& joint_from_model = Eigen::MatrixXd());

  int dof() const override { return chain_.dof(); }
  int num_actuated() const override { return num_actuated_; }
  std::string name() const override { return name_; }

  const RigidBodyChain& chain() const { return chain_; }
  /// Joint names in model order (actuated first).
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  /// Chain index of model coordinate i.
  int chain_index(int i) const { return chain_index_[static_cast<size_t>(i)]; }
  const std::vector<DriveParameters>& drives() const { return drives_; }
  /// The common drive gain the equation is divided by (1 for torque input).
  double input_scale() const { return input_scale_; }
  /// True if the model coordinates differ from the joints (J != I).
  bool has_coordinate_map() const { return mapped_; }
  /// J of theta = J q (identity without a map).
  const MatNd& joint_from_model() const { return J_; }

  template <class T>
  void massT(const VecN<T>& q, MatN<T>& D) const {
    if (!mapped_) {
      joint_massT(q, D);
      return;
    }
    const int n = dof();
    VecN<T> th(n);
    map_vector(q, th);
    MatN<T> Dth;
    joint_massT(th, Dth);
    D.resize(n, n);
    for (int i = 0; i < n; ++i) {  // D_q = J^T D_th J
      for (int j = i; j < n; ++j) {
        T s(0.0);
        for (int k = 0; k < n; ++k) {
          if (J_(k, i) == 0.0) continue;
          T r(0.0);
          for (int l = 0; l < n; ++l)
            if (J_(l, j) != 0.0) r += Dth(k, l) * J_(l, j);
          s += J_(k, i) * r;
        }
        D(i, j) = s;
        D(j, i) = s;
      }
    }
  }

  template <class T>
  void biasT(const VecN<T>& q, const VecN<T>& qd, VecN<T>& H) const {
    if (!mapped_) {
      joint_biasT(q, qd, H);
      return;
    }
    const int n = dof();
    VecN<T> th(n), thd(n);
    map_vector(q, th);
    map_vector(qd, thd);
    VecN<T> Hth;
    joint_biasT(th, thd, Hth);
    H.resize(n);
    for (int i = 0; i < n; ++i) {  // H_q = J^T H_th
      T s(0.0);
      for (int k = 0; k < n; ++k)
        if (J_(k, i) != 0.0) s += J_(k, i) * Hth(k);
      H(i) = s;
    }
  }

 private:
  template <class T>
  void map_vector(const VecN<T>& q, VecN<T>& th) const {
    const int n = dof();
    for (int k = 0; k < n; ++k) {
      T s(0.0);
      for (int l = 0; l < n; ++l)
        if (J_(k, l) != 0.0) s += J_(k, l) * q(l);
      th(k) = s;
    }
  }

  // D_th, H_th in joint coordinates (model order of the joints).
  template <class T>
  void joint_massT(const VecN<T>& q, MatN<T>& D) const {
    const int n = dof();
    VecN<T> qc(n);
    for (int i = 0; i < n; ++i) qc(chain_index_[i]) = q(i);
    MatN<T> Dc;
    chain_.massT(qc, Dc);
    D.resize(n, n);
    const T inv_scale(1.0 / input_scale_);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) D(i, j) = Dc(chain_index_[i], chain_index_[j]);
      D(i, i) += T(armature_[i]);
    }
    D *= inv_scale;
  }

  template <class T>
  void joint_biasT(const VecN<T>& q, const VecN<T>& qd, VecN<T>& H) const {
    const int n = dof();
    VecN<T> qc(n), qdc(n);
    for (int i = 0; i < n; ++i) {
      qc(chain_index_[i]) = q(i);
      qdc(chain_index_[i]) = qd(i);
    }
    VecN<T> Hc;
    chain_.biasT(qc, qdc, Hc);
    H.resize(n);
    const T inv_scale(1.0 / input_scale_);
    for (int i = 0; i < n; ++i) H(i) = (Hc(chain_index_[i]) + T(viscous_[i]) * qd(i)) * inv_scale;
  }

  RigidBodyChain chain_;
  int num_actuated_ = 0;
  std::string name_;
  std::vector<std::string> joint_names_;
  std::vector<DriveParameters> drives_;
  double input_scale_ = 1.0;
  std::array<int, kMaxDof> chain_index_{};
  std::array<double, kMaxDof> armature_{};  // torque units
  std::array<double, kMaxDof> viscous_{};   // joint + drive damping + gain * back_emf, torque units
  bool mapped_ = false;
  MatNd J_;
};

/// Loads urdf_path and builds the physical model; name defaults to
/// "<robot>-physical"; joint_from_model as for the constructor. Throws peic::FileError naming the file and the problem.
std::unique_ptr<PhysicalModel> make_physical_model(const std::string& urdf_path,
                                                   const std::vector<std::string>& actuated_joint_names,
                                                   const std::vector<std::string>& unactuated_joint_names,
                                                   const std::vector<DriveParameters>& drives = {},
                                                   const std::string& name = "",
                                                   const Eigen::MatrixXd& joint_from_model = Eigen::MatrixXd());
/// The same for a robot: its joints (actuated first), drives and coordinate map.
std::unique_ptr<PhysicalModel> make_physical_model(const RobotDescription& robot, const std::string& urdf_path,
                                                   const std::string& name = "");

}  // namespace peic
