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

#include "peic/dynamics/model.hpp"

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

/// The paper's nominal model by name: "furuta_n1", "furuta_n2", "leg_nominal";
/// throws peic::Error naming the known ones for any other name.
std::unique_ptr<DynamicsModel> make_nominal_model(const std::string& name);

}  // namespace peic
