// The controller's command path does not allocate: encoding an
// lcmt_robot_command into the preallocated buffer and lcm::LCM::publish of the
// bytes (LCM's udpm provider: header on the stack, sendmsg) are counted with
// an interposed malloc family (test/support/alloc_counter.hpp), on this thread.
// Skipped under AddressSanitizer, which owns malloc. On a UDP port of its own
// (lcm_test_util.hpp), so parallel runs cannot collide.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <cstdlib>
#include <vector>

#include "alloc_counter.hpp"
#include "lcm_test_util.hpp"
#include "peic/lcmt_robot_command.hpp"

namespace {

void ignore(const lcm_recv_buf_t*, const char*, void*) {}

std::uint64_t allocations() { return peic::alloc_counter::thread_count(); }

TEST(LcmPublish, CommandEncodeAndPublishDoNotAllocate) {
  if (!peic::alloc_counter::available()) GTEST_SKIP() << "sanitizer build: malloc is not interposable";
  const peic::test::PrivateUdpmUrl url;
  lcm::LCM lc(url.url());
  ASSERT_TRUE(lc.good()) << "LCM could not start on " << url.url() << " (scripts/lcm-loopback)";
  const std::string channel = "PEIC_TEST_COMMAND";
  peic::lcmt_robot_command cmd{};
  cmd.num_inputs = 2;
  cmd.input.assign(2, 0.0);
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(cmd.getEncodedSize()) + 64);
  // the counter works: a deliberate allocation is seen
  std::uint64_t a0 = allocations();
  void* volatile probe = std::malloc(16);  // volatile: the compiler may not drop the pair
  const std::uint64_t probe_count = allocations() - a0;
  std::free(probe);
  ASSERT_EQ(probe_count, 1u) << "malloc interposition is not in effect";
  // ... and it sees liblcm's own allocations (subscribing allocates)
  a0 = allocations();
  lcm_subscription_t* sub = lcm_subscribe(lc.getUnderlyingLCM(), "PEIC_TEST_OTHER", &ignore, nullptr);
  ASSERT_GT(allocations() - a0, 0u) << "liblcm's allocations are not counted";
  lcm_unsubscribe(lc.getUnderlyingLCM(), sub);
  // warm-up publish (any lazy set-up happens here, as in the loop's first period)
  const int len0 = cmd.encode(buf.data(), 0, static_cast<int>(buf.size()));
  ASSERT_GT(len0, 0);
  ASSERT_EQ(lc.publish(channel, buf.data(), static_cast<unsigned>(len0)), 0);
  a0 = allocations();
  int failures = 0;
  for (int k = 0; k < 2000; ++k) {
    cmd.utime = k;
    cmd.sequence = k;
    cmd.input[0] = 0.001 * k;
    cmd.input[1] = -0.001 * k;
    const int len = cmd.encode(buf.data(), 0, static_cast<int>(buf.size()));
    if (len <= 0 || lc.publish(channel, buf.data(), static_cast<unsigned>(len)) != 0) ++failures;
  }
  const std::uint64_t counted = allocations() - a0;
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(counted, 0u) << "allocations in 2000 encode + publish calls";
}

}  // namespace
