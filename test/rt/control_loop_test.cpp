// rt::ControlLoop on a fake clock: compute on arrival with the clock as the
// watchdog, the fixed-rate grid, deadline misses and skipped wake-ups, the
// phase lock to the plant, the lockstep state trigger, stopping.
#include "peic/rt/control_loop.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "fake_clock.hpp"
#include "refused.hpp"
#include "peic/rt/supervisor.hpp"

namespace peic::rt {
namespace {

constexpr std::int64_t kT = 2'500'000;  // 400 Hz
constexpr std::int64_t kUs = 1'000;

/// A plant publishing at fixed times: poll() hands out the newest state that has arrived.
/// A waiting plant (as lcm::StateListener::wait_newer) sleeps on the clock until the next
/// arrival or until_ns, waking `wake_ns` after an arrival.
struct ScriptedPlant {
  test::FakeClock& clock;
  std::vector<std::int64_t> arrivals;
  bool waits = false;
  std::int64_t wake_ns = 0;
  std::size_t next = 0;
  long waited = 0;
  bool operator()(std::int64_t& receive_ns, std::int64_t until_ns) {
    if (take(receive_ns)) return true;
    if (!waits || until_ns <= clock.now_ns()) return false;
    ++waited;
    const bool comes = next < arrivals.size() && arrivals[next] <= until_ns;
    clock.sleep_until(comes ? arrivals[next] + wake_ns : until_ns);
    return take(receive_ns);
  }
  bool take(std::int64_t& receive_ns) {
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
  loop.run_cycles(plant,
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
  o.trigger = Trigger::kClock;
  o.phase_lock_ns = 0;  // free-running
  ControlLoop loop(o, clock);
  ScriptedPlant plant{clock, {}};
  std::vector<Cycle> seen;
  const std::int64_t t0 = clock.now_ns();
  std::atomic<bool> stop{false};
  loop.run_cycles(plant,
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
  o.trigger = Trigger::kClock;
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
      EXPECT_GE(c.wake_ns - seen[4].state_receive_ns, 20'000 * kUs);
    }
  }
  EXPECT_EQ(fresh, 6);
  EXPECT_EQ(silent, 4);  // 100 ms of silence: a cycle every 20 ms wait
  EXPECT_EQ(loop.cycles_without_fresh_state(), 4);
  EXPECT_EQ(loop.wake_latency_us().count(), 6u);
}

TEST(ControlLoop, ArrivalTriggerStepsOnEachStateAsItLandsWhateverItsJitter) {
  test::FakeClock clock;
  const std::int64_t t0 = clock.now_ns();
  // 1.0 ms into each period, late by up to 0.9 ms or early by 0.3 ms: one state to the next within T + the 1.25 ms slack
  std::vector<std::int64_t> a = every_period(t0 + 1'000 * kUs, 60);
  const std::int64_t jitter_us[] = {0, 400, -300, 900, 50};
  for (std::size_t k = 0; k < a.size(); ++k) a[k] += jitter_us[k % 5] * kUs;
  LoopOptions o;
  o.period_ns = kT;  // trigger: kArrival, the default
  ControlLoop loop(o, clock);
  ScriptedPlant plant{clock, a, /*waits=*/true, /*wake_ns=*/15 * kUs};
  const std::vector<Cycle> seen = run_until(loop, plant, [](const Cycle& c) { return c.index == 49; });
  ASSERT_EQ(seen.size(), 50u);
  for (const Cycle& c : seen) {
    ASSERT_TRUE(c.fresh) << "cycle " << c.index;
    EXPECT_EQ(c.state_receive_ns, a[c.index]);
    EXPECT_EQ(c.wake_ns - c.state_receive_ns, 15 * kUs) << "cycle " << c.index;  // the waiter's wake-up only
    EXPECT_EQ(c.planned_wake_ns, c.state_receive_ns);
    EXPECT_EQ(c.deadline_ns, c.state_receive_ns + kT);
  }
  EXPECT_EQ(loop.cycles_without_fresh_state(), 0);
  EXPECT_EQ(loop.deadline_misses(), 0);
  EXPECT_EQ(loop.wake_latency_us().count(), 50u);
  EXPECT_EQ(loop.wake_latency_us().percentile(1.0), 15.0);
}

TEST(ControlLoop, ArrivalTriggerPollsAPollThatDoesNotWait) {
  test::FakeClock clock;
  const std::int64_t t0 = clock.now_ns();
  const std::vector<std::int64_t> a = every_period(t0 + 1'003 * kUs, 20);
  LoopOptions o;
  o.period_ns = kT;
  o.state_poll_ns = 20 * kUs;
  ControlLoop loop(o, clock);
  ScriptedPlant plant{clock, a};  // returns at once
  const std::vector<Cycle> seen = run_until(loop, plant, [](const Cycle& c) { return c.index == 19; });
  for (const Cycle& c : seen) {
    ASSERT_TRUE(c.fresh) << "cycle " << c.index;
    EXPECT_LE(c.wake_ns - c.state_receive_ns, 20 * kUs) << "cycle " << c.index << " waited past one poll";
  }
}

// The clock as watchdog: without states, a cycle each period (before the first state,
// and from one period plus the slack after the last one); the supervisor, told the
// state's age, commands the safe stop within stale + one period of the last arrival.
TEST(ControlLoop, ArrivalWatchdogKeepsTheRateWhenThePlantFallsSilent) {
  test::FakeClock clock;
  const std::int64_t t0 = clock.now_ns();
  std::vector<std::int64_t> a = every_period(t0 + 3 * kT + 1'000 * kUs, 10);  // after 3 silent periods
  const std::int64_t last = a.back();
  a.push_back(last + 10'000 * kUs);  // then 10 ms of silence, one more state
  LoopOptions o;
  o.period_ns = kT;
  o.arrival_slack_ns = kT / 2;
  ControlLoop loop(o, clock);
  SafetyOptions so;
  so.stale_s = 2 * kT * 1e-9;
  Supervisor supervisor(so, t0);
  ScriptedPlant plant{clock, a, true, 10 * kUs};
  std::int64_t first_safe_ns = 0, receive_ns = 0;
  std::vector<Cycle> seen;
  std::atomic<bool> stop{false};
  loop.run_cycles(plant,
           [&](const Cycle& c) {
             seen.push_back(c);
             if (c.fresh) receive_ns = c.state_receive_ns;
             if (receive_ns != 0) {
               StateView v;
               v.receive_ns = receive_ns;
               if (supervisor.check(c.wake_ns, v).reaction == Reaction::kSafeStop && first_safe_ns == 0)
                 first_safe_ns = c.wake_ns;
             }
             return c.fresh && c.state_receive_ns == a.back() ? StepResult::kStop : StepResult::kDone;
           },
           stop);
  // before the first state: t0 + T, 2T, 3T
  ASSERT_GE(seen.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_FALSE(seen[k].fresh);
    EXPECT_EQ(seen[k].planned_wake_ns, t0 + (k + 1) * kT);
  }
  // the silence: last + 1.5 T, 2.5 T, ... < last + 10 ms, then the state at once
  std::vector<std::int64_t> watchdog;
  for (const Cycle& c : seen)
    if (!c.fresh && c.planned_wake_ns > last) watchdog.push_back(c.planned_wake_ns - last);
  const std::vector<std::int64_t> expected = {kT + kT / 2, 2 * kT + kT / 2, 3 * kT + kT / 2};
  EXPECT_EQ(watchdog, expected);
  EXPECT_EQ(seen.back().wake_ns, a.back() + 10 * kUs);
  EXPECT_EQ(loop.cycles_without_fresh_state(), 6);
  EXPECT_EQ(loop.cycles(), 3 + 10 + 3 + 1);
  EXPECT_EQ(first_safe_ns, last + 2 * kT + kT / 2);  // stale (> 2 T old) at the second watchdog cycle
  EXPECT_EQ(supervisor.safe_events(), 1);
}

TEST(ControlLoop, ArrivalTriggerCountsMissesFromTheArrivalAndTakesTheNewestStateAfterAnOverrun) {
  test::FakeClock clock;
  const std::int64_t t0 = clock.now_ns();
  const std::vector<std::int64_t> a = every_period(t0 + 1'000 * kUs, 20);
  LoopOptions o;
  o.period_ns = kT;
  ControlLoop loop(o, clock);
  ScriptedPlant plant{clock, a, true, 10 * kUs};
  std::vector<Cycle> seen;
  std::atomic<bool> stop{false};
  loop.run_cycles(plant,
           [&](const Cycle& c) {
             seen.push_back(c);
             if (c.index == 4) clock.advance(2 * kT + kT / 5);  // this step takes 2.2 periods
             return c.index == 10 ? StepResult::kStop : StepResult::kDone;
           },
           stop);
  // cycle 4 (state 4) overran: states 5 and 6 arrived meanwhile; cycle 5 takes state 6 at once
  EXPECT_EQ(loop.deadline_misses(), 1);
  ASSERT_TRUE(seen[5].fresh);
  EXPECT_EQ(seen[5].state_receive_ns, a[6]);
  EXPECT_EQ(seen[5].wake_ns, a[4] + 10 * kUs + 2 * kT + kT / 5);
  EXPECT_EQ(seen[5].deadline_ns, a[6] + kT);
  EXPECT_EQ(seen[6].state_receive_ns, a[7]);
  EXPECT_EQ(loop.cycles_without_fresh_state(), 0);
}

TEST(ControlLoop, IdleStepsAreNotTimedAndTheStopFlagEndsTheLoop) {
  test::FakeClock clock;
  LoopOptions o;
  o.phase_lock_ns = 0;
  ControlLoop loop(o, clock);
  ScriptedPlant plant{clock, {}};
  std::atomic<bool> stop{false};
  int calls = 0;
  loop.run_cycles(plant,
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
  const auto refused = [](const LoopOptions& o, const char* field) { test::expect_refused(o, field); };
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
  o = LoopOptions();
  o.arrival_slack_ns = o.period_ns;
  refused(o, "arrival_slack_ns");
  o = LoopOptions();
  o.max_wait_ns = 0;
  refused(o, "max_wait_ns");
}

}  // namespace
}  // namespace peic::rt
