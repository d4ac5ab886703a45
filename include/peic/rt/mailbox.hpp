// Single-writer, single-reader "latest value" mailbox (a seqlock over a
// trivially copyable T): the writer never blocks, the reader gets the newest
// complete value or nothing. Used to hand the latest state from the receive
// thread to the real-time loop, and telemetry from the loop to a logger.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace peic::rt {

template <class T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>, "LatestValue<T> needs a trivially copyable T");

 public:
  /// Publishes a new value (writer thread only). Wait-free.
  void write(const T& value) noexcept {
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);  // odd: writing
    std::atomic_thread_fence(std::memory_order_release);
    std::memcpy(&storage_, &value, sizeof(T));
    std::atomic_thread_fence(std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);  // even: complete
  }

  /// Copies the newest complete value into out if it is newer than
  /// *last_version (reader thread only). Returns true when out was updated.
  /// Gives up after a few torn reads (writer busy) and returns false.
  bool read_newer(T& out, std::uint64_t* last_version) const noexcept {
    for (int attempt = 0; attempt < 8; ++attempt) {
      const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
      if (s1 & 1u) continue;
      if (last_version && s1 == *last_version) return false;
      if (s1 == 0) return false;  // never written
      T tmp;
      std::memcpy(&tmp, &storage_, sizeof(T));
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s1) {
        out = tmp;
        if (last_version) *last_version = s1;
        return true;
      }
    }
    return false;
  }

  std::uint64_t version() const noexcept { return seq_.load(std::memory_order_acquire); }

 private:
  alignas(64) std::atomic<std::uint64_t> seq_{0};
  alignas(64) T storage_{};
};

/// Bounded single-producer single-consumer ring of trivially copyable T:
/// the real-time side pushes without blocking (a full ring drops and counts),
/// the other side pops at leisure.
template <class T, std::size_t Capacity>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>);
  static_assert((Capacity & (Capacity - 1)) == 0, "Capacity must be a power of two");

 public:
  bool push(const T& v) noexcept {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) >= Capacity) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    buf_[h & (Capacity - 1)] = v;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }
  bool pop(T& out) noexcept {
    const std::size_t t = tail_.load(std::memory_order_relaxed);
    if (t == head_.load(std::memory_order_acquire)) return false;
    out = buf_[t & (Capacity - 1)];
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  alignas(64) std::atomic<std::uint64_t> dropped_{0};
  T buf_[Capacity];
};

}  // namespace peic::rt
