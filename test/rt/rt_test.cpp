#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "peic/core/error.hpp"
#include "peic/rt/histogram.hpp"
#include "peic/rt/mailbox.hpp"
#include "peic/rt/periodic_clock.hpp"
#include "peic/rt/realtime.hpp"

namespace {

TEST(LatencyHistogram, PercentilesOfAKnownDistribution) {
  peic::rt::LatencyHistogram h;
  for (int i = 1; i <= 1000; ++i) h.record(i);  // 1..1000 µs
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_NEAR(h.mean(), 500.5, 1e-9);
  EXPECT_NEAR(h.percentile(0.5), 501.0, 1.0);
  EXPECT_NEAR(h.percentile(0.99), 991.0, 1.0);
  EXPECT_DOUBLE_EQ(h.percentile(1.0), 1000.0);
  EXPECT_DOUBLE_EQ(h.max(), 1000.0);
}

TEST(LatencyHistogram, TailBeyondLinearRangeAndBadValues) {
  peic::rt::LatencyHistogram h;
  for (int i = 0; i < 99; ++i) h.record(10.0);
  h.record(1.0e6);  // one 1 s outlier
  EXPECT_LE(h.percentile(0.5), 11.0);
  EXPECT_DOUBLE_EQ(h.max(), 1.0e6);
  EXPECT_GT(h.percentile(0.999), 9.0e5);  // within the 5 % log bin, capped at max
  EXPECT_LE(h.percentile(0.999), 1.0e6);
  h.record(-5.0);
  h.record(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(h.count(), 102u);
  EXPECT_GE(h.min(), 0.0);
}

TEST(LatestValue, ReaderSeesOnlyCompleteNewValues) {
  struct Sample { long a, b, c; };
  peic::rt::LatestValue<Sample> box;
  Sample out{};
  std::uint64_t version = 0;
  EXPECT_FALSE(box.read_newer(out, &version));  // never written
  std::atomic<bool> stop{false};
  std::atomic<long> last_written{0};
  std::thread writer([&] {  // writes until the reader has seen enough
    for (long i = 1; !stop.load(std::memory_order_relaxed); ++i) {
      box.write(Sample{i, 2 * i, 3 * i});
      last_written.store(i, std::memory_order_relaxed);
    }
  });
  long last = 0, reads = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (reads < 2000 && std::chrono::steady_clock::now() < until) {
    if (box.read_newer(out, &version)) {
      ASSERT_EQ(out.b, 2 * out.a);  // never a torn value
      ASSERT_EQ(out.c, 3 * out.a);
      ASSERT_GT(out.a, last);       // only newer values
      last = out.a;
      ++reads;
    }
  }
  stop = true;
  writer.join();
  EXPECT_GT(reads, 0);
  // Once the writer is done, the newest value is there.
  box.read_newer(out, &version);
  EXPECT_EQ(out.a, last_written.load());
  EXPECT_FALSE(box.read_newer(out, &version));  // nothing newer
}

TEST(SpscRing, FullRingDropsAndCounts) {
  peic::rt::SpscRing<int, 4> ring;
  for (int i = 0; i < 6; ++i) ring.push(i);
  EXPECT_EQ(ring.dropped(), 2u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(ring.pop(v));
}

TEST(PeriodicClock, KeepsTheGridAndSkipsOverruns) {
  peic::rt::PeriodicClock clock(2'000'000);  // 2 ms
  clock.start();
  const std::int64_t first = clock.planned_wake_ns();
  std::int64_t lat = clock.wait_next();
  EXPECT_GE(lat, 0);
  const std::int64_t p0 = clock.planned_wake_ns();
  EXPECT_NE(p0, first);
  const std::int64_t skipped_in_first = clock.skipped_periods();  // counted when the first wake-up was late
  clock.wait_next();
  // The next planned wake-up is one period on, or (if this thread was
  // descheduled past it on a busy machine) a whole number of periods with the
  // missed ones counted as skipped.
  const std::int64_t step = clock.planned_wake_ns() - p0;
  EXPECT_EQ(step % 2'000'000, 0);
  EXPECT_EQ(step / 2'000'000 - 1, skipped_in_first);
  // Overrun by ~3 periods: the schedule skips ahead on the same grid.
  std::this_thread::sleep_for(std::chrono::milliseconds(7));
  clock.wait_next();
  EXPECT_GE(clock.skipped_periods(), 2);
  EXPECT_EQ((clock.planned_wake_ns() - p0) % 2'000'000, 0);
}

TEST(Realtime, IgnoreDoesNothingAndPolicyParses) {
  peic::rt::RealtimeOptions o;
  o.policy = peic::rt::RealtimePolicy::kIgnore;
  const auto st = peic::rt::configure_realtime(o);
  EXPECT_TRUE(st.ok);
  EXPECT_FALSE(st.fifo);
  EXPECT_EQ(peic::rt::parse_realtime_policy("required"), peic::rt::RealtimePolicy::kRequired);
  EXPECT_THROW(peic::rt::parse_realtime_policy("sometimes"), peic::Error);
}

}  // namespace
