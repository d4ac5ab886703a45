// The dynamics interface: a model gives the inertia matrix D(q) and the
// nonlinear term H(q, qd) = C(q, qd) qd + G(q) of the standard form
//   D(q) qdd + H(q, qd) = B u,   B = [I_n 0]^T            eq. (1)-(2)
// with the actuated coordinates q_a first and the unactuated q_u last.
//
// Two ways to use a model:
//  * runtime: through DynamicsModel (virtual, double and the Jet types the
//    BEM solver needs), so a controller can hold any model;
//  * compile time: a concrete model's templated massT<T>() / biasT<T>().
// A concrete model derives from DynamicsModelImpl<Derived> and provides
//   int dof() const; int num_actuated() const;
//   template <class T> void massT(const VecN<T>& q, MatN<T>& D) const;
//   template <class T> void biasT(const VecN<T>& q, const VecN<T>& qd, VecN<T>& H) const;
// Both fill outputs that are already sized dof() (or resize them; VecN/MatN
// never allocate).
#pragma once

#include <ceres/jet.h>

#include <string>

#include "peic/core/types.hpp"

namespace peic {

/// Jet types used to autodifferentiate through a model (BEM solve, eq. (20), one per m = 1, 2, 3).
using Jet1 = ceres::Jet<double, 1>;
using Jet2 = ceres::Jet<double, 2>;
using Jet3 = ceres::Jet<double, 3>;

class DynamicsModel {
 public:
  virtual ~DynamicsModel() = default;
  /// Number of generalized coordinates n + m.
  virtual int dof() const = 0;
  /// Number of actuated coordinates n (they come first in q).
  virtual int num_actuated() const = 0;
  int num_unactuated() const { return dof() - num_actuated(); }
  /// A short name for logs ("furuta-n1", "leg-nominal", "furuta-physical", ...).
  virtual std::string name() const = 0;

  virtual void mass(const VecN<double>& q, MatN<double>& D) const = 0;
  virtual void bias(const VecN<double>& q, const VecN<double>& qd, VecN<double>& H) const = 0;
  virtual void mass(const VecN<Jet1>& q, MatN<Jet1>& D) const = 0;
  virtual void bias(const VecN<Jet1>& q, const VecN<Jet1>& qd, VecN<Jet1>& H) const = 0;
  virtual void mass(const VecN<Jet2>& q, MatN<Jet2>& D) const = 0;
  virtual void bias(const VecN<Jet2>& q, const VecN<Jet2>& qd, VecN<Jet2>& H) const = 0;
  virtual void mass(const VecN<Jet3>& q, MatN<Jet3>& D) const = 0;
  virtual void bias(const VecN<Jet3>& q, const VecN<Jet3>& qd, VecN<Jet3>& H) const = 0;
};

/// CRTP helper: implements every virtual overload with Derived's templates.
template <class Derived>
class DynamicsModelImpl : public DynamicsModel {
 public:
  void mass(const VecN<double>& q, MatN<double>& D) const override { self().template massT<double>(q, D); }
  void bias(const VecN<double>& q, const VecN<double>& qd, VecN<double>& H) const override {
    self().template biasT<double>(q, qd, H);
  }
  void mass(const VecN<Jet1>& q, MatN<Jet1>& D) const override { self().template massT<Jet1>(q, D); }
  void bias(const VecN<Jet1>& q, const VecN<Jet1>& qd, VecN<Jet1>& H) const override {
    self().template biasT<Jet1>(q, qd, H);
  }
  void mass(const VecN<Jet2>& q, MatN<Jet2>& D) const override { self().template massT<Jet2>(q, D); }
  void bias(const VecN<Jet2>& q, const VecN<Jet2>& qd, VecN<Jet2>& H) const override {
    self().template biasT<Jet2>(q, qd, H);
  }
  void mass(const VecN<Jet3>& q, MatN<Jet3>& D) const override { self().template massT<Jet3>(q, D); }
  void bias(const VecN<Jet3>& q, const VecN<Jet3>& qd, VecN<Jet3>& H) const override {
    self().template biasT<Jet3>(q, qd, H);
  }

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

}  // namespace peic
