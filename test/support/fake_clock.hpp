// A clock for tests of rt::ControlLoop: time moves only when the loop sleeps
// (to the time it asks for) or when the test says so. No real sleeps.
#pragma once

#include <algorithm>
#include <cstdint>

#include "peic/rt/clock.hpp"

namespace peic::test {

class FakeClock final : public rt::Clock {
 public:
  explicit FakeClock(std::int64_t start_ns = 1'000'000'000) : now_(start_ns) {}
  std::int64_t now_ns() noexcept override { return now_; }
  void sleep_until(std::int64_t t_ns) noexcept override {
    now_ = std::max(now_, t_ns) + oversleep_ns;
    ++sleeps;
  }
  /// Time spent by the caller (a step that takes this long, a host stall).
  void advance(std::int64_t ns) noexcept { now_ += ns; }

  std::int64_t oversleep_ns = 0;  ///< every sleep wakes this late
  long sleeps = 0;

 private:
  std::int64_t now_;
};

}  // namespace peic::test
