// Fixed-rate timing on CLOCK_MONOTONIC against absolute deadlines
// (clock_nanosleep with TIMER_ABSTIME): a late cycle does not shift the
// schedule; missed periods are skipped and counted.
#pragma once

#include <time.h>

#include <cstdint>

namespace peic::rt {

inline std::int64_t monotonic_ns() noexcept {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

inline timespec to_timespec(std::int64_t ns) noexcept {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(ns % 1000000000LL);
  return ts;
}

/// Sleeps until CLOCK_MONOTONIC reaches ns (absolute; a signal does not cut it short).
inline void sleep_until_ns(std::int64_t ns) noexcept {
  const timespec ts = to_timespec(ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
    // EINTR: a signal; sleep again to the same absolute time
  }
}

class PeriodicClock {
 public:
  explicit PeriodicClock(std::int64_t period_ns) noexcept : period_ns_(period_ns) {}

  /// Starts the schedule: the first wake-up is one period from now.
  void start() noexcept { next_wake_ns_ = monotonic_ns() + period_ns_; }
  void start_at(std::int64_t first_wake_ns) noexcept { next_wake_ns_ = first_wake_ns; }

  /// Sleeps until the next planned wake-up. Returns the wake-up latency
  /// (actual - planned) in ns. If the caller overran whole periods, those
  /// wake-ups are skipped (counted in skipped_periods()) and the schedule stays
  /// on the original grid.
  std::int64_t wait_next() noexcept {
    sleep_until_ns(next_wake_ns_);
    const std::int64_t now = monotonic_ns();
    planned_ns_ = next_wake_ns_;
    next_wake_ns_ += period_ns_;
    if (now >= next_wake_ns_) {
      const std::int64_t behind = (now - next_wake_ns_) / period_ns_ + 1;
      skipped_ += behind;
      next_wake_ns_ += behind * period_ns_;
    }
    return now - planned_ns_;
  }

  /// Planned time of the wake-up just returned by wait_next().
  std::int64_t planned_wake_ns() const noexcept { return planned_ns_; }
  /// Deadline of the current cycle: the next planned wake-up.
  std::int64_t deadline_ns() const noexcept { return planned_ns_ + period_ns_; }
  std::int64_t period_ns() const noexcept { return period_ns_; }
  std::int64_t skipped_periods() const noexcept { return skipped_; }

 private:
  std::int64_t period_ns_;
  std::int64_t next_wake_ns_ = 0;
  std::int64_t planned_ns_ = 0;
  std::int64_t skipped_ = 0;
};

}  // namespace peic::rt
