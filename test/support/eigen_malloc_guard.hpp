// Eigen's heap-allocation guard, on in Release builds too: include this first (before any
// Eigen header). Eigen reports an allocation through eigen_assert, which NDEBUG compiles
// out; here it sets g_eigen_assert_failed instead, so a test can check it:
//   g_eigen_assert_failed = false;
//   Eigen::internal::set_is_malloc_allowed(false);
//   ... the queries ...
//   Eigen::internal::set_is_malloc_allowed(true);
//   EXPECT_FALSE(g_eigen_assert_failed);
#pragma once

#define EIGEN_RUNTIME_NO_MALLOC
inline bool g_eigen_assert_failed = false;
#define eigen_assert(x)                     \
  do {                                      \
    if (!(x)) g_eigen_assert_failed = true; \
  } while (false)

#include <Eigen/Core>
