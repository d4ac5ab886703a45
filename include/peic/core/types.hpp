// Common types: bounded-size Eigen vectors and matrices that live on the
// stack (no heap), so a control step with runtime dimensions never allocates.
#pragma once

#include <Eigen/Core>

namespace peic {

/// Largest number of generalized coordinates a peic model may have.
inline constexpr int kMaxDof = 6;

/// Vector of at most kMaxDof entries, runtime size, no heap allocation.
template <class T>
using VecN = Eigen::Matrix<T, Eigen::Dynamic, 1, 0, kMaxDof, 1>;
/// Matrix of at most kMaxDof x kMaxDof entries, runtime size, no heap allocation.
template <class T>
using MatN = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, kMaxDof>;

using VecNd = VecN<double>;
using MatNd = MatN<double>;

}  // namespace peic
