// LCM message types: round trip, size, and that bad bytes are reported, never crash.
#include "peic/lcm/codec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {

using peic::lcm::DecodeStatus;

peic::lcmt_robot_state make_state(int n) {
  peic::lcmt_robot_state m{};
  m.utime = 123456;
  m.sequence = 42;
  m.sender_id = 7;
  m.status = peic::lcmt_robot_state::STATUS_INPUT_SATURATED;
  m.num_joints = static_cast<int8_t>(n);
  for (int i = 0; i < n; ++i) {
    m.position.push_back(0.1 * i);
    m.velocity.push_back(-0.2 * i);
    m.applied_input.push_back(i == 0 ? 1.5 : 0.0);
  }
  return m;
}

template <class Msg>
std::vector<uint8_t> encode(const Msg& m) {
  std::vector<uint8_t> buf(m.getEncodedSize());
  EXPECT_EQ(m.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return buf;
}

TEST(LcmCodec, StateRoundTrip) {
  const auto m = make_state(3);
  const auto buf = encode(m);
  peic::lcmt_robot_state out;
  ASSERT_EQ(peic::lcm::decode_state(buf.data(), static_cast<int>(buf.size()), out, 3), DecodeStatus::kOk);
  EXPECT_EQ(out.utime, m.utime);
  EXPECT_EQ(out.sequence, m.sequence);
  EXPECT_EQ(out.status, m.status);
  EXPECT_EQ(out.position, m.position);
  EXPECT_EQ(out.velocity, m.velocity);
  EXPECT_EQ(out.applied_input, m.applied_input);
}

TEST(LcmCodec, CommandEchoesStateAndRoundTrips) {
  peic::lcmt_robot_command c{};
  c.utime = 5000;
  c.sequence = 9;
  c.mode = peic::lcmt_robot_command::MODE_RUN;
  c.num_inputs = 2;
  c.input = {0.5, -0.25};
  const auto buf = encode(c);
  peic::lcmt_robot_command out;
  ASSERT_EQ(peic::lcm::decode_command(buf.data(), static_cast<int>(buf.size()), out, 2), DecodeStatus::kOk);
  EXPECT_EQ(out.utime, 5000);
  EXPECT_EQ(out.sequence, 9);
  EXPECT_EQ(out.input, c.input);
  // The wrong number of inputs for this robot is refused.
  EXPECT_EQ(peic::lcm::decode_command(buf.data(), static_cast<int>(buf.size()), out, 1), DecodeStatus::kBadDimension);
}

TEST(LcmCodec, EachTypeStaysFarBelow64KB) {
  auto s = make_state(peic::lcmt_robot_state::MAX_JOINTS);
  EXPECT_LT(s.getEncodedSize(), 1024);
  peic::lcmt_controller_status st{};
  st.num_coords = 16;
  st.reference.assign(16, 0.0);
  st.error.assign(16, 0.0);
  st.error_rate.assign(16, 0.0);
  st.num_unactuated = 16;
  st.bem.assign(16, 0.0);
  st.num_gp_channels = 16;
  st.gp_variance.assign(16, 0.0);
  st.num_inputs = 16;
  st.input.assign(16, 0.0);
  EXPECT_LT(st.getEncodedSize(), 2048);
  const auto buf = encode(st);
  peic::lcmt_controller_status out;
  EXPECT_EQ(peic::lcm::decode_status(buf.data(), static_cast<int>(buf.size()), out), DecodeStatus::kOk);
}

TEST(LcmCodec, NanInStateIsReported) {
  auto m = make_state(2);
  m.position[1] = std::numeric_limits<double>::quiet_NaN();
  const auto buf = encode(m);
  peic::lcmt_robot_state out;
  EXPECT_EQ(peic::lcm::decode_state(buf.data(), static_cast<int>(buf.size()), out), DecodeStatus::kNonFinite);
  m.position[1] = 0.0;
  m.velocity[0] = std::numeric_limits<double>::infinity();
  const auto buf2 = encode(m);
  EXPECT_EQ(peic::lcm::decode_state(buf2.data(), static_cast<int>(buf2.size()), out), DecodeStatus::kNonFinite);
}

TEST(LcmCodec, TruncatedAndTrailingBytesAreMalformed) {
  const auto buf = encode(make_state(2));
  peic::lcmt_robot_state out;
  for (int len = 0; len < static_cast<int>(buf.size()); ++len)
    EXPECT_EQ(peic::lcm::decode_state(buf.data(), len, out), DecodeStatus::kMalformed) << "length " << len;
  auto longer = buf;
  longer.push_back(0);
  EXPECT_EQ(peic::lcm::decode_state(longer.data(), static_cast<int>(longer.size()), out), DecodeStatus::kMalformed);
  EXPECT_EQ(peic::lcm::decode_state(nullptr, 10, out), DecodeStatus::kMalformed);
}

TEST(LcmCodec, WrongTypeIsMalformed) {
  peic::lcmt_robot_command c{};
  c.num_inputs = 1;
  c.input = {1.0};
  const auto buf = encode(c);
  peic::lcmt_robot_state out;
  EXPECT_EQ(peic::lcm::decode_state(buf.data(), static_cast<int>(buf.size()), out), DecodeStatus::kMalformed);
}

TEST(LcmCodec, DimensionBeyondMaxOrNegativeIsRefused) {
  auto m = make_state(2);
  auto buf = encode(m);
  // num_joints sits after the 8-byte fingerprint and utime, sequence, sender_id, status.
  const std::size_t num_joints_at = 8 + 8 + 8 + 4 + 4;
  ASSERT_EQ(buf[num_joints_at], 2);
  peic::lcmt_robot_state out;
  buf[num_joints_at] = static_cast<uint8_t>(-3);
  EXPECT_NE(peic::lcm::decode_state(buf.data(), static_cast<int>(buf.size()), out), DecodeStatus::kOk);
  auto big = make_state(peic::lcmt_robot_state::MAX_JOINTS + 1);
  const auto bigbuf = encode(big);
  EXPECT_EQ(peic::lcm::decode_state(bigbuf.data(), static_cast<int>(bigbuf.size()), out), DecodeStatus::kBadDimension);
}

TEST(LcmCodec, RandomGarbageNeverCrashes) {
  std::mt19937 rng(1234);
  const auto good = encode(make_state(3));
  int ok = 0;
  peic::lcmt_robot_state out;
  for (int trial = 0; trial < 20000; ++trial) {
    std::vector<uint8_t> buf = good;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int f = 0; f < flips; ++f) buf[rng() % buf.size()] = static_cast<uint8_t>(rng());
    buf.resize(rng() % (buf.size() + 8));
    const auto s = peic::lcm::decode_state(buf.data(), static_cast<int>(buf.size()), out, 3);
    if (s == DecodeStatus::kOk) {
      ++ok;
      ASSERT_EQ(out.position.size(), 3u);
      for (double x : out.position) ASSERT_TRUE(std::isfinite(x));
    }
  }
  // A flipped fingerprint or length is caught; only flips inside payload values may decode.
  EXPECT_LT(ok, 20000);
}

}  // namespace
