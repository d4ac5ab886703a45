// The paper's nominal models S^n (Sec. III, eq. (15)) for the two robots of
// Sec. V, exactly as printed. The GP models learn the difference to the plant.
//   Furuta (voltage units):  S^n1: D = 1/100 [[5, -2 c2], [-2 c2, 2]],  H = [0, -s2]
//                            S^n2: D = 1/100 [[2, 1], [1, 2]],          H = 0
//   Leg:  D = [[0.15, 0.025 c2, 0.025 c3], [0.025 c2, 0.15, 0.05 c23], [0.025 c3, 0.05 c23, 0.1]],
//         H = [0, 0.2 c2, 0.1 s3],  c_i = cos(theta_i), c23 = cos(theta2 - theta3).
// Coordinates are 0-based here: q(0) = theta1, q(1) = theta2, q(2) = theta3,
// with the leg's theta3 the ABSOLUTE top-link angle from the vertical (model
// coordinates, experiment::RobotDescription; the top joint is theta3 - theta2).
#pragma once

#include <cmath>
#include <memory>
#include <string>

#include "peic/core/robot.hpp"
#include "peic/dynamics/model.hpp"
#include "peic/dynamics/physical_model.hpp"

namespace peic {

/// Furuta pendulum, time-varying nominal model S^n1.
class NominalFurutaN1 : public DynamicsModelImpl<NominalFurutaN1> {
 public:
  int dof() const override { return 2; }
  int num_actuated() const override { return 1; }
  std::string name() const override { return "furuta-n1"; }

  template <class T>
  void massT(const VecN<T>& q, MatN<T>& D) const {
    using std::cos;
    const T c2 = cos(q(1));
    D.resize(2, 2);
    D(0, 0) = T(0.05);
    D(0, 1) = T(-0.02) * c2;
    D(1, 0) = D(0, 1);
    D(1, 1) = T(0.02);
  }
  template <class T>
  void biasT(const VecN<T>& q, const VecN<T>& /*qd*/, VecN<T>& H) const {
    using std::sin;
    H.resize(2);
    H(0) = T(0.0);
    H(1) = -sin(q(1));
  }
};

/// Furuta pendulum, constant nominal model S^n2.
class NominalFurutaN2 : public DynamicsModelImpl<NominalFurutaN2> {
 public:
  int dof() const override { return 2; }
  int num_actuated() const override { return 1; }
  std::string name() const override { return "furuta-n2"; }

  template <class T>
  void massT(const VecN<T>& /*q*/, MatN<T>& D) const {
    D.resize(2, 2);
    D(0, 0) = T(0.02);
    D(0, 1) = T(0.01);
    D(1, 0) = T(0.01);
    D(1, 1) = T(0.02);
  }
  template <class T>
  void biasT(const VecN<T>& /*q*/, const VecN<T>& /*qd*/, VecN<T>& H) const {
    H.resize(2);
    H(0) = T(0.0);
    H(1) = T(0.0);
  }
};

/// Three-link robotic leg nominal model (n = 2, m = 1).
class NominalLeg : public DynamicsModelImpl<NominalLeg> {
 public:
  int dof() const override { return 3; }
  int num_actuated() const override { return 2; }
  std::string name() const override { return "leg-nominal"; }

  template <class T>
  void massT(const VecN<T>& q, MatN<T>& D) const {
    using std::cos;
    const T c2 = cos(q(1));
    const T c3 = cos(q(2));
    const T c23 = cos(q(1) - q(2));
    D.resize(3, 3);
    D(0, 0) = T(0.15);
    D(1, 1) = T(0.15);
    D(2, 2) = T(0.1);
    D(0, 1) = D(1, 0) = T(0.025) * c2;
    D(0, 2) = D(2, 0) = T(0.025) * c3;
    D(1, 2) = D(2, 1) = T(0.05) * c23;
  }
  template <class T>
  void biasT(const VecN<T>& q, const VecN<T>& /*qd*/, VecN<T>& H) const {
    using std::cos;
    using std::sin;
    H.resize(3);
    H(0) = T(0.0);
    H(1) = T(0.2) * cos(q(1));
    H(2) = T(0.1) * sin(q(2));
  }
};

/// A nominal model with a constant inertia matrix, D(q) = D0, and either no
/// nonlinear term (H = 0) or the gravity of a rough rigid-body model,
/// H(q, qd) = G(q) (that model's H at qd = 0). The roughest nominal model a
/// user can write down from a few measured numbers.
class ConstantInertiaModel : public DynamicsModelImpl<ConstantInertiaModel> {
 public:
  /// D0: dof x dof, symmetric positive definite, in the model's units (input units
  /// for a voltage drive, like the paper's nominal models). gravity: dof and
  /// num_actuated equal, or null for H = 0. Throws peic::Error on a bad D0.
  ConstantInertiaModel(const Eigen::MatrixXd& D0, int num_actuated, std::unique_ptr<PhysicalModel> gravity,
                       std::string name);

  int dof() const override { return static_cast<int>(D0_.rows()); }
  int num_actuated() const override { return num_actuated_; }
  std::string name() const override { return name_; }

  template <class T>
  void massT(const VecN<T>& /*q*/, MatN<T>& D) const {
    const int n = dof();
    D.resize(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) D(i, j) = T(D0_(i, j));
  }
  template <class T>
  void biasT(const VecN<T>& q, const VecN<T>& /*qd*/, VecN<T>& H) const {
    const int n = dof();
    if (!gravity_) {
      H.setConstant(n, T(0.0));
      return;
    }
    VecN<T> rest(n);
    rest.setConstant(n, T(0.0));
    gravity_->biasT<T>(q, rest, H);
  }

 private:
  MatNd D0_;
  int num_actuated_;
  std::unique_ptr<PhysicalModel> gravity_;
  std::string name_;
};

/// The paper's nominal model by name: "furuta_n1", "furuta_n2", "leg_nominal";
/// throws peic::Error naming the known ones for any other name.
std::unique_ptr<DynamicsModel> make_nominal_model(const std::string& name);

/// A nominal model for a robot: one of its robot file's `nominal_models` (a rough
/// URDF's rigid-body model with the robot's drives and coordinate map, or a
/// constant D with H = 0 or a rough URDF's gravity), else a built-in one by name.
/// Throws peic::Error / peic::FileError naming the models it knows.
std::unique_ptr<DynamicsModel> make_nominal_model(const std::string& name, const RobotDescription& robot);

}  // namespace peic
