// Fixed-bin latency histogram: record() is O(1), allocation-free and noexcept;
// percentiles are read off the bins after the run. Bins are 1 µs wide up to
// kLinearUs and then grow geometrically, so a 10 s tail still lands in a bin.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace peic::rt {

class LatencyHistogram {
 public:
  static constexpr int kLinearUs = 2000;     // 1 µs bins on [0, 2 ms)
  static constexpr int kLogBins = 200;       // then 5 % wider bins
  static constexpr double kLogGrowth = 1.05;
  static constexpr int kBins = kLinearUs + kLogBins;

  void record(double us) noexcept {
    if (!(us >= 0.0)) us = 0.0;  // negative or NaN: clamp (a clock step), counted as zero
    ++count_;
    sum_ += us;
    max_ = std::max(max_, us);
    min_ = std::min(min_, us);
    ++bins_[bin_of(us)];
  }

  std::uint64_t count() const noexcept { return count_; }
  double mean() const noexcept { return count_ ? sum_ / static_cast<double>(count_) : 0.0; }
  double max() const noexcept { return count_ ? max_ : 0.0; }
  double min() const noexcept { return count_ ? min_ : 0.0; }

  /// Upper edge of the bin holding the p-quantile (p in [0, 1]); max() for p = 1.
  double percentile(double p) const noexcept {
    if (count_ == 0) return 0.0;
    if (p >= 1.0) return max_;
    const auto rank = static_cast<std::uint64_t>(std::ceil(std::max(p, 0.0) * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (int b = 0; b < kBins; ++b) {
      seen += bins_[b];
      if (seen >= std::max<std::uint64_t>(rank, 1)) return std::min(upper_edge(b), max_);
    }
    return max_;
  }

  void reset() noexcept { *this = LatencyHistogram{}; }

  static int bin_of(double us) noexcept {
    if (us < kLinearUs) return static_cast<int>(us);
    const double k = std::log(us / kLinearUs) / std::log(kLogGrowth);
    return std::min(kBins - 1, kLinearUs + static_cast<int>(k));
  }
  static double upper_edge(int b) noexcept {
    if (b < kLinearUs) return b + 1.0;
    if (b == kBins - 1) return std::numeric_limits<double>::infinity();
    return kLinearUs * std::pow(kLogGrowth, b - kLinearUs + 1);
  }

 private:
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
  double max_ = 0.0;
  double min_ = std::numeric_limits<double>::infinity();
};

}  // namespace peic::rt
