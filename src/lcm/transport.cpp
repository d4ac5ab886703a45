#include "peic/lcm/transport.hpp"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>

#include "peic/core/error.hpp"
#include "peic/rt/periodic_clock.hpp"

namespace peic::lcm {

namespace {
// Listeners subscribe through LCM's C API with a plain function. LCM's C++
// member-function subscribe dispatches through a pointer-to-member call that
// GCC 12.2 compiles wrongly under -fsanitize=vptr (the handler gets this ==
// nullptr; clang 14 and GCC without vptr are correct), which broke the
// sanitizer build (docs/testing.md).
template <class Listener>
void dispatch(const lcm_recv_buf_t* rbuf, const char*, void* listener) {
  static_cast<Listener*>(listener)->on_message(rbuf->data, static_cast<int>(rbuf->data_size));
}

template <class Listener>
void subscribe(Node& node, const std::string& channel, Listener* listener) {
  if (!lcm_subscribe(node.lcm().getUnderlyingLCM(), channel.c_str(), &dispatch<Listener>, listener))
    throw Error("LCM could not subscribe to channel '" + channel + "'");
}
/// The sequence check of a listener, counted: false (ignore) counts out_of_order.
bool admit(SequenceGate& gate, std::int64_t sequence, ListenerCounters& counters) noexcept {
  bool resynced = false;
  if (!gate.accept(sequence, &resynced)) {
    counters.out_of_order.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  if (resynced) counters.resyncs.fetch_add(1, std::memory_order_relaxed);
  return true;
}
}  // namespace

Node::Node(const std::string& url) : lcm_(std::make_unique<::lcm::LCM>(url)) {
  if (!lcm_->good())
    throw Error("LCM could not start on '" + url +
                "'. If multicast has no route, run as root: ip link set lo multicast on; "
                "ip route add 224.0.0.0/4 dev lo (scripts/lcm-loopback)");
}

Node::~Node() { stop(); }

void Node::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] {
    while (running_.load(std::memory_order_relaxed)) lcm_->handleTimeout(20);
  });
}

void Node::stop() {
  if (!running_.exchange(false)) return;
  if (thread_.joinable()) thread_.join();
}

int Node::publish_raw(const std::string& channel, const void* data, int size) {
  return lcm_->publish(channel, data, static_cast<unsigned int>(size));
}

StateListener::StateListener(Node& node, const std::string& channel, int expected_joints, std::int32_t sender_id)
    : expected_joints_(expected_joints), sender_id_(sender_id) {
  subscribe(node, channel, this);
}

void StateListener::on_message(const void* data, int size) {
  const std::int64_t now = rt::monotonic_ns();
  const DecodeStatus s = decode_state(data, size, msg_, expected_joints_);
  if (s == DecodeStatus::kMalformed || s == DecodeStatus::kBadDimension) {
    counters_.malformed.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (sender_id_ >= 0 && msg_.sender_id != sender_id_) {
    counters_.other_sender.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (!admit(sequence_, msg_.sequence, counters_)) return;
  StateSample out;
  out.utime = msg_.utime;
  out.sequence = msg_.sequence;
  out.sender_id = msg_.sender_id;
  out.status = msg_.status;
  out.num_joints = msg_.num_joints;
  out.valid = (s == DecodeStatus::kOk);
  out.receive_ns = now;
  std::copy(msg_.position.begin(), msg_.position.end(), out.position);
  std::copy(msg_.velocity.begin(), msg_.velocity.end(), out.velocity);
  std::copy(msg_.applied_input.begin(), msg_.applied_input.end(), out.applied_input);
  if (out.valid) {
    counters_.accepted.fetch_add(1, std::memory_order_relaxed);
  } else {
    counters_.non_finite.fetch_add(1, std::memory_order_relaxed);
  }
  box_.write(out);
  arrived_.ring();
}

bool StateListener::wait_newer(StateSample& out, std::uint64_t* version, std::int64_t until_ns) noexcept {
  const std::uint32_t seen = arrived_.rings();  // before looking: a sample landing after this rings
  if (box_.read_newer(out, version)) return true;
  if (until_ns <= rt::monotonic_ns()) return false;
  arrived_.wait(seen, until_ns);
  return box_.read_newer(out, version);
}

CommandListener::CommandListener(Node& node, const std::string& channel, int expected_inputs, std::int32_t sender_id)
    : expected_inputs_(expected_inputs), sender_id_(sender_id) {
  subscribe(node, channel, this);
}

void CommandListener::on_message(const void* data, int size) {
  const std::int64_t now = rt::monotonic_ns();
  const DecodeStatus s = decode_command(data, size, msg_, expected_inputs_);
  if (s == DecodeStatus::kNonFinite) {
    counters_.non_finite.fetch_add(1, std::memory_order_relaxed);  // never applied
    return;
  }
  if (s != DecodeStatus::kOk) {
    counters_.malformed.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (sender_id_ >= 0 && msg_.sender_id != sender_id_) {
    counters_.other_sender.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  // Commands echo the state's sequence; a repeat of the last answered state
  // (e.g. a safe command re-sent) is allowed, an older one is not.
  if (!admit(sequence_, msg_.sequence, counters_)) return;
  CommandSample out;
  out.utime = msg_.utime;
  out.sequence = msg_.sequence;
  out.sender_id = msg_.sender_id;
  out.mode = msg_.mode;
  out.num_inputs = msg_.num_inputs;
  out.controller_utime = msg_.controller_utime;
  out.receive_ns = now;
  std::copy(msg_.input.begin(), msg_.input.end(), out.input);
  counters_.accepted.fetch_add(1, std::memory_order_relaxed);
  box_.write(out);
}

}  // namespace peic::lcm
