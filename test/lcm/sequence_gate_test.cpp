// SequenceGate: the sequence check of the state and command listeners.
#include <gtest/gtest.h>

#include "peic/lcm/transport.hpp"

namespace {
using peic::lcm::SequenceGate;

TEST(SequenceGate, AcceptsNewerIgnoresOlderAndRepeats) {
  SequenceGate g(false);
  EXPECT_TRUE(g.accept(5));   // the first one starts the stream
  EXPECT_TRUE(g.accept(6));
  EXPECT_TRUE(g.accept(9));   // gaps (dropped messages) are fine
  EXPECT_FALSE(g.accept(9));  // duplicate
  EXPECT_FALSE(g.accept(8));  // reordered
  EXPECT_TRUE(g.accept(10));
  SequenceGate c(true);       // commands: a re-sent answer repeats the sequence
  EXPECT_TRUE(c.accept(3));
  EXPECT_TRUE(c.accept(3));
  EXPECT_FALSE(c.accept(2));
}

// A flipped high bit in the sequence must not lock the receiver out.
TEST(SequenceGate, CorruptedJumpIsIgnoredAndCannotLockOut) {
  SequenceGate g(false, 1000, 3);
  for (std::int64_t s = 0; s < 10; ++s) ASSERT_TRUE(g.accept(s));
  EXPECT_FALSE(g.accept(10 + (std::int64_t(1) << 40)));  // implausible jump: ignored
  EXPECT_TRUE(g.accept(10));                             // the stream goes on
  // a corrupted FIRST message (nothing to compare with) is accepted, then the
  // genuine stream is taken up again after 3 consecutive messages
  SequenceGate h(false, 1000, 3);
  EXPECT_TRUE(h.accept(std::int64_t(1) << 50));
  bool resynced = true;
  EXPECT_FALSE(h.accept(1, &resynced));
  EXPECT_FALSE(resynced);
  EXPECT_FALSE(h.accept(2));
  EXPECT_TRUE(h.accept(3, &resynced));
  EXPECT_TRUE(resynced);
  EXPECT_TRUE(h.accept(4));
}

// A restarted sender (sequence from 0 again) is taken up after 3 messages.
TEST(SequenceGate, RestartedSenderIsTakenUp) {
  SequenceGate g(false, 1000, 3);
  for (std::int64_t s = 5000; s < 5010; ++s) ASSERT_TRUE(g.accept(s));
  EXPECT_FALSE(g.accept(0));
  EXPECT_FALSE(g.accept(1));
  EXPECT_TRUE(g.accept(2));
  EXPECT_TRUE(g.accept(3));
  // scattered old messages never resynchronize: they do not continue one another
  EXPECT_FALSE(g.accept(1));
  EXPECT_FALSE(g.accept(0));
  EXPECT_FALSE(g.accept(1));
  EXPECT_TRUE(g.accept(4));
}

}  // namespace
