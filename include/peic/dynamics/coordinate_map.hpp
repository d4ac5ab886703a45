// Model coordinates q versus joint coordinates theta (the URDF/MJCF joints,
// what the encoders measure): a constant, invertible linear map
//   theta = J q.
// A model in joint coordinates D_th qdd_th + H_th = Q_th becomes, with
// Q_q = J^T Q_th,
//   D_q(q) = J^T D_th(J q) J,   H_q(q, qd) = J^T H_th(J q, J qd).
// The standard form of eq. (1)-(2), B = [I_n 0]^T, survives iff
// J^T [u; 0] = [u; 0] for every u, i.e. the first n rows of J are [I_n 0]:
// the actuated coordinates ARE the actuated joints, only q_u is re-defined.
// Leg: q_u = theta3 = absolute top-link angle = hip + top joint, so
//   J = [[1,0,0],[0,1,0],[0,-1,1]] (top joint = theta3 - theta2).
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>

#include <cmath>
#include <sstream>
#include <string>

#include "peic/core/error.hpp"

namespace peic {

/// True if J is empty (no map) or exactly the identity.
inline bool is_identity_map(const Eigen::MatrixXd& J) {
  return J.size() == 0 || (J.rows() == J.cols() && J == Eigen::MatrixXd::Identity(J.rows(), J.cols()));
}

/// Throws peic::Error (message starts with `what`) unless J is a dof x dof,
/// finite, invertible map whose first num_actuated rows are [I_n 0], so that
/// J^T B = B with B = [I_n 0]^T (eq. (2): inputs act on q_a only). An empty J
/// (identity) is accepted.
inline void check_joint_from_model(const Eigen::MatrixXd& J, int dof, int num_actuated, const std::string& what) {
  if (J.size() == 0) return;
  auto fail = [&](const std::string& why) {
    std::ostringstream o;
    o << what << ": joint_from_model J " << why << "; J =\n" << J;
    throw Error(o.str());
  };
  if (J.rows() != dof || J.cols() != dof)
    fail("must be " + std::to_string(dof) + " x " + std::to_string(dof) + ", got " + std::to_string(J.rows()) + " x " +
         std::to_string(J.cols()));
  if (!J.allFinite()) fail("has non-finite entries");
  const int n = num_actuated, m = dof - n;
  Eigen::MatrixXd top = Eigen::MatrixXd::Zero(n, dof);
  top.leftCols(n).setIdentity();
  if ((J.topRows(n) - top).cwiseAbs().maxCoeff() > 1e-12)
    fail("breaks the input structure: J^T [u; 0] = [u; 0] needs the first n = " + std::to_string(n) +
         " rows to be [I_n 0] (the inputs are torques on the actuated joints, which must stay model coordinates)");
  const Eigen::MatrixXd Juu = J.bottomRightCorner(m, m);
  Eigen::FullPivLU<Eigen::MatrixXd> lu(Juu);
  if (lu.rank() < m || std::abs(lu.determinant()) < 1e-9) fail("is not invertible (its unactuated block is singular)");
}

/// J^-1 of a checked map (empty in, empty out).
inline Eigen::MatrixXd inverse_map(const Eigen::MatrixXd& J) {
  if (J.size() == 0) return J;
  return J.fullPivLu().inverse();
}

}  // namespace peic
