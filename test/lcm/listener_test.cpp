// Listeners: newest-only hand-off, filtering, and garbage on the channel.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include "peic/lcm/transport.hpp"

namespace {

const char* kUrl = "udpm://239.255.76.67:7692?ttl=0";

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
  for (int i = 0; i < 200; ++i) {
    if (p()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

TEST(StateListener, FiltersSenderOrderAndGarbage) {
  peic::lcm::Node rx(kUrl);
  peic::lcm::StateListener listener(rx, "PEIC_LT_STATE", 2, /*sender_id=*/7);
  rx.start();
  lcm::LCM tx(kUrl);
  ASSERT_TRUE(tx.good());

  auto m = state(5, 7, 0.5);
  tx.publish("PEIC_LT_STATE", &m);
  ASSERT_TRUE(wait_for([&] { return listener.counters().accepted.load() == 1; }));

  auto other = state(6, 99, 9.0);  // unknown sender
  tx.publish("PEIC_LT_STATE", &other);
  auto old = state(4, 7, 4.0);  // older sequence
  tx.publish("PEIC_LT_STATE", &old);
  const char garbage[] = "not an lcm message at all";
  tx.publish("PEIC_LT_STATE", garbage, sizeof(garbage));
  std::vector<uint8_t> buf(m.getEncodedSize());
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  tx.publish("PEIC_LT_STATE", buf.data(), static_cast<unsigned>(buf.size() - 3));  // truncated
  ASSERT_TRUE(wait_for([&] {
    return listener.counters().other_sender.load() == 1 && listener.counters().out_of_order.load() == 1 &&
           listener.counters().malformed.load() == 2;
  }));

  peic::lcm::StateSample s;
  std::uint64_t version = 0;
  ASSERT_TRUE(listener.read_newer(s, &version));
  EXPECT_EQ(s.sequence, 5);
  EXPECT_DOUBLE_EQ(s.position[0], 0.5);
  EXPECT_TRUE(s.valid);
  EXPECT_FALSE(listener.read_newer(s, &version));  // nothing newer

  auto bad = state(8, 7, std::nan(""));
  tx.publish("PEIC_LT_STATE", &bad);
  ASSERT_TRUE(wait_for([&] { return listener.read_newer(s, &version); }));
  EXPECT_EQ(s.sequence, 8);
  EXPECT_FALSE(s.valid);  // passed on marked invalid, so the controller reacts
  EXPECT_EQ(listener.counters().non_finite.load(), 1u);
  rx.stop();
}

TEST(CommandListener, DropsNonFiniteAndWrongDimension) {
  peic::lcm::Node rx(kUrl);
  peic::lcm::CommandListener listener(rx, "PEIC_LT_CMD", 1);
  rx.start();
  lcm::LCM tx(kUrl);
  peic::lcmt_robot_command c{};
  c.sequence = 3;
  c.num_inputs = 1;
  c.input = {std::numeric_limits<double>::infinity()};
  tx.publish("PEIC_LT_CMD", &c);
  c.num_inputs = 2;
  c.input = {1.0, 2.0};
  tx.publish("PEIC_LT_CMD", &c);
  c.num_inputs = 1;
  c.input = {1.25};
  tx.publish("PEIC_LT_CMD", &c);
  ASSERT_TRUE(wait_for([&] { return listener.counters().accepted.load() == 1; }));
  EXPECT_EQ(listener.counters().non_finite.load(), 1u);
  EXPECT_EQ(listener.counters().malformed.load(), 1u);
  peic::lcm::CommandSample s;
  std::uint64_t v = 0;
  ASSERT_TRUE(listener.read_newer(s, &v));
  EXPECT_DOUBLE_EQ(s.input[0], 1.25);
  rx.stop();
}

}  // namespace
