// rt::ControlLoop::run on a fake clock: the loop runs the supervisor itself and applies
// its reactions -- the law on each fresh, sound state, its command echoing that state;
// the safe stop (zero input) for a stale, non-finite, out-of-range or faulted state or
// a non-finite command; the exit after the grace period or without a first state --
// runs the plant's end-of-run protocol, leaves the robot with shutdown commands and
// returns the report. No processes, no sleeps.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include "fake_clock.hpp"
#include "peic/rt/control_loop.hpp"

namespace peic::rt {
namespace {

constexpr std::int64_t kT = 2'500'000;  // 400 Hz
constexpr std::int64_t kMs = 1'000'000;

/// A plant on the fake clock: states arrive at scripted times; receive() waits for the next
/// one (as lcm::StateListener::wait_newer, waking `wake_ns` after an arrival); every command
/// sent is kept.
struct FakeLink final : ControlLink {
  struct Arrival {
    std::int64_t at_ns;
    RobotState state;
  };
  struct Sent {
    std::int64_t at_ns;
    std::int64_t sequence;
    CommandMode mode;
    double u0;
  };
  test::FakeClock& clock;
  std::vector<Arrival> arrivals;
  std::int64_t wake_ns = 10'000;
  std::size_t next = 0;
  std::vector<Sent> sent;

  explicit FakeLink(test::FakeClock& c) : clock(c) { sent.reserve(100000); }

