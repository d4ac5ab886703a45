// LCM transport for the plant and controller processes: a node that runs
// LCM's receive loop in its own (non-real-time) thread, and listeners that
// decode, validate and filter each message and hand the newest one to the
// real-time side through a lock-free mailbox. A malformed message is dropped
// and counted; a message from another sender or with an older sequence is
// ignored and counted; a state with a non-finite reading is passed on marked
// invalid so that the controller can react (safe command) at once.
#pragma once

#include <atomic>
#include <climits>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "peic/lcm/codec.hpp"
#include "peic/rt/doorbell.hpp"
#include "peic/rt/mailbox.hpp"

namespace lcm {
class LCM;
}  // namespace lcm

namespace peic::lcm {

/// peic's default LCM URL: UDP multicast that never leaves the machine.
// 2 MB receive buffer: a descheduled receiver otherwise drops packets at
// Linux's 208 KB default (net.core.rmem_max caps it).
inline constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=2097152";
inline constexpr int kMaxJoints = 16;

/// A robot state as the real-time side reads it (trivially copyable).
struct StateSample {
  std::int64_t utime = 0;
  std::int64_t sequence = 0;
  std::int32_t sender_id = 0;
  std::int32_t status = 0;
  int num_joints = 0;
  bool valid = false;             // false: a non-finite reading (values are as received)
  std::int64_t receive_ns = 0;    // CLOCK_MONOTONIC when the message arrived
  double position[kMaxJoints] = {};
  double velocity[kMaxJoints] = {};
  double applied_input[kMaxJoints] = {};
};

/// A command as the plant reads it (trivially copyable).
struct CommandSample {
  std::int64_t utime = 0;         // echo of the answered state's utime
  std::int64_t sequence = 0;      // echo of the answered state's sequence
  std::int32_t sender_id = 0;
  int mode = 0;
  int num_inputs = 0;
  std::int64_t controller_utime = 0;
  std::int64_t receive_ns = 0;
  double input[kMaxJoints] = {};
};

/// Counters of what a listener did with the messages it got.
struct ListenerCounters {
  std::atomic<std::uint64_t> accepted{0};
  std::atomic<std::uint64_t> malformed{0};       // undecodable or wrong dimensions: dropped
  std::atomic<std::uint64_t> non_finite{0};      // states: passed on as invalid; commands: dropped
  std::atomic<std::uint64_t> other_sender{0};    // ignored
  std::atomic<std::uint64_t> out_of_order{0};    // older, repeated or implausibly far sequence: ignored
  std::atomic<std::uint64_t> resyncs{0};         // the stream taken up again after a sequence break (SequenceGate)
};

/// The sequence check of one stream. Accepts a sequence after the last accepted
/// one (or equal to it, where repeats are allowed) by at most max_jump; ignores
/// the rest. A corrupted sequence (a flipped bit) or a restarted sender cannot
/// lock the receiver out: `resync` consecutive ignored messages that continue
/// one another (each after the previous, within max_jump) are taken as the
/// stream. Real-time safe.
class SequenceGate {
 public:
  explicit SequenceGate(bool allow_repeat, std::int64_t max_jump = 1000, int resync = 3) noexcept
      : allow_repeat_(allow_repeat), max_jump_(max_jump), resync_(resync) {}
  /// true: accept (and *resynced tells whether this took up a new stream).
  bool accept(std::int64_t seq, bool* resynced = nullptr) noexcept {
    if (resynced) *resynced = false;
    const bool after = seq > last_ || (allow_repeat_ && seq == last_);
    if (last_ == kNone || (after && seq - last_ <= max_jump_)) {
      last_ = seq;
      run_ = 0;
      return true;
    }
    run_ = (run_ > 0 && seq > rejected_ && seq - rejected_ <= max_jump_) ? run_ + 1 : 1;
    rejected_ = seq;
    if (run_ < resync_) return false;
    last_ = seq;
    run_ = 0;
    if (resynced) *resynced = true;
    return true;
  }

 private:
  static constexpr std::int64_t kNone = INT64_MIN;
  bool allow_repeat_;
  std::int64_t max_jump_;
  int resync_;
  std::int64_t last_ = kNone, rejected_ = 0;
  int run_ = 0;
};

/// Owns an LCM instance and the thread that receives for it.
class Node {
 public:
  /// Throws peic::Error if LCM cannot start on url (with the loopback fix in the message).
  explicit Node(const std::string& url = kDefaultUrl);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  ::lcm::LCM& lcm() { return *lcm_; }
  /// Starts the receive thread (after subscribing).
  void start();
  /// Stops and joins the receive thread.
  void stop();

  /// Publishes raw bytes (for tests that inject garbage). Returns 0 on success.
  int publish_raw(const std::string& channel, const void* data, int size);

 private:
  std::unique_ptr<::lcm::LCM> lcm_;
  std::thread thread_;
  std::atomic<bool> running_{false};
};

/// Stops a node's receive thread when it goes out of scope (declared after the listeners,
/// it runs before they are destroyed, also when an exception unwinds).
class StopGuard {
 public:
  explicit StopGuard(Node& node) noexcept : node_(node) {}
  ~StopGuard() { node_.stop(); }
  StopGuard(const StopGuard&) = delete;
  StopGuard& operator=(const StopGuard&) = delete;

 private:
  Node& node_;
};

/// Subscribes to robot states; keeps only the newest. A listener must outlive
/// its node's receive thread (call Node::stop() first, or destroy the node first).
class StateListener {
 public:
  /// sender_id < 0 accepts any sender; expected_joints < 0 any count.
  StateListener(Node& node, const std::string& channel, int expected_joints, std::int32_t sender_id = -1);
  /// Newest sample newer than *version (real-time safe: no lock, no allocation).
  bool read_newer(StateSample& out, std::uint64_t* version) const noexcept { return box_.read_newer(out, version); }
  /// The same, waiting for one until until_ns (CLOCK_MONOTONIC) when none is there: woken
  /// by the receive thread as the sample lands (no lock, no allocation; a futex wait).
  bool wait_newer(StateSample& out, std::uint64_t* version, std::int64_t until_ns) noexcept;
  const ListenerCounters& counters() const noexcept { return counters_; }
  /// Decodes, validates and filters one received message (LCM's receive thread).
  void on_message(const void* data, int size);

 private:
  int expected_joints_;
  std::int32_t sender_id_;
  SequenceGate sequence_{false};
  lcmt_robot_state msg_;
  rt::LatestValue<StateSample> box_;
  rt::Doorbell arrived_;
  ListenerCounters counters_;
};

/// Subscribes to commands; keeps only the newest. Outlives the node's receive thread.
class CommandListener {
 public:
  CommandListener(Node& node, const std::string& channel, int expected_inputs, std::int32_t sender_id = -1);
  bool read_newer(CommandSample& out, std::uint64_t* version) const noexcept { return box_.read_newer(out, version); }
  const ListenerCounters& counters() const noexcept { return counters_; }
  /// Decodes, validates and filters one received message (LCM's receive thread).
  void on_message(const void* data, int size);

 private:
  int expected_inputs_;
  std::int32_t sender_id_;
  SequenceGate sequence_{true};  // commands echo the state's sequence: a re-sent answer repeats it
  lcmt_robot_command msg_;
  rt::LatestValue<CommandSample> box_;
  ListenerCounters counters_;
};

}  // namespace peic::lcm
