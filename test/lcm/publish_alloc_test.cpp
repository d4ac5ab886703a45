// The controller's command path does not allocate: encoding an
// lcmt_robot_command into the preallocated buffer and lcm::LCM::publish of the
// bytes (LCM's udpm provider: header on the stack, sendmsg) are counted with
// an interposed malloc family. Skipped under AddressSanitizer, which owns malloc.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "peic/lcmt_robot_command.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define PEIC_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define PEIC_COUNT_MALLOC 0
#endif
#endif
#ifndef PEIC_COUNT_MALLOC
#define PEIC_COUNT_MALLOC 1
#endif

namespace {
std::atomic<long> g_allocations{0};
thread_local bool g_counting = false;
}  // namespace

#if PEIC_COUNT_MALLOC
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void* malloc(size_t n) {
  if (g_counting) ++g_allocations;
  return __libc_malloc(n);
}
void* calloc(size_t k, size_t n) {
  if (g_counting) ++g_allocations;
  return __libc_calloc(k, n);
}
void* realloc(void* p, size_t n) {
  if (g_counting) ++g_allocations;
  return __libc_realloc(p, n);
}
void* memalign(size_t a, size_t n) {
  if (g_counting) ++g_allocations;
  return __libc_memalign(a, n);
}
int posix_memalign(void** p, size_t a, size_t n) {
  if (g_counting) ++g_allocations;
  *p = __libc_memalign(a, n);
  return *p ? 0 : 12;  // ENOMEM
}
void* aligned_alloc(size_t a, size_t n) {
  if (g_counting) ++g_allocations;
  return __libc_memalign(a, n);
}
}
#endif

namespace {

void ignore(const lcm_recv_buf_t*, const char*, void*) {}

TEST(LcmPublish, CommandEncodeAndPublishDoNotAllocate) {
  if (!PEIC_COUNT_MALLOC) GTEST_SKIP() << "AddressSanitizer build: malloc is not interposable";
  lcm::LCM lc("udpm://239.255.76.67:7693?ttl=0");
  ASSERT_TRUE(lc.good()) << "LCM could not start (scripts/lcm-loopback)";
  const std::string channel = "PEIC_TEST_COMMAND";
  peic::lcmt_robot_command cmd{};
  cmd.num_inputs = 2;
  cmd.input.assign(2, 0.0);
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(cmd.getEncodedSize()) + 64);
  // the counter works: a deliberate allocation is seen
  g_counting = true;
  void* probe = std::malloc(16);
  g_counting = false;
  std::free(probe);
  ASSERT_EQ(g_allocations.load(), 1) << "malloc interposition is not in effect";
  // ... and it sees liblcm's own allocations (subscribing allocates)
  g_allocations = 0;
  g_counting = true;
  lcm_subscription_t* sub = lcm_subscribe(lc.getUnderlyingLCM(), "PEIC_TEST_OTHER", &ignore, nullptr);
  g_counting = false;
  ASSERT_GT(g_allocations.load(), 0) << "liblcm's allocations are not counted";
  lcm_unsubscribe(lc.getUnderlyingLCM(), sub);
  g_allocations = 0;
  // warm-up publish (any lazy set-up happens here, as in the loop's first period)
  const int len0 = cmd.encode(buf.data(), 0, static_cast<int>(buf.size()));
  ASSERT_GT(len0, 0);
  ASSERT_EQ(lc.publish(channel, buf.data(), static_cast<unsigned>(len0)), 0);
  g_counting = true;
  int failures = 0;
  for (int k = 0; k < 2000; ++k) {
    cmd.utime = k;
    cmd.sequence = k;
    cmd.input[0] = 0.001 * k;
    cmd.input[1] = -0.001 * k;
    const int len = cmd.encode(buf.data(), 0, static_cast<int>(buf.size()));
    if (len <= 0 || lc.publish(channel, buf.data(), static_cast<unsigned>(len)) != 0) ++failures;
  }
  g_counting = false;
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(g_allocations.load(), 0) << "allocations in 2000 encode + publish calls";
}

}  // namespace
