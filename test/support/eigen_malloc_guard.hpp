// Eigen's malloc guard (EIGEN_RUNTIME_NO_MALLOC, Eigen::internal::set_is_malloc_allowed)
// reports through eigen_assert, which Release compiles out. Included before any Eigen
// header, this routes the assertion to a flag, so the check is on in every build type.
#pragma once

inline bool g_eigen_assert_failed = false;
#define eigen_assert(x)                     \
  do {                                      \
    if (!(x)) g_eigen_assert_failed = true; \
  } while (false)
#define EIGEN_RUNTIME_NO_MALLOC
#include <Eigen/Core>
