// The lock-free hand-offs under contention: a writer thread hammers a
// LatestValue while a reader thread reads it, with payloads whose every word
// holds the write's counter, so that a torn copy (words of two writes) is seen;
// and an SpscRing pushed and popped from two threads. Quick (well under 1 s,
// also under ThreadSanitizer, scripts/test-sanitize --thread), which checks
// that no plain memory is shared without synchronization.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <thread>
#include <type_traits>

#include "peic/rt/mailbox.hpp"

namespace {

// N words of type W, all equal to the counter of the write (truncated to W).
template <class W, int N>
struct Words {
  W w[N];
};

// The writer writes 1, 2, 3, ... until the reader has had kReads new values
// (or for at most kMaxTime), the reader checks each one.
constexpr std::uint64_t kReads = 2000;
constexpr auto kMaxTime = std::chrono::milliseconds(250);

template <class Payload>
void hammer_latest_value() {
  using W = std::remove_extent_t<decltype(Payload::w)>;
  constexpr int kN = static_cast<int>(sizeof(Payload::w) / sizeof(W));
  peic::rt::LatestValue<Payload> box;
  Payload out{};
  std::uint64_t version = 0;
  ASSERT_FALSE(box.read_newer(out, &version));  // never written
  EXPECT_EQ(version, 0u);
  std::atomic<bool> stop{false};
  std::uint64_t writes = 0;  // the writer's, read after join
  std::thread writer([&] {
    Payload p;
    while (!stop.load(std::memory_order_relaxed)) {
      ++writes;
      for (int k = 0; k < kN; ++k) p.w[k] = static_cast<W>(writes);
      box.write(p);
      // A pause of varying length (0..2047 spins, up to a few µs): a writer that never pauses
      // keeps the reader out (every attempt torn, read_newer gives up), and the
      // varying phase makes the reader's copies overlap the writes at every point.
      for (volatile unsigned spin = 0; spin < (writes * 37u) % 2048u; spin = spin + 1) {
      }
    }
  });
  std::uint64_t reads = 0, not_newer = 0, last = 0;
  bool torn = false;
  auto check = [&] {  // the value just read
    // Each write adds 2 to the version: the value returned is the one of that version.
    if (version % 2 != 0 || version <= last) {
      ADD_FAILURE() << "version " << version << " after " << last;
      return false;
    }
    last = version;
    const W expected = static_cast<W>(version / 2);
    for (int k = 0; k < kN; ++k)
      if (out.w[k] != expected) {
        ADD_FAILURE() << "torn read at version " << version << ": word " << k << " is " << +out.w[k]
                      << ", expected " << +expected;
        torn = true;
        return false;
      }
    return true;
  };
  const auto until = std::chrono::steady_clock::now() + kMaxTime;
  while (reads < kReads && std::chrono::steady_clock::now() < until) {
    const std::uint64_t before = version;
    if (!box.read_newer(out, &version)) {
      if (version != before) {
        ADD_FAILURE() << "version changed without a value";
        break;
      }
      ++not_newer;
      continue;
    }
    ++reads;
    if (!check()) break;
  }
  stop.store(true, std::memory_order_relaxed);
  writer.join();
  EXPECT_FALSE(torn);
  EXPECT_GT(reads, 0u);
  // Once the writer is done, the reader gets its last value, then nothing newer.
  if (box.read_newer(out, &version)) check();
  EXPECT_EQ(version, 2 * writes) << "the reader did not get the last write";
  EXPECT_EQ(box.version(), 2 * writes);
  EXPECT_FALSE(box.read_newer(out, &version));
  std::printf("%llu writes of %zu bytes, %llu reads of a newer value, %llu without\n",
              static_cast<unsigned long long>(writes), sizeof(Payload), static_cast<unsigned long long>(reads),
              static_cast<unsigned long long>(not_newer));
}

TEST(Mailbox, LatestValueNeverTornWholeWords) {
  hammer_latest_value<Words<std::uint64_t, 40>>();  // 320 bytes, 40 words
}

TEST(Mailbox, LatestValueNeverTornPartialLastWord) {
  static_assert(sizeof(Words<std::uint32_t, 67>) % 8 != 0);
  hammer_latest_value<Words<std::uint32_t, 67>>();  // 268 bytes: 34 words, the last half used
}

TEST(Mailbox, LatestValueNeverTornSmallerThanAWord) {
  static_assert(sizeof(Words<std::uint8_t, 3>) < 8);
  hammer_latest_value<Words<std::uint8_t, 3>>();
}

TEST(Mailbox, LatestValueReaderWithoutVersion) {
  peic::rt::LatestValue<Words<std::uint64_t, 2>> box;
  Words<std::uint64_t, 2> out{{7, 7}};
  EXPECT_FALSE(box.read_newer(out, nullptr));
  EXPECT_EQ(out.w[0], 7u);  // untouched
  box.write({{1, 2}});
  box.write({{3, 4}});
  ASSERT_TRUE(box.read_newer(out, nullptr));  // no version: always the newest
  EXPECT_EQ(out.w[0], 3u);
  EXPECT_EQ(out.w[1], 4u);
  EXPECT_EQ(box.version(), 4u);
}

// Producer pushes 1..n (retrying when full), consumer pops: every value once, in order.
TEST(Mailbox, SpscRingInOrderAcrossThreads) {
  using Item = Words<std::uint64_t, 5>;
  peic::rt::SpscRing<Item, 64> ring;
  constexpr std::uint64_t kItems = 20000;
  std::uint64_t full = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kItems; ++i) {
      const Item v{{i, i, i, i, i}};
      while (!ring.push(v)) {
        ++full;
        std::this_thread::yield();
      }
    }
  });
  std::uint64_t next = 1;
  bool ok = true;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (next <= kItems && ok && std::chrono::steady_clock::now() < until) {
    Item v;
    if (!ring.pop(v)) {
      std::this_thread::yield();
      continue;
    }
    for (std::uint64_t w : v.w)
      if (w != next) {
        ADD_FAILURE() << "popped " << w << ", expected " << next;
        ok = false;
        break;
      }
    ++next;
  }
  producer.join();
  EXPECT_EQ(next, kItems + 1);
  EXPECT_EQ(ring.dropped(), full);  // every failed push counted as dropped
  Item v;
  EXPECT_FALSE(ring.pop(v));
}

}  // namespace
