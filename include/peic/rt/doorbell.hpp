// A wake-up between threads without a lock: the writer rings after it
// published (a state in a LatestValue mailbox), the reader sleeps until a
// ring or an absolute CLOCK_MONOTONIC time. Linux futex; a ring with no one
// waiting is one atomic increment and one load, no system call.
#pragma once

#include <atomic>
#include <cstdint>

namespace peic::rt {

class Doorbell {
 public:
  /// The ring count, to pass to wait(): read it before checking for news.
  std::uint32_t rings() const noexcept { return rings_.load(std::memory_order_acquire); }

  /// Wakes every waiter (writer thread). Wait-free when no one waits.
  void ring() noexcept;

  /// Sleeps while no ring came after `seen` was read (rings() == seen), at most until
  /// until_ns (CLOCK_MONOTONIC). True when it rang; false at the time or on a signal, never
  /// earlier: a wake-up left over from an earlier wait puts it back to sleep.
  bool wait(std::uint32_t seen, std::int64_t until_ns) noexcept;

 private:
  std::atomic<std::uint32_t> rings_{0};
  std::atomic<std::uint32_t> waiters_{0};
};

}  // namespace peic::rt
