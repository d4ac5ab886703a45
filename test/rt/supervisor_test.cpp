// rt::Supervisor on a fake timeline: stale state, grace, non-finite readings,
// limits, plant faults, a plant that comes back, a plant that never answers.
#include "peic/rt/supervisor.hpp"
#include "refused.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace peic::rt {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kStart = 5'000 * kMs;

SafetyOptions options() {
  SafetyOptions o;
  o.stale_s = 0.005;
  o.grace_s = 0.25;
  o.wait_first_s = 1.0;
  o.velocity_limit = 10.0;
  o.position_limits = VecNd::Constant(2, std::numeric_limits<double>::infinity());
  o.position_limits[1] = 0.3;  // |q_u| <= 0.3 rad
  return o;
}

struct State {
  VecNd q = VecNd::Zero(2), qd = VecNd::Zero(2);
  StateView view(std::int64_t receive_ns) {
    StateView v;
    v.receive_ns = receive_ns;
    v.q = &q;
    v.qd = &qd;
    return v;
  }
};

TEST(Supervisor, FreshStateRuns) {
  Supervisor sup(options(), kStart);
  State s;
  const Verdict v = sup.check(kStart + 10 * kMs, s.view(kStart + 9 * kMs));
  EXPECT_EQ(v.reaction, Reaction::kRun);
  EXPECT_EQ(v.reasons, kSafetyNone);
  EXPECT_EQ(sup.safe_events(), 0);
}

TEST(Supervisor, StaleStateStopsSafelyThenExitsAfterTheGracePeriod) {
  Supervisor sup(options(), kStart);
  State s;
  const std::int64_t last = kStart + 100 * kMs;  // the plant's last state; then silence
  EXPECT_EQ(sup.check(last + 5 * kMs, s.view(last)).reaction, Reaction::kRun);  // exactly stale_s old: still fresh
  const Verdict first = sup.check(last + 5 * kMs + 1, s.view(last));
  EXPECT_EQ(first.reaction, Reaction::kSafeStop);
  EXPECT_EQ(first.reasons, kStale);
  EXPECT_TRUE(first.event_start);
  // every period of the grace: a safe stop, the same event
  std::int64_t t = last + 5 * kMs + 1;
  int safe = 1;
  for (; t + 2'500'000 <= last + 5 * kMs + 1 + 250 * kMs; ++safe) {
    t += 2'500'000;
    const Verdict v = sup.check(t, s.view(last));
    ASSERT_EQ(v.reaction, Reaction::kSafeStop) << "at +" << (t - last) / 1e6 << " ms";
    EXPECT_FALSE(v.event_start);
  }
  const Verdict exit = sup.check(last + 5 * kMs + 1 + 250 * kMs + 1, s.view(last));
  EXPECT_EQ(exit.reaction, Reaction::kExit);
  EXPECT_EQ(exit.exit_cause, ExitCause::kGraceExceeded);
  EXPECT_EQ(exit.reasons, kStale);
  EXPECT_EQ(sup.safe_events(), 1);
  EXPECT_EQ(sup.safe_cycles(), safe + 1);
  EXPECT_STREQ(reason_name(exit.reasons), "stale");
}

TEST(Supervisor, NonFiniteReadingIsNotCheckedAgainstLimitsAndStopsSafely) {
  Supervisor sup(options(), kStart);
  State s;
  s.q[1] = std::nan("");
  StateView v = s.view(kStart);
  v.finite = false;
  const Verdict verdict = sup.check(kStart + kMs, v);
  EXPECT_EQ(verdict.reaction, Reaction::kSafeStop);
  EXPECT_EQ(verdict.reasons, kNonFinite);
  EXPECT_STREQ(reason_name(verdict.reasons), "non_finite");
}

