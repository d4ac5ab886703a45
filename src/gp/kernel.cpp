// Kernel matrices on pre-scaled inputs (Section III-A).
#include "peic/gp/kernel.hpp"

namespace peic::gp {

Eigen::MatrixXd scale_inputs(const Eigen::MatrixXd& X, const Eigen::VectorXd& offset, const Eigen::VectorXd& sqrtw) {
  return (X.rowwise() - offset.transpose()).array().rowwise() * sqrtw.transpose().array();
}

Eigen::MatrixXd squared_distances(const Eigen::MatrixXd& U, const Eigen::MatrixXd& V) {
  const Eigen::Index na = U.rows(), nb = V.rows(), nx = U.cols();
  Eigen::MatrixXd D(na, nb);
  for (Eigen::Index b = 0; b < nb; ++b) {
    auto d = D.col(b).array();
    if (nx == 0) { d.setZero(); continue; }
    d = (U.col(0).array() - V(b, 0)).square();
    for (Eigen::Index i = 1; i < nx; ++i) d += (U.col(i).array() - V(b, i)).square();
  }
  return D;
}

Eigen::MatrixXd se_cross(const Eigen::MatrixXd& U, const Eigen::MatrixXd& V, double sf2) {
  Eigen::MatrixXd K = squared_distances(U, V);
  K.array() = sf2 * (-0.5 * K.array()).exp();
  return K;
}

}  // namespace peic::gp