  /// count states one period apart from `first_ns`, sequence from `seq0`, q = (0.1, 0.01).
  void add_states(std::int64_t first_ns, int count, std::int64_t seq0 = 0) {
    for (int k = 0; k < count; ++k) {
      RobotState s;
      s.sequence = seq0 + k;
      s.utime = s.sequence * (kT / 1000);
      s.q.setConstant(2, 0.1);
      s.q[1] = 0.01;
      s.qd.setZero(2);
      arrivals.push_back({first_ns + k * kT, s});
    }
  }
  bool take(RobotState& out) {
    bool fresh = false;
    while (next < arrivals.size() && arrivals[next].at_ns <= clock.now_ns()) {
      out = arrivals[next].state;
      out.receive_ns = arrivals[next].at_ns;
      ++next;
      fresh = true;
    }
    return fresh;
  }
  bool receive(RobotState& out, std::int64_t until_ns) noexcept override {
    if (take(out)) return true;
    if (until_ns <= clock.now_ns()) return false;
    const bool comes = next < arrivals.size() && arrivals[next].at_ns <= until_ns;
    clock.sleep_until(comes ? arrivals[next].at_ns + wake_ns : until_ns);
    return take(out);
  }
  void send(const RobotState& answering, CommandMode mode, const VecNd& u) noexcept override {
    sent.push_back({clock.now_ns(), answering.sequence, mode, mode == CommandMode::kRun && u.size() ? u[0] : 0.0});
  }
  std::vector<Sent> of(CommandMode mode) const {
    std::vector<Sent> out;
    for (const Sent& s : sent)
      if (s.mode == mode) out.push_back(s);
    return out;
  }
  void end_of_run(std::int64_t at_ns, std::int64_t seq, int count) {
    for (int i = 0; i < count; ++i) {
      RobotState s = arrivals.back().state;
      s.sequence = seq + i;
      s.status |= kStatusEndOfRun;
      arrivals.push_back({at_ns + i * 100'000, s});
    }
  }
};

LoopOptions arrival_options() {
  LoopOptions o;
  o.period_ns = kT;
  o.arrival_slack_ns = kT / 2;
  return o;
}

SafetyOptions safety_options() {
  SafetyOptions s;
  s.stale_s = 2 * kT * 1e-9;
  s.grace_s = 0.05;
  s.wait_first_s = 0.5;
  s.position_limits = VecNd::Constant(2, std::numeric_limits<double>::infinity());
  s.position_limits[1] = 0.3;  // the pendulum's balance limit
  return s;
}

/// u = 10 q_0 + sequence / 1000: the command says which state it answers.
struct EchoLaw {
  int calls = 0;
  void operator()(const RobotState& s, VecNd& u) {
    ++calls;
    u.resize(1);
    u[0] = 10 * s.q[0] + s.sequence * 1e-3;
  }
};

TEST(ControlLoopRun, TheLawAnswersEachFreshStateAndThePlantsEndOfRunEndsTheLoop) {
  test::FakeClock clock;
  FakeLink link(clock);
  const std::int64_t t0 = clock.now_ns();
  link.add_states(t0 + kMs, 40);
  link.end_of_run(t0 + kMs + 40 * kT, 40, 2);
  ControlLoop loop(arrival_options(), safety_options(), clock);
  EchoLaw law;
  std::atomic<bool> stop{false};
  const ExitReport& r = loop.run(link, law, stop);
  EXPECT_EQ(r.cause, ExitCause::kEndOfRun);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(law.calls, 40);
  EXPECT_EQ(r.steps, 40);
  EXPECT_EQ(r.safe_events, 0);
  const std::vector<FakeLink::Sent> run = link.of(CommandMode::kRun);
  ASSERT_EQ(run.size(), 40u);
  for (std::size_t k = 0; k < run.size(); ++k) {
    EXPECT_EQ(run[k].sequence, static_cast<std::int64_t>(k));
    EXPECT_DOUBLE_EQ(run[k].u0, 1.0 + k * 1e-3);
    EXPECT_EQ(run[k].at_ns, link.arrivals[k].at_ns + link.wake_ns);  // computed on arrival
  }
  // leaving: zero-input shutdown commands answering the plant's last (end-of-run) state
  const std::vector<FakeLink::Sent> shutdown = link.of(CommandMode::kShutdown);
  ASSERT_EQ(shutdown.size(), 3u);
  for (const FakeLink::Sent& s : shutdown) EXPECT_EQ(s.sequence, 41);
  EXPECT_EQ(link.sent.size(), 43u);
  EXPECT_EQ(r.state_age_us.count(), 40u);
}

TEST(ControlLoopRun, OneEndOfRunStateEndsNothingButTheSilenceAfterItDoes) {
  test::FakeClock clock;
  FakeLink link(clock);
  const std::int64_t t0 = clock.now_ns();
  link.add_states(t0 + kMs, 10);
  link.arrivals[5].state.status |= kStatusEndOfRun;  // one corrupted status bit
  link.end_of_run(t0 + kMs + 10 * kT, 10, 1);        // then one end-of-run state and silence
  ControlLoop loop(arrival_options(), safety_options(), clock);
  EchoLaw law;
  std::atomic<bool> stop{false};
  const ExitReport& r = loop.run(link, law, stop);
  EXPECT_EQ(r.cause, ExitCause::kEndOfRun);
  EXPECT_EQ(law.calls, 9);  // every state but the flagged one
  EXPECT_EQ(r.safe_events, 0);  // the silence after an end of run is not a dead plant
  EXPECT_EQ(link.of(CommandMode::kSafeStop).size(), 0u);
  ASSERT_EQ(link.of(CommandMode::kShutdown).size(), 3u);
  EXPECT_EQ(link.of(CommandMode::kShutdown)[0].sequence, 10);
}

TEST(ControlLoopRun, ASilentPlantGetsZeroInputWithinThreePeriodsThenTheLoopExitsAfterTheGracePeriod) {
  test::FakeClock clock;
  FakeLink link(clock);
  const std::int64_t t0 = clock.now_ns();
  link.add_states(t0 + kMs, 20);
  const std::int64_t last = link.arrivals.back().at_ns;
  ControlLoop loop(arrival_options(), safety_options(), clock);
  EchoLaw law;
  std::atomic<bool> stop{false};
  const ExitReport& r = loop.run(link, law, stop);
  EXPECT_EQ(r.cause, ExitCause::kGraceExceeded);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.exit_reasons, static_cast<unsigned>(kStale));
  const std::vector<FakeLink::Sent> safe = link.of(CommandMode::kSafeStop);
  ASSERT_FALSE(safe.empty());
  // the watchdog cycles of the arrival trigger: 1.5 T after the last state (still fresh: the
  // last command re-sent), 2.5 T (older than 2 T: stale, zero input)
  EXPECT_EQ(safe.front().at_ns - last, 2 * kT + kT / 2);
  EXPECT_LE(safe.front().at_ns - last, 3 * kT);
  const std::vector<FakeLink::Sent> run = link.of(CommandMode::kRun);
  ASSERT_EQ(run.size(), 21u);
  EXPECT_EQ(run.back().sequence, 19);  // the hold: the last command re-sent once
  EXPECT_EQ(run.back().at_ns - last, kT + kT / 2);
  // zero input every period until the event outlasts the grace period (50 ms), then the exit
  EXPECT_GT(safe.back().at_ns - safe.front().at_ns, 50 * kMs);
  EXPECT_LE(safe.back().at_ns - safe.front().at_ns, 50 * kMs + kT);
  ASSERT_EQ(r.safe_events, 1);
  EXPECT_EQ(r.events[0].reasons, static_cast<unsigned>(kStale));
  EXPECT_DOUBLE_EQ(r.events[0].planned_ms, 2.5 * kT * 1e-6);
  EXPECT_EQ(r.events[0].cycles, static_cast<std::int64_t>(safe.size()));
  EXPECT_EQ(link.of(CommandMode::kShutdown).size(), 3u);
  EXPECT_EQ(law.calls, 20);
}

TEST(ControlLoopRun, ABadStateIsAnsweredWithZeroInputAndTheLawResumesOnTheNextGoodOne) {
  test::FakeClock clock;
  FakeLink link(clock);
  const std::int64_t t0 = clock.now_ns();
  link.add_states(t0 + kMs, 30);
  link.arrivals[5].state.finite = false;
  link.arrivals[5].state.q[0] = std::nan("");
  link.arrivals[10].state.status |= kStatusPlantFault;
  link.arrivals[15].state.q[1] = 0.5;    // beyond the balance limit
  link.arrivals[20].state.qd[0] = 150;   // beyond the velocity limit
  link.arrivals[25].state.status |= kStatusSensorFault;
  link.end_of_run(t0 + kMs + 30 * kT, 30, 2);
  ControlLoop loop(arrival_options(), safety_options(), clock);
  EchoLaw law;
  std::atomic<bool> stop{false};
  const ExitReport& r = loop.run(link, law, stop);
  EXPECT_EQ(r.cause, ExitCause::kEndOfRun);
  EXPECT_EQ(law.calls, 25);
  EXPECT_EQ(r.safe_events, 5);
  EXPECT_EQ(r.safe_cycles, 5);
  std::vector<std::int64_t> zeroed;
  for (const FakeLink::Sent& s : link.of(CommandMode::kSafeStop)) zeroed.push_back(s.sequence);
  EXPECT_EQ(zeroed, (std::vector<std::int64_t>{5, 10, 15, 20, 25}));
  EXPECT_EQ(link.of(CommandMode::kRun).size(), 25u);
  EXPECT_EQ(r.events[0].reasons, static_cast<unsigned>(kNonFinite));
  EXPECT_EQ(r.events[1].reasons, static_cast<unsigned>(kPlantFault));
  EXPECT_EQ(r.events[2].reasons, static_cast<unsigned>(kOutOfRange));
  EXPECT_EQ(r.events[3].reasons, static_cast<unsigned>(kOutOfRange));
  EXPECT_EQ(r.events[4].reasons, static_cast<unsigned>(kPlantFault));
  EXPECT_EQ(r.reasons_seen, static_cast<unsigned>(kNonFinite | kPlantFault | kOutOfRange));
}

TEST(ControlLoopRun, ANonFiniteCommandIsNeverSent) {
  test::FakeClock clock;
  FakeLink link(clock);
  const std::int64_t t0 = clock.now_ns();
  link.add_states(t0 + kMs, 10);
  link.end_of_run(t0 + kMs + 10 * kT, 10, 2);
  ControlLoop loop(arrival_options(), safety_options(), clock);
  std::atomic<bool> stop{false};
  const ExitReport& r = loop.run(
      link,
      [](const RobotState& s, VecNd& u) {
        u.resize(1);
        u[0] = s.sequence == 4 ? std::numeric_limits<double>::infinity() : 1.0;
      },
      stop);
  EXPECT_EQ(r.bad_commands, 1);
  EXPECT_EQ(r.safe_events, 1);
  EXPECT_EQ(r.events[0].reasons, static_cast<unsigned>(kBadCommand));
  for (const FakeLink::Sent& s : link.sent) EXPECT_TRUE(std::isfinite(s.u0));
  ASSERT_EQ(link.of(CommandMode::kSafeStop).size(), 1u);
  EXPECT_EQ(link.of(CommandMode::kSafeStop)[0].sequence, 4);
}

TEST(ControlLoopRun, NoStateAtAllExitsAfterTheFirstStateWaitAndSendsNothing) {
  test::FakeClock clock;
  FakeLink link(clock);
  ControlLoop loop(arrival_options(), safety_options(), clock);
  EchoLaw law;
  std::atomic<bool> stop{false};
  const std::int64_t t0 = clock.now_ns();
  const ExitReport& r = loop.run(link, law, stop);
  EXPECT_EQ(r.cause, ExitCause::kNoFirstState);
  EXPECT_GE(clock.now_ns() - t0, 500 * kMs);
  EXPECT_LE(clock.now_ns() - t0, 500 * kMs + 2 * kT);
  EXPECT_TRUE(link.sent.empty());  // nothing to answer: no command at all
  EXPECT_EQ(law.calls, 0);
}

TEST(ControlLoopRun, TheStopFlagEndsTheLoopAndLeavesTheRobotWithZeroInput) {
  test::FakeClock clock;
  FakeLink link(clock);
  link.add_states(clock.now_ns() + kMs, 1000);
  ControlLoop loop(arrival_options(), safety_options(), clock);
  std::atomic<bool> stop{false};
  int calls = 0;
  const ExitReport& r = loop.run(
      link,
      [&](const RobotState&, VecNd& u) {
        u.setConstant(1, 1.0);
        if (++calls == 100) stop = true;
      },
      stop);
  EXPECT_EQ(r.cause, ExitCause::kNone);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(calls, 100);
  ASSERT_EQ(link.of(CommandMode::kShutdown).size(), 3u);
  EXPECT_EQ(link.of(CommandMode::kShutdown)[0].sequence, 99);
}

TEST(ControlLoopRun, LockstepSendsNothingWithoutAFreshStateWhereTheArrivalTriggerHolds) {
  for (Trigger trigger : {Trigger::kState, Trigger::kArrival}) {
    test::FakeClock clock;
    FakeLink link(clock);
    const std::int64_t t0 = clock.now_ns();
    link.add_states(t0 + kMs, 5);
    link.add_states(t0 + kMs + 5 * kT + kT + kT / 4, 5, 5);  // state 5 comes 1.25 periods late
    link.end_of_run(t0 + kMs + 12 * kT, 10, 2);
    LoopOptions o = arrival_options();
    o.trigger = trigger;
    o.state_wait_ns = kT + kT / 2;  // kState: a cycle without a fresh state after 1.5 T
    ControlLoop loop(o, safety_options(), clock);
    EchoLaw law;
    std::atomic<bool> stop{false};
    const ExitReport& r = loop.run(link, law, stop);
    EXPECT_EQ(r.cause, ExitCause::kEndOfRun);
    EXPECT_EQ(law.calls, 10);
    EXPECT_EQ(r.safe_events, 0);
    EXPECT_GE(r.cycles_without_fresh_state, 1);
    // kArrival re-sends the last command on its watchdog cycles (the hold); kState does not
    const std::size_t expected = trigger == Trigger::kState ? 10u : 10u + r.cycles_without_fresh_state;
    EXPECT_EQ(link.of(CommandMode::kRun).size(), expected) << "trigger " << static_cast<int>(trigger);
    if (trigger == Trigger::kArrival) {
      EXPECT_EQ(r.cycles_without_fresh_state, 2);  // after states 4 and 9
    }
  }
}

// Lockstep: however late the loop wakes for a state (here 3 periods, beyond the 2 of stale_s:
// a loaded host), the plant is waiting for its answer, so the law answers it; in real time
// (kArrival) a state that old is stale and gets the safe stop.
TEST(ControlLoopRun, LockstepAnswersAStateTheLoopWokeLateForWhereRealTimeStopsSafely) {
  for (Trigger trigger : {Trigger::kState, Trigger::kArrival}) {
    test::FakeClock clock;
    FakeLink link(clock);
    link.wake_ns = 3 * kT;
    const std::int64_t t0 = clock.now_ns();
    for (int k = 0; k < 10; ++k) link.add_states(t0 + kMs + k * 10 * kT, 1, k);  // one per answer
    link.end_of_run(t0 + kMs + 100 * kT, 10, 2);
    LoopOptions o = arrival_options();
    o.trigger = trigger;
    o.state_wait_ns = 20 * kT;
    ControlLoop loop(o, safety_options(), clock);
    EchoLaw law;
    std::atomic<bool> stop{false};
    const ExitReport& r = loop.run(link, law, stop);
    if (trigger == Trigger::kState) {
      EXPECT_EQ(r.cause, ExitCause::kEndOfRun);
      EXPECT_EQ(law.calls, 10);
      EXPECT_EQ(r.safe_events, 0);
      ASSERT_EQ(link.of(CommandMode::kRun).size(), 10u);
      for (int k = 0; k < 10; ++k) EXPECT_EQ(link.of(CommandMode::kRun)[k].sequence, k);
    } else {
      EXPECT_EQ(law.calls, 0);
      EXPECT_GE(r.safe_events, 1);
    }
  }
}

struct CountingObserver final : LoopObserver {
  int cycles = 0, stepped = 0, safe = 0;
  std::int64_t last_sequence = -1;
  void on_cycle(const CycleReport& r) noexcept override {
    ++cycles;
    if (r.stepped) ++stepped;
    if (r.reaction == Reaction::kSafeStop) ++safe;
    last_sequence = r.state->sequence;
  }
};

TEST(ControlLoopRun, TheObserverSeesEveryActingCycle) {
  test::FakeClock clock;
  FakeLink link(clock);
  const std::int64_t t0 = clock.now_ns();
  link.add_states(t0 + kMs, 20);
  link.arrivals[7].state.finite = false;
  link.end_of_run(t0 + kMs + 20 * kT, 20, 2);
  ControlLoop loop(arrival_options(), safety_options(), clock);
  EchoLaw law;
  CountingObserver seen;
  std::atomic<bool> stop{false};
  const ExitReport& r = loop.run(link, law, stop, &seen);
  EXPECT_EQ(seen.stepped, 19);
  EXPECT_EQ(seen.safe, 1);
  EXPECT_EQ(seen.cycles, 20);  // not the end-of-run cycles, which end the loop or act on nothing
  EXPECT_EQ(seen.last_sequence, 19);
  EXPECT_EQ(r.steps, 19);
}

TEST(ControlLoopRun, BadLoopOptionsAreRefused) {
  test::FakeClock clock;
  LoopOptions o = arrival_options();
  o.end_of_run_states = 0;
  EXPECT_THROW(ControlLoop(o, safety_options(), clock), std::invalid_argument);
  SafetyOptions s = safety_options();
  s.grace_s = -1;
  EXPECT_THROW(ControlLoop(arrival_options(), s, clock), std::invalid_argument);
}

}  // namespace
}  // namespace peic::rt
