// The loops' real-time paths do not allocate: rt::ControlLoop::run (supervisor, law,
// link, observer, end-of-run protocol) and rt::PlantLoop::run (device, link, watchdog,
// a host stall, a silent device, the end of run) on a fake clock, counted with the
// interposed malloc family (test/support/alloc_counter.hpp) on this thread and under
// EIGEN_RUNTIME_NO_MALLOC (Eigen's guard routed to a flag, so the check is on in
// Release). Skipped under AddressSanitizer, which owns malloc.
#include "eigen_malloc_guard.hpp"  // first: before any Eigen header
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

#include "alloc_counter.hpp"
#include "fake_clock.hpp"
#include "peic/rt/control_loop.hpp"
#include "peic/rt/plant_loop.hpp"

namespace peic::rt {
namespace {

constexpr std::int64_t kT = 2'500'000;

/// A state each period from `first_ns` (its sequence k), a NaN at 30, silence from 200 to 210,
/// the plant's end of run at 400; sends are counted.
struct ScriptLink final : ControlLink {
  test::FakeClock& clock;
  std::int64_t first_ns, next = 0;
  long sends = 0;
  ScriptLink(test::FakeClock& c, std::int64_t first) : clock(c), first_ns(first) {}
  std::int64_t arrival(std::int64_t k) const { return first_ns + (k < 200 ? k : k + 10) * kT; }
  bool receive(RobotState& s, std::int64_t until_ns) noexcept override {
    if (next > 401) return false;
    if (arrival(next) > clock.now_ns()) {
      if (until_ns <= clock.now_ns()) return false;
      clock.sleep_until(std::min(until_ns, arrival(next)));
      if (arrival(next) > clock.now_ns()) return false;
    }
    s.sequence = next;
    s.utime = next * 2500;
    s.receive_ns = arrival(next);
    s.status = next >= 400 ? kStatusEndOfRun : 0;
    s.finite = next != 30;
    s.q.setConstant(2, 0.05);
    s.qd.setZero(2);
    ++next;
    return true;
  }
  void send(const RobotState&, CommandMode, const VecNd&) noexcept override { ++sends; }
};

struct NullObserver final : LoopObserver {
  long cycles = 0;
  void on_cycle(const CycleReport&) noexcept override { ++cycles; }
};

std::uint64_t allocations() { return alloc_counter::thread_count(); }

TEST(LoopAllocations, ControlLoopRunDoesNotAllocate) {
  if (!alloc_counter::available()) GTEST_SKIP() << "sanitizer build: malloc is not interposable";
  void* volatile probe = std::malloc(16);
  std::free(probe);
  test::FakeClock clock;
  LoopOptions o;
  o.period_ns = kT;
  SafetyOptions so;
  so.stale_s = 2 * kT * 1e-9;
  so.position_limits = VecNd::Constant(2, 1.0);
  ControlLoop loop(o, so, clock);  // setup may allocate
  ScriptLink link(clock, clock.now_ns() + kT / 2);
  NullObserver observer;
  std::atomic<bool> stop{false};
  auto law = [](const RobotState& s, VecNd& u) { u.setConstant(1, -2.0 * s.q[0]); };
  g_eigen_assert_failed = false;
  const std::uint64_t a0 = allocations();
  Eigen::internal::set_is_malloc_allowed(false);
  const ExitReport& r = loop.run(link, law, stop, &observer);
  Eigen::internal::set_is_malloc_allowed(true);
  const std::uint64_t counted = allocations() - a0;
  EXPECT_EQ(counted, 0u) << "allocations in ControlLoop::run";
  EXPECT_FALSE(g_eigen_assert_failed) << "Eigen allocated in ControlLoop::run";
  // the run did what is counted: steps, two safe-stop events, the end of run
  EXPECT_EQ(r.cause, ExitCause::kEndOfRun);
  EXPECT_EQ(r.steps, 399);  // every state but the NaN one
  EXPECT_EQ(r.safe_events, 2);
  EXPECT_GT(observer.cycles, 398);
  EXPECT_GT(link.sends, 400);
}

struct NullDevice final : Device {
  test::FakeClock& clock;
  int reads = 0, writes = 0;
  explicit NullDevice(test::FakeClock& c) : clock(c) {}
  int num_joints() const noexcept override { return 2; }
  int num_inputs() const noexcept override { return 1; }
  bool read(DeviceReading& r, std::int64_t) noexcept override {
    const int k = reads++;
    if (k >= 100 && k < 110) return false;  // silent for 10 periods
    r.q.setConstant(2, 0.01 * k);
    r.qd.setZero(2);
    return true;
  }
  void write(const VecNd&) noexcept override {
    if (++writes == 1000) clock.advance(30'000'000);  // the host froze 30 ms
  }
};

struct EchoPlantLink final : PlantLink {
  test::FakeClock& clock;
  RobotCommand pending;
  bool has = false;
  long published = 0;
  explicit EchoPlantLink(test::FakeClock& c) : clock(c) { pending.u.setZero(1); }
  void publish(const RobotState& s, bool) noexcept override {
    ++published;
    pending.sequence = s.sequence;
    pending.receive_ns = clock.now_ns() + 200'000;
    pending.u[0] = 0.1;
    has = s.sequence < 300;  // then silent: the watchdog trips
  }
  bool receive(RobotCommand& c) noexcept override {
    if (!has || pending.receive_ns > clock.now_ns()) return false;
    c = pending;
    has = false;
    return true;
  }
};

TEST(LoopAllocations, PlantLoopRunDoesNotAllocate) {
  if (!alloc_counter::available()) GTEST_SKIP() << "sanitizer build: malloc is not interposable";
  test::FakeClock clock;
  PlantLoopOptions o;
  o.period_ns = kT;
  o.substeps = 5;
  o.periods = 400;
  o.read_timeout_ns = 0;
  PlantLoop loop(o, clock);
  NullDevice device(clock);
  EchoPlantLink link(clock);
  std::atomic<bool> stop{false};
  g_eigen_assert_failed = false;
  const std::uint64_t a0 = allocations();
  Eigen::internal::set_is_malloc_allowed(false);
  const PlantReport& r = loop.run(device, link, stop);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(allocations() - a0, 0u) << "allocations in PlantLoop::run";
  EXPECT_FALSE(g_eigen_assert_failed) << "Eigen allocated in PlantLoop::run";
  EXPECT_EQ(r.periods_run, 400);
  EXPECT_EQ(r.host_stalls, 1);
  EXPECT_EQ(r.sensor_faults, 1);
  EXPECT_EQ(r.watchdog_trips, 1);
  EXPECT_EQ(device.writes, 2000);
}

}  // namespace
}  // namespace peic::rt
