// Single-writer, single-reader "latest value" mailbox (a seqlock over a
// trivially copyable T): the writer never blocks, the reader gets the newest
// complete value or nothing. Used to hand the latest state from the receive
// thread to the real-time loop, and telemetry from the loop to a logger.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace peic::rt {

namespace detail {
#if defined(__SANITIZE_THREAD__)
inline constexpr bool kThreadSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
inline constexpr bool kThreadSanitizer = true;
#else
inline constexpr bool kThreadSanitizer = false;
#endif
#else
inline constexpr bool kThreadSanitizer = false;
#endif
}  // namespace detail

/// The payload lives in 64-bit atomic words (sizeof(T) rounded up), each
/// stored and loaded relaxed between the sequence fences of H. Boehm, "Can
/// seqlocks get along with programming language memory models?" (MSPC 2012):
/// a reader racing the writer reads atomics, never plain memory, so a torn copy
/// is well defined (and discarded by the sequence check) rather than a data race.
/// ThreadSanitizer does not model stand-alone fences (GCC warns, -Wtsan), so
/// under it the two fences become the equivalent orderings on the words
/// themselves (release stores, acquire loads: a reader that sees a word of a
/// write also sees that write's odd sequence), which TSan checks exactly; on
/// x86-64 both forms compile to plain moves.
template <class T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>, "LatestValue<T> needs a trivially copyable T");
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "LatestValue needs lock-free 64-bit atomics");
  static constexpr std::size_t kWordBytes = sizeof(std::uint64_t);
  static constexpr std::size_t kWords = (sizeof(T) + kWordBytes - 1) / kWordBytes;
  static constexpr bool kFences = !detail::kThreadSanitizer;
  static constexpr std::memory_order kStore = kFences ? std::memory_order_relaxed : std::memory_order_release;
  static constexpr std::memory_order kLoad = kFences ? std::memory_order_relaxed : std::memory_order_acquire;

 public:
  /// Publishes a new value (writer thread only). Wait-free.
  void write(const T& value) noexcept {
    const auto* bytes = reinterpret_cast<const unsigned char*>(&value);
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);  // odd: writing
    if constexpr (kFences) std::atomic_thread_fence(std::memory_order_release);
    for (std::size_t i = 0; i < kWords; ++i) {
      std::uint64_t w = 0;
      std::memcpy(&w, bytes + i * kWordBytes, std::min(kWordBytes, sizeof(T) - i * kWordBytes));
      words_[i].store(w, kStore);
    }
    seq_.store(s + 2, std::memory_order_release);  // even: complete
  }

  /// Copies the newest complete value into out if it is newer than
  /// *last_version (reader thread only). Returns true when out was updated;
  /// out is untouched otherwise. Gives up after a few torn reads (writer busy)
  /// and returns false.
  bool read_newer(T& out, std::uint64_t* last_version) const noexcept {
    for (int attempt = 0; attempt < 8; ++attempt) {
      const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
      if (s1 & 1u) continue;
      if (last_version && s1 == *last_version) return false;
      if (s1 == 0) return false;  // never written
      std::uint64_t tmp[kWords];
      for (std::size_t i = 0; i < kWords; ++i) tmp[i] = words_[i].load(kLoad);
      if constexpr (kFences) std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s1) {
        std::memcpy(&out, tmp, sizeof(T));
        if (last_version) *last_version = s1;
        return true;
      }
    }
    return false;
  }

  /// Twice the number of completed writes (odd while one is under way).
  std::uint64_t version() const noexcept { return seq_.load(std::memory_order_acquire); }

 private:
  alignas(64) std::atomic<std::uint64_t> seq_{0};
  alignas(64) std::atomic<std::uint64_t> words_[kWords]{};
};

/// Bounded single-producer single-consumer ring of trivially copyable T:
/// the real-time side pushes without blocking (a full ring drops and counts),
/// the other side pops at leisure. A slot is written before the release store
/// of head_ that publishes it, and read before the release store of tail_ that
/// frees it, so the plain buf_ accesses never race.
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
