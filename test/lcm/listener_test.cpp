// Listeners: newest-only hand-off, filtering, and garbage on the channel.
// In-process (LCM's memq provider): the test publishes on the node's own lcm
// instance and the node's receive thread dispatches to the listener, so
// parallel runs cannot hear each other and nothing is lost on the way. Each
// message is published once the previous one was handled, so every count is
// exact at every step, and each reaches the receive thread through memq's
// notify pipe, which ThreadSanitizer sees (scripts/test-sanitize --thread):
// messages queued behind another are handed over under glib's GMutex, which
// on Linux is a futex TSan cannot see, and the listener's decoding of them
// would be reported as racing LCM's copy of the message.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>
#include <vector>

#include "lcm_test_util.hpp"
#include "peic/lcm/transport.hpp"
#include "peic/rt/periodic_clock.hpp"

namespace {

const char* kUrl = peic::test::kMemqUrl;

peic::lcmt_robot_state state(std::int64_t seq, std::int32_t sender, double q0) {
  peic::lcmt_robot_state m{};
  m.utime = seq * 2500;
  m.sequence = seq;
  m.sender_id = sender;
  m.num_joints = 2;
  m.position = {q0, 0.0};
  m.velocity = {0.0, 0.0};
  m.applied_input = {0.0, 0.0};
  return m;
}

template <class Pred>
bool wait_for(Pred p) {
  for (int i = 0; i < 400; ++i) {
    if (p()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// Messages the listener has handled: each one counts in exactly one of these.
std::uint64_t handled(const peic::lcm::ListenerCounters& c) {
  return c.accepted.load() + c.malformed.load() + c.non_finite.load() + c.other_sender.load() +
         c.out_of_order.load();
}

// Publishes one message with publish() and waits until the listener has handled it.
template <class Publish>
::testing::AssertionResult publish_one(const peic::lcm::ListenerCounters& c, Publish publish) {
  const std::uint64_t before = handled(c);
  if (publish() != 0) return ::testing::AssertionFailure() << "LCM publish failed";
  if (!wait_for([&] { return handled(c) > before; }))
    return ::testing::AssertionFailure() << "the message was not handled within 2 s";
  if (handled(c) != before + 1) return ::testing::AssertionFailure() << "handled " << handled(c) - before;
  return ::testing::AssertionSuccess();
}

TEST(StateListener, FiltersSenderOrderAndGarbage) {
  peic::lcm::Node rx(kUrl);
  peic::lcm::StateListener listener(rx, "PEIC_LT_STATE", 2, /*sender_id=*/7);
  rx.start();
  lcm::LCM& tx = rx.lcm();  // memq: the same instance publishes and receives
  const auto& n = listener.counters();
  const char* ch = "PEIC_LT_STATE";

  const auto m = state(5, 7, 0.5);
  ASSERT_TRUE(publish_one(n, [&] { return tx.publish(ch, &m); }));
  EXPECT_EQ(n.accepted.load(), 1u);

  const auto other = state(6, 99, 9.0);  // unknown sender
  ASSERT_TRUE(publish_one(n, [&] { return tx.publish(ch, &other); }));
  EXPECT_EQ(n.other_sender.load(), 1u);
  const auto old = state(4, 7, 4.0);  // older sequence
  ASSERT_TRUE(publish_one(n, [&] { return tx.publish(ch, &old); }));
  EXPECT_EQ(n.out_of_order.load(), 1u);
  const char garbage[] = "not an lcm message at all";
  ASSERT_TRUE(publish_one(n, [&] { return tx.publish(ch, garbage, sizeof(garbage)); }));
  EXPECT_EQ(n.malformed.load(), 1u);
  std::vector<uint8_t> buf(m.getEncodedSize());
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  ASSERT_TRUE(publish_one(n, [&] { return tx.publish(ch, buf.data(), static_cast<unsigned>(buf.size() - 3)); }));
  EXPECT_EQ(n.malformed.load(), 2u);  // truncated
  EXPECT_EQ(n.accepted.load(), 1u);

  peic::lcm::StateSample s;
  std::uint64_t version = 0;
  ASSERT_TRUE(listener.read_newer(s, &version));
  EXPECT_EQ(s.sequence, 5);
  EXPECT_DOUBLE_EQ(s.position[0], 0.5);
  EXPECT_TRUE(s.valid);
  EXPECT_FALSE(listener.read_newer(s, &version));  // nothing newer

  const auto bad = state(8, 7, std::nan(""));
  ASSERT_TRUE(publish_one(n, [&] { return tx.publish(ch, &bad); }));
  ASSERT_TRUE(listener.read_newer(s, &version));
  EXPECT_EQ(s.sequence, 8);
  EXPECT_FALSE(s.valid);  // passed on marked invalid, so the controller reacts
  EXPECT_EQ(n.non_finite.load(), 1u);
  EXPECT_EQ(n.accepted.load(), 1u);
  rx.stop();
}

TEST(CommandListener, DropsNonFiniteAndWrongDimension) {
  peic::lcm::Node rx(kUrl);
  peic::lcm::CommandListener listener(rx, "PEIC_LT_CMD", 1);
  rx.start();
  lcm::LCM& tx = rx.lcm();
  const auto& n = listener.counters();
  const char* ch = "PEIC_LT_CMD";
  peic::lcmt_robot_command c{};
  c.sequence = 3;
  c.num_inputs = 1;
  c.input = {std::numeric_limits<double>::infinity()};
  ASSERT_TRUE(publish_one(n, [&] { return tx.publish(ch, &c); }));
  EXPECT_EQ(n.non_finite.load(), 1u);
  c.num_inputs = 2;
  c.input = {1.0, 2.0};
  ASSERT_TRUE(publish_one(n, [&] { return tx.publish(ch, &c); }));
  EXPECT_EQ(n.malformed.load(), 1u);
  c.num_inputs = 1;
  c.input = {1.25};
  ASSERT_TRUE(publish_one(n, [&] { return tx.publish(ch, &c); }));
  EXPECT_EQ(n.accepted.load(), 1u);
  EXPECT_EQ(n.non_finite.load(), 1u);
  EXPECT_EQ(n.malformed.load(), 1u);
  peic::lcm::CommandSample s;
  std::uint64_t v = 0;
  ASSERT_TRUE(listener.read_newer(s, &v));
  EXPECT_DOUBLE_EQ(s.input[0], 1.25);
  EXPECT_FALSE(listener.read_newer(s, &v));
  rx.stop();
}

// The real-time loop's wait for a state (rt::ControlLoop's kArrival): the receive
// thread wakes it as the sample lands; without one it returns at its deadline.
TEST(StateListener, WaitNewerWakesOnArrivalAndReturnsAtItsDeadlineWithoutOne) {
  peic::lcm::Node rx(kUrl);
  peic::lcm::StateListener listener(rx, "PEIC_LT_WAIT", 2);
  rx.start();
  peic::lcm::StateSample s;
  std::uint64_t version = 0;
  const std::int64_t until = peic::rt::monotonic_ns() + 2'000'000;
  EXPECT_FALSE(listener.wait_newer(s, &version, until));
  EXPECT_GE(peic::rt::monotonic_ns(), until);

  bool got = false;
  std::thread loop([&] {  // waits up to 60 s: only a lost wake-up would reach that
    got = listener.wait_newer(s, &version, peic::rt::monotonic_ns() + 60'000'000'000);
  });
  const auto m = state(3, 1, 0.25);
  ASSERT_EQ(rx.lcm().publish("PEIC_LT_WAIT", &m), 0);
  loop.join();
  ASSERT_TRUE(got);
  EXPECT_EQ(s.sequence, 3);
  EXPECT_EQ(s.position[0], 0.25);
  EXPECT_FALSE(listener.wait_newer(s, &version, 0));  // nothing newer, and no wait
  rx.stop();
}

}  // namespace
