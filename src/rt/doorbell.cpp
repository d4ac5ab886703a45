#include "peic/rt/doorbell.hpp"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <climits>

#include "peic/rt/periodic_clock.hpp"

namespace peic::rt {
namespace {

static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t) &&
                  std::atomic<std::uint32_t>::is_always_lock_free,
              "a futex word must be a plain 32-bit integer");

std::uint32_t* word(std::atomic<std::uint32_t>& a) noexcept { return reinterpret_cast<std::uint32_t*>(&a); }

}  // namespace

void Doorbell::ring() noexcept {
  rings_.fetch_add(1, std::memory_order_seq_cst);
  // seq_cst on both sides: either this load sees the waiter, or the waiter's load sees the ring
  if (waiters_.load(std::memory_order_seq_cst) != 0)
    syscall(SYS_futex, word(rings_), FUTEX_WAKE | FUTEX_PRIVATE_FLAG, INT_MAX, nullptr, nullptr, 0);
}

bool Doorbell::wait(std::uint32_t seen, std::int64_t until_ns) noexcept {
  waiters_.fetch_add(1, std::memory_order_seq_cst);
  const timespec ts = to_timespec(until_ns);
  bool rang = rings_.load(std::memory_order_seq_cst) != seen;
  while (!rang) {
    // FUTEX_WAIT_BITSET: an absolute timeout on CLOCK_MONOTONIC (a past one returns at once);
    // returns at once too when the word is no longer `seen` (a ring between the load and the call)
    const long r = syscall(SYS_futex, word(rings_), FUTEX_WAIT_BITSET | FUTEX_PRIVATE_FLAG, seen, &ts,
                           nullptr, FUTEX_BITSET_MATCH_ANY);
    const int err = r == 0 ? 0 : errno;
    rang = rings_.load(std::memory_order_acquire) != seen;
    // A wake with the count unchanged is a ring meant for an earlier wait, whose ring() saw that
    // wait's waiter before it left: sleep again (EAGAIN: the word changed, seen above). The time
    // (ETIMEDOUT), a signal (EINTR) or a futex error ends a wait unrung.
    if (err != 0 && err != EAGAIN) break;
  }
  waiters_.fetch_sub(1, std::memory_order_relaxed);
  return rang;
}

}  // namespace peic::rt
