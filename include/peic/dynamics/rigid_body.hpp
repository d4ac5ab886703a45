// Rigid-body dynamics of a serial chain of revolute and prismatic joints, templated on the
// scalar (double or ceres::Jet): the inertia matrix D(q) by the composite
// rigid-body algorithm and H(q, qd) = C(q, qd) qd + G(q) of eq. (1) by the
// recursive Newton-Euler algorithm with qdd = 0.
//
// Conventions follow URDF: body i's frame is its joint frame, placed in the
// parent body's frame by a fixed rotation and translation (<origin rpy xyz>),
// then rotated by q_i about (revolute) or translated by q_i along (prismatic)
// the unit axis (<axis>) given in that frame.
// Everything is computed in world coordinates with spatial vectors taken at
// the world origin (Featherstone, "Rigid Body Dynamics Algorithms", ch. 2, 6).
//
// massT/biasT never allocate: the chain is built at setup and only read.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "peic/core/error.hpp"
#include "peic/core/types.hpp"

namespace peic {

/// How a joint moves its body: a rotation by q about the axis [rad], a translation by q along it [m].
enum class JointType { kRevolute, kPrismatic };

/// One joint and the rigid body it moves (fixed children merged in).
struct RigidBody {
  std::string joint_name;
  JointType type = JointType::kRevolute;
  std::string link_name;
  /// Joint frame in the parent body's frame at q = 0: x_parent = R x_joint + p.
  Eigen::Matrix3d placement_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d placement_translation = Eigen::Vector3d::Zero();
  /// Unit joint axis in the joint (= body) frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double mass = 0.0;
  /// Centre of mass in the body frame.
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  /// Inertia tensor about the centre of mass, body-frame axes.
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();
  /// Joint viscous damping [N m s/rad; prismatic N s/m] and Coulomb friction [N m; prismatic N]
  /// (URDF `<dynamics>`); not part of H here: the physical model adds the damping.
  double damping = 0.0;
  double friction = 0.0;
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
};

/// World pose of each body frame (rotation, origin) for a configuration q.
template <class T>
struct ChainPoses {
  std::array<Eigen::Matrix<T, 3, 3>, kMaxDof> rotation;
  std::array<Eigen::Matrix<T, 3, 1>, kMaxDof> origin;
};

class RigidBodyChain {
 public:
  RigidBodyChain() = default;

  /// Appends a body moved by a new joint at the tip. Throws peic::Error past kMaxDof.
  void add_body(const RigidBody& body) {
    if (dof() >= kMaxDof) {
      throw Error("RigidBodyChain: more than " + std::to_string(kMaxDof) + " joints (joint '" +
                  body.joint_name + "')");
    }
    bodies_.push_back(body);
    bodies_.back().axis.normalize();
  }

  int dof() const { return static_cast<int>(bodies_.size()); }
  const RigidBody& body(int i) const { return bodies_[static_cast<size_t>(i)]; }
  const std::vector<RigidBody>& bodies() const { return bodies_; }

  /// Index of the joint called name, or -1.
  int joint_index(const std::string& name) const {
    for (int i = 0; i < dof(); ++i) {
      if (body(i).joint_name == name) return i;
    }
    return -1;
  }

  /// Gravity acceleration vector in world coordinates (default 9.81 along -z).
  const Eigen::Vector3d& gravity() const { return gravity_; }
  void set_gravity(const Eigen::Vector3d& g) { gravity_ = g; }

  /// Name of the file (or source) the chain was built from, for messages.
  const std::string& source() const { return source_; }
  void set_source(const std::string& source) { source_ = source; }
  /// Name of the robot (URDF `<robot name>`).
  const std::string& robot_name() const { return robot_name_; }
  void set_robot_name(const std::string& name) { robot_name_ = name; }

  /// World poses of the body frames at q.
  template <class T>
  void poses(const VecN<T>& q, ChainPoses<T>& out) const {
    using std::cos;
    using std::sin;
    using Mat3 = Eigen::Matrix<T, 3, 3>;
    using Vec3 = Eigen::Matrix<T, 3, 1>;
    Mat3 R_parent = Mat3::Identity();
    Vec3 p_parent = Vec3::Zero();
    for (int i = 0; i < dof(); ++i) {
      const RigidBody& b = body(i);
      const Vec3 a = b.axis.template cast<T>();
      const Mat3 R_fixed = R_parent * b.placement_rotation.template cast<T>();
      out.origin[i] = p_parent + R_parent * b.placement_translation.template cast<T>();
      if (b.type == JointType::kPrismatic) {
        out.origin[i] += R_fixed * (a * q(i));
        out.rotation[i] = R_fixed;
      } else {
        Mat3 K;  // [a]x
        K << T(0), -a(2), a(1), a(2), T(0), -a(0), -a(1), a(0), T(0);
        const T s = sin(q(i));
        const T c = cos(q(i));
        out.rotation[i] = R_fixed * (Mat3::Identity() + s * K + (T(1) - c) * (K * K));  // Rodrigues
      }
      R_parent = out.rotation[i];
      p_parent = out.origin[i];
    }
  }

