// Forward dynamics of eq. (1): solves D(q) qdd = B u - H(q, qd), B = [I_n 0]^T,
// with an LDLT factorization on bounded-size storage (no heap allocation).
#pragma once

#include <Eigen/Cholesky>

#include "peic/dynamics/model.hpp"

namespace peic {

/// qdd for the actuated inputs u (size num_actuated()); qdd is resized to dof().
/// Returns false if D is not positive definite (qdd is then unspecified).
inline bool forward_dynamics(const DynamicsModel& model, const VecNd& q, const VecNd& qd, const VecNd& u,
                             VecNd& qdd) {
  const int n = model.dof();
  MatNd D(n, n);
  VecNd H(n);
  model.mass(q, D);
  model.bias(q, qd, H);
  VecNd rhs = -H;
  rhs.head(model.num_actuated()) += u;
  const Eigen::LDLT<MatNd> ldlt(D);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
  qdd = ldlt.solve(rhs);
  return true;
}

/// Convenience form returning qdd.
inline VecNd forward_dynamics(const DynamicsModel& model, const VecNd& q, const VecNd& qd, const VecNd& u) {
  VecNd qdd(model.dof());
  forward_dynamics(model, q, qd, u, qdd);
  return qdd;
}

}  // namespace peic