TEST(Supervisor, PositionAndVelocityLimits) {
  Supervisor sup(options(), kStart);
  State s;
  s.q[0] = 100.0;  // the actuated coordinate has no position limit
  EXPECT_EQ(sup.check(kStart + kMs, s.view(kStart)).reaction, Reaction::kRun);
  s.q[1] = -0.31;  // balance lost
  EXPECT_EQ(sup.assess(kStart + kMs, s.view(kStart)), kOutOfRange);
  s.q[1] = 0.0;
  s.qd[0] = 10.5;  // beyond the velocity limit
  EXPECT_EQ(sup.assess(kStart + kMs, s.view(kStart)), kOutOfRange);
  s.qd[0] = 0.0;
  StateView v = s.view(kStart);
  v.plant_fault = true;
  EXPECT_EQ(sup.assess(kStart + kMs, v), kPlantFault);
  // several at once: all bits, the most severe named
  s.q[1] = 1.0;
  EXPECT_EQ(sup.assess(kStart + 10 * kMs, s.view(kStart)), kOutOfRange | kStale);
  EXPECT_STREQ(reason_name(kOutOfRange | kStale), "out_of_range");
}

TEST(Supervisor, PlantThatComesBackEndsTheEventAndTheNextEventHasItsOwnGrace) {
  Supervisor sup(options(), kStart);
  State s;
  std::int64_t t = kStart;
  EXPECT_EQ(sup.check(t + 20 * kMs, s.view(t)).reaction, Reaction::kSafeStop);      // silent for 20 ms
  EXPECT_EQ(sup.check(t + 200 * kMs, s.view(t)).reaction, Reaction::kSafeStop);     // 180 ms into the event
  t += 201 * kMs;
  EXPECT_EQ(sup.check(t + kMs, s.view(t)).reaction, Reaction::kRun);                // back
  EXPECT_FALSE(sup.in_event());
  const Verdict again = sup.check(t + 20 * kMs, s.view(t));                         // silent again
  EXPECT_EQ(again.reaction, Reaction::kSafeStop);
  EXPECT_TRUE(again.event_start);
  EXPECT_EQ(sup.check(t + 200 * kMs, s.view(t)).reaction, Reaction::kSafeStop);     // 180 ms: not the first event's 380
  EXPECT_EQ(sup.safe_events(), 2);
  EXPECT_EQ(sup.event_since_ns(), t + 20 * kMs);
}

TEST(Supervisor, NoFirstStateWaitsThenExits) {
  Supervisor sup(options(), kStart);
  EXPECT_EQ(sup.before_first_state(kStart + 999 * kMs).reaction, Reaction::kWaitForFirstState);
  const Verdict v = sup.before_first_state(kStart + 1000 * kMs + 1);
  EXPECT_EQ(v.reaction, Reaction::kExit);
  EXPECT_EQ(v.exit_cause, ExitCause::kNoFirstState);
  EXPECT_EQ(sup.safe_events(), 0);
}

TEST(Supervisor, ZeroGraceExitsOnTheSecondCycleOfAnEvent) {
  SafetyOptions o = options();
  o.grace_s = 0.0;
  Supervisor sup(o, kStart);
  State s;
  EXPECT_EQ(sup.check(kStart + 10 * kMs, s.view(kStart)).reaction, Reaction::kSafeStop);
  EXPECT_EQ(sup.check(kStart + 10 * kMs + 1, s.view(kStart)).reaction, Reaction::kExit);
}

TEST(SafetyOptions, BadValuesAreRefusedWithTheFieldNamed) {
  const auto refused = [](const SafetyOptions& o, const char* field) { test::expect_refused(o, field); };
  SafetyOptions o = options();
  o.stale_s = 0;
  refused(o, "stale_s");
  o = options();
  o.grace_s = std::nan("");
  refused(o, "grace_s");
  o = options();
  o.wait_first_s = -1;
  refused(o, "wait_first_s");
  o = options();
  o.velocity_limit = 0;
  refused(o, "velocity_limit");
  o = options();
  o.position_limits[0] = -1;
  refused(o, "position_limits");
  EXPECT_THROW(Supervisor(o, 0), std::invalid_argument);
}

}  // namespace
}  // namespace peic::rt
