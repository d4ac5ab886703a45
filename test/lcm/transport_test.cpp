// LCM's UDP multicast works on this machine (loopback route, ttl=0): a
// message published is received and decodes. Fails with the fix if not.
// On a port of its own (lcm_test_util.hpp), so parallel runs cannot collide.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcm_test_util.hpp"
#include "peic/lcm/codec.hpp"

namespace {

struct Receiver {
  int count = 0;
  peic::lcm::DecodeStatus last = peic::lcm::DecodeStatus::kMalformed;
  peic::lcmt_robot_state state;
};

// A plain function, not LCM's member-function subscribe: GCC 12's vptr sanitizer
// miscompiles that one's dispatch (src/lcm/transport.cpp).
void on_raw(const lcm::ReceiveBuffer* rbuf, const std::string&, Receiver* r) {
  ++r->count;
  r->last = peic::lcm::decode_state(rbuf->data, static_cast<int>(rbuf->data_size), r->state, 2);
}

TEST(LcmTransport, LoopbackMulticastDeliversAState) {
  const peic::test::PrivateUdpmUrl url;
  lcm::LCM lc(url.url());
  ASSERT_TRUE(lc.good()) << "LCM could not start on " << url.url() << "; as root: ip link set lo multicast on; "
                            "ip route add 224.0.0.0/4 dev lo (scripts/lcm-loopback does it)";
  Receiver r;
  lc.subscribeFunction("PEIC_TEST_STATE", &on_raw, &r);
  peic::lcmt_robot_state m{};
  m.utime = 1;
  m.sequence = 1;
  m.num_joints = 2;
  m.position = {0.1, 0.2};
  m.velocity = {0.0, 0.0};
  m.applied_input = {0.0, 0.0};
  for (int attempt = 0; attempt < 20 && r.count == 0; ++attempt) {
    ASSERT_EQ(lc.publish("PEIC_TEST_STATE", &m), 0);
    lc.handleTimeout(100);
  }
  ASSERT_GT(r.count, 0) << "no message came back over loopback multicast";
  EXPECT_EQ(r.last, peic::lcm::DecodeStatus::kOk);
  EXPECT_EQ(r.state.position, m.position);
}

}  // namespace
