// The time a control loop reads and waits on (rt/control_loop.hpp). The real
// loop runs on MonotonicClock; tests drive a fake clock and so need no sleeps.
#pragma once

#include <cstdint>

#include "peic/rt/periodic_clock.hpp"

namespace peic::rt {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Now [ns], on a clock that never goes back.
  virtual std::int64_t now_ns() noexcept = 0;
  /// Returns at or after the absolute time t_ns.
  virtual void sleep_until(std::int64_t t_ns) noexcept = 0;
};

/// CLOCK_MONOTONIC with absolute-time sleeps (clock_nanosleep, TIMER_ABSTIME).
class MonotonicClock final : public Clock {
 public:
  std::int64_t now_ns() noexcept override { return monotonic_ns(); }
  void sleep_until(std::int64_t t_ns) noexcept override { sleep_until_ns(t_ns); }
};

}  // namespace peic::rt
