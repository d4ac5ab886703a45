// Variance-scheduled gains, eqs. (19) and (21): k(Sigma) = k0 + k1 Sigma,
// clamped to [min, max] (the eigenvalue bounds k_i1..k_i4 below eq. (22)).
// The gain matrices are diagonal; entry i is scheduled on the GP variance of
// coordinate i (Sigma_a,i for k_p1/k_d1, Sigma_u,i for k_p2/k_d2).
#pragma once

#include <algorithm>
#include <vector>

#include "peic/core/types.hpp"

namespace peic::control {

struct ScheduledGain {
  double k0 = 0.0;   ///< gain at zero variance
  double k1 = 0.0;   ///< slope in the variance
  double min = 0.0;  ///< lower bound (> 0 for a stabilizing gain)
  double max = 1e12; ///< upper bound

  double operator()(double variance) const noexcept { return std::clamp(k0 + k1 * variance, min, max); }
};

/// The four diagonal gain schedules of one controller.
struct GainSchedule {
  std::vector<ScheduledGain> kp1, kd1;  ///< external loop, n entries, eq. (19)
  std::vector<ScheduledGain> kp2, kd2;  ///< internal loop, m entries, eq. (21)

  /// Evaluate the diagonal of a gain vector on the variances (size of `g`).
  static void eval(const std::vector<ScheduledGain>& g, const VecNd& variance, VecNd& out) noexcept {
    const int k = static_cast<int>(g.size());
    out.resize(k);
    for (int i = 0; i < k; ++i) out[i] = g[i](i < variance.size() ? variance[i] : 0.0);
  }
};

}  // namespace peic::control
