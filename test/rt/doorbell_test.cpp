// rt::Doorbell: a ring is never lost (a waiter that read the count before the
// ring wakes, or does not sleep at all), and a wait without a ring ends at its
// deadline, never earlier (a wake-up left over from an earlier wait puts it back
// to sleep).
#include "peic/rt/doorbell.hpp"

#include <gtest/gtest.h>

#include <thread>

#include "peic/rt/periodic_clock.hpp"

namespace peic::rt {
namespace {

constexpr std::int64_t kLong = 60'000'000'000;  // 60 s: reached only if a wake-up were lost

TEST(Doorbell, ARingBeforeTheWaitIsNotLost) {
  Doorbell bell;
  const std::uint32_t seen = bell.rings();
  bell.ring();
  EXPECT_TRUE(bell.wait(seen, monotonic_ns() + kLong));
  EXPECT_EQ(bell.rings(), seen + 1);
}

TEST(Doorbell, AWaitWithoutARingEndsAtItsDeadline) {
  Doorbell bell;
  const std::int64_t until = monotonic_ns() + 2'000'000;
  EXPECT_FALSE(bell.wait(bell.rings(), until));
  EXPECT_GE(monotonic_ns(), until);
  EXPECT_FALSE(bell.wait(bell.rings(), monotonic_ns() - 1));  // a past deadline: no wait
}

TEST(Doorbell, EveryRingFromAnotherThreadWakesTheWaiter) {
  Doorbell bell;
  constexpr std::uint32_t kRings = 20'000;
  int timeouts = 0;
  std::thread waiter([&] {
    for (std::uint32_t seen = bell.rings(); seen != kRings; seen = bell.rings())
      if (!bell.wait(seen, monotonic_ns() + kLong)) ++timeouts;
  });
  for (std::uint32_t i = 0; i < kRings; ++i) bell.ring();
  waiter.join();
  EXPECT_EQ(timeouts, 0);
  EXPECT_EQ(bell.rings(), kRings);
}

}  // namespace
}  // namespace peic::rt