  /// D(q) by the composite rigid-body algorithm. D must be dof() x dof() (resized if not).
  template <class T>
  void massT(const VecN<T>& q, MatN<T>& D) const {
    const int n = dof();
    D.resize(n, n);
    ChainPoses<T> X;
    poses(q, X);
    std::array<Motion<T>, kMaxDof> S;
    std::array<Inertia<T>, kMaxDof> Ic;  // composite inertia of bodies i..n-1
    for (int i = 0; i < n; ++i) {
      S[i] = joint_motion(X, i);
      Ic[i] = body_inertia(X, i);
    }
    for (int i = n - 2; i >= 0; --i) Ic[i].add(Ic[i + 1]);
    for (int j = 0; j < n; ++j) {
      const Force<T> f = Ic[j].apply(S[j]);
      for (int i = 0; i <= j; ++i) {
        D(i, j) = S[i].dot(f);
        D(j, i) = D(i, j);
      }
    }
  }

  /// H(q, qd) = C(q, qd) qd + G(q) by RNEA with qdd = 0. H must be dof() (resized if not).
  template <class T>
  void biasT(const VecN<T>& q, const VecN<T>& qd, VecN<T>& H) const {
    using Vec3 = Eigen::Matrix<T, 3, 1>;
    const int n = dof();
    H.resize(n);
    ChainPoses<T> X;
    poses(q, X);
    std::array<Force<T>, kMaxDof> f;
    std::array<Motion<T>, kMaxDof> S;
    Motion<T> v{Vec3::Zero(), Vec3::Zero()};
    // Gravity as a fictitious base acceleration -g.
    Motion<T> a{Vec3::Zero(), Vec3(-gravity_.template cast<T>())};
    for (int i = 0; i < n; ++i) {
      S[i] = joint_motion(X, i);
      const Motion<T> vJ = S[i].scaled(qd(i));
      v = v.plus(vJ);
      a = a.plus(v.cross_motion(vJ));
      const Inertia<T> I = body_inertia(X, i);
      f[i] = I.apply(a).plus(v.cross_force(I.apply(v)));
    }
    for (int i = n - 1; i >= 0; --i) {
      H(i) = S[i].dot(f[i]);
      if (i > 0) f[i - 1] = f[i - 1].plus(f[i]);
    }
  }

 private:
  // Spatial motion [angular; linear at the world origin] and force [moment; force].
  template <class T>
  struct Force {
    Eigen::Matrix<T, 3, 1> n, f;
    Force plus(const Force& o) const { return {n + o.n, f + o.f}; }
  };
  template <class T>
  struct Motion {
    Eigen::Matrix<T, 3, 1> w, v;
    Motion plus(const Motion& o) const { return {w + o.w, v + o.v}; }
    Motion scaled(const T& s) const { return {w * s, v * s}; }
    T dot(const Force<T>& F) const { return w.dot(F.n) + v.dot(F.f); }
    Motion cross_motion(const Motion& m) const { return {w.cross(m.w), w.cross(m.v) + v.cross(m.w)}; }
    Force<T> cross_force(const Force<T>& F) const { return {w.cross(F.n) + v.cross(F.f), w.cross(F.f)}; }
  };
  // Spatial inertia about the world origin: mass M, first moment h = M c, rotational J.
  template <class T>
  struct Inertia {
    T M;
    Eigen::Matrix<T, 3, 1> h;
    Eigen::Matrix<T, 3, 3> J;
    void add(const Inertia& o) {
      M += o.M;
      h += o.h;
      J += o.J;
    }
    Force<T> apply(const Motion<T>& m) const { return {J * m.w + h.cross(m.v), M * m.v + m.w.cross(h)}; }
  };

  template <class T>
  Motion<T> joint_motion(const ChainPoses<T>& X, int i) const {
    const Eigen::Matrix<T, 3, 1> z = X.rotation[i] * body(i).axis.template cast<T>();
    if (body(i).type == JointType::kPrismatic) return {Eigen::Matrix<T, 3, 1>::Zero(), z};
    return {z, X.origin[i].cross(z)};
  }

  template <class T>
  Inertia<T> body_inertia(const ChainPoses<T>& X, int i) const {
    using Mat3 = Eigen::Matrix<T, 3, 3>;
    const RigidBody& b = body(i);
    const T m(b.mass);
    const Eigen::Matrix<T, 3, 1> c = X.origin[i] + X.rotation[i] * b.com.template cast<T>();
    const Mat3 Iw = X.rotation[i] * b.inertia_com.template cast<T>() * X.rotation[i].transpose();
    const Mat3 J = Iw + m * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
    return {m, m * c, J};
  }

  std::vector<RigidBody> bodies_;
  Eigen::Vector3d gravity_{0.0, 0.0, -9.81};
  std::string source_;
  std::string robot_name_;
};

}  // namespace peic
