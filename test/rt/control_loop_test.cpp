// rt::ControlLoop on a fake clock: the fixed-rate grid, deadline misses and
// skipped wake-ups, the phase lock to the plant, compute-on-arrival, stopping.
#include "peic/rt/control_loop.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "fake_clock.hpp"

namespace peic::rt {
namespace {

constexpr std::int64_t kT = 2'500'000;  // 400 Hz
constexpr std::int64_t kUs = 1'000;

/// A plant publishing at fixed times: poll() hands out the newest state that has arrived.
struct ScriptedPlant {
  test::FakeClock& clock;
  std::vector<std::int64_t> arrivals;
  std::size_t next = 0;
  bool operator()(std::int64_t& receive_ns) {
    bool fresh = false;
    while (next < arrivals.size() && arrivals[next] <= clock.now_ns()) {
      receive_ns = arrivals[next++];
      fresh = true;
    }
    return fresh;
  }
};

/// Runs the loop on the plant; every cycle is kept; `last(cycle)` true ends the run on that cycle.
template <class Last>
std::vector<Cycle> run_until(ControlLoop& loop, ScriptedPlant& plant, Last last) {
  std::vector<Cycle> seen;
  std::atomic<bool> stop{false};
  loop.run(plant,
           [&](const Cycle& c) {
             seen.push_back(c);
             return last(c) ? StepResult::kStop : StepResult::kDone;
           },
           stop);
  return seen;
}

std::vector<std::int64_t> every_period(std::int64_t first, int count, std::int64_t period = kT) {
  std::vector<std::int64_t> a;
  for (int k = 0; k < count; ++k) a.push_back(first + k * period);
  return a;
}

TEST(ControlLoop, ClockTriggerKeepsTheGridSkipsPastWakeUpsAndCountsMisses) {
  test::FakeClock clock;
  LoopOptions o;
  o.period_ns = kT;
  o.phase_lock_ns = 0;  // free-running
  ControlLoop loop(o, clock);
  ScriptedPlant plant{clock, {}};
  std::vector<Cycle> seen;
  const std::int64_t t0 = clock.now_ns();
  std::atomic<bool> stop{false};
  loop.run(plant,
           [&](const Cycle& c) {
             seen.push_back(c);
             if (c.index == 3) clock.advance(2 * kT + kT / 2);  // this step takes 2.5 periods
             return seen.size() == 10 ? StepResult::kStop : StepResult::kDone;
           },
           stop);
  ASSERT_EQ(seen.size(), 10u);
  for (const Cycle& c : seen) {
    EXPECT_EQ((c.planned_wake_ns - t0) % kT, 0) << "cycle " << c.index << " left the grid";
    EXPECT_EQ(c.deadline_ns, c.planned_wake_ns + kT);
    EXPECT_FALSE(c.fresh);
  }
  EXPECT_EQ(seen[1].planned_wake_ns - seen[0].planned_wake_ns, kT);
  // cycle 3 ran until t3 + 2.5 T: cycle 4 (planned t3 + T) starts 1.5 T late and misses its
  // deadline too; the wake-up at t3 + 2T is already past and skipped; the grid goes on at t3 + 3T
  EXPECT_EQ(seen[4].planned_wake_ns - seen[3].planned_wake_ns, kT);
  EXPECT_EQ(seen[4].wake_late_ns(), kT + kT / 2);
  EXPECT_EQ(seen[5].planned_wake_ns - seen[4].planned_wake_ns, 2 * kT);
  EXPECT_EQ(seen[5].wake_late_ns(), 0);
  EXPECT_EQ(loop.deadline_misses(), 2);
  EXPECT_EQ(loop.skipped_periods(), 1);
  EXPECT_EQ(loop.cycles(), 10);
  EXPECT_EQ(loop.step_us().count(), 9u);  // the stopping cycle is not timed
}

TEST(ControlLoop, PhaseLockWakesJustAfterThePlantsEarliestArrival) {
  test::FakeClock clock;
  const std::int64_t t0 = clock.now_ns();
  // The plant publishes 1.0 ms into each period; its first three states come late
  // (start-up), 2.1, 1.7, 1.3 ms into their periods.
  std::vector<std::int64_t> a = every_period(t0 + 1'000 * kUs, 200);
  a[0] += 1'100 * kUs;
  a[1] += 700 * kUs;
  a[2] += 300 * kUs;
  LoopOptions o;
  o.period_ns = kT;
  o.phase_lock_ns = 300 * kUs;
  ControlLoop loop(o, clock);
  ScriptedPlant plant{clock, a};
  const std::vector<Cycle> seen = run_until(loop, plant, [](const Cycle& c) { return c.index == 99; });
  // from a few cycles on, each cycle wakes 300 us after the plant's state and finds it fresh
  int locked = 0;
  for (const Cycle& c : seen) {
    if (c.index < 10) continue;
    ASSERT_TRUE(c.fresh) << "cycle " << c.index;
    EXPECT_EQ(c.wake_ns - c.state_receive_ns, 300 * kUs) << "cycle " << c.index;
    ++locked;
  }
  EXPECT_EQ(locked, 90);
  EXPECT_EQ(loop.deadline_misses(), 0);
}

TEST(ControlLoop, StateTriggerStepsOnArrivalAndReportsSilence) {
  test::FakeClock clock;
  const std::int64_t t0 = clock.now_ns();
  std::vector<std::int64_t> a = every_period(t0 + 1'000 * kUs, 5);
  a.push_back(a.back() + 100'000 * kUs);  // then 100 ms of silence, then one more state
  LoopOptions o;
  o.period_ns = kT;
  o.trigger = Trigger::kState;
  o.state_wait_ns = 20'000 * kUs;  // 20 ms
  o.state_poll_ns = 20 * kUs;
  ControlLoop loop(o, clock);
  ScriptedPlant plant{clock, a};
  const std::vector<Cycle> seen = run_until(loop, plant, [&](const Cycle&) { return plant.next == a.size(); });
  int fresh = 0, silent = 0;
  for (const Cycle& c : seen) {
    if (c.fresh) {
      ++fresh;
      EXPECT_LE(c.wake_ns - c.state_receive_ns, 20 * kUs) << "cycle " << c.index << " waited past one poll";
      EXPECT_EQ(c.deadline_ns, c.state_receive_ns + kT);
    } else {
      ++silent;
      EXPECT_GT(c.wake_ns - seen[4].state_receive_ns, 20'000 * kUs);
    }
  }
  EXPECT_EQ(fresh, 6);
  EXPECT_EQ(silent, 4);  // 100 ms of silence: a cycle every 20 ms wait
  EXPECT_EQ(loop.cycles_without_fresh_state(), 4);
  EXPECT_EQ(loop.wake_latency_us().count(), 6u);
}

TEST(ControlLoop, IdleStepsAreNotTimedAndTheStopFlagEndsTheLoop) {
  test::FakeClock clock;
  LoopOptions o;
  o.phase_lock_ns = 0;
  ControlLoop loop(o, clock);
  ScriptedPlant plant{clock, {}};
  std::atomic<bool> stop{false};
  int calls = 0;
  loop.run(plant,
           [&](const Cycle&) {
             if (++calls == 5) stop = true;
             return StepResult::kIdle;
           },
           stop);
  EXPECT_EQ(calls, 5);
  EXPECT_EQ(loop.step_us().count(), 0u);
  EXPECT_EQ(loop.cycles(), 5);
}

TEST(LoopOptions, BadValuesAreRefusedWithTheFieldNamed) {
  test::FakeClock clock;
  auto refused = [&](LoopOptions o, const char* field) {
    try {
      ControlLoop loop(o, clock);
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      return;
    }
    ADD_FAILURE() << field << " accepted";
  };
  LoopOptions o;
  o.period_ns = 0;
  refused(o, "period_ns");
  o = LoopOptions();
  o.phase_lock_ns = o.period_ns;
  refused(o, "phase_lock_ns");
  o = LoopOptions();
  o.state_wait_ns = 0;
  refused(o, "state_wait_ns");
  o = LoopOptions();
  o.state_poll_ns = o.state_wait_ns + 1;
  refused(o, "state_poll_ns");
}

}  // namespace
}  // namespace peic::rt
