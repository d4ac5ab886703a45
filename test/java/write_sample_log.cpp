// Writes a deterministic LCM log of peic traffic with lcm::LogFile (lcm-logger's
// format), for test/java/test_java_types.py: N states, N commands and N controller
// statuses interleaved as a run logs them, with values drawn from a seeded RNG
// (signs, magnitudes from 1e-300 to 1e300, zeros, every joint count up to the
// type's MAX), a non-finite state (decodes, but invalid), truncated and
// wrong-fingerprint messages on the peic channels, and foreign traffic.
//
//   java_sample_log LOGFILE N EXPECTED_CSV   (N: messages of each type)
//
// EXPECTED_CSV: what was written, one row per event in peic_lcm_log's CSV
// (log_us,channel,type,verdict,utime,sequence,mode_or_status,sender_us,values at
// %.17g), so a decoder is checked against the messages themselves.
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "peic/lcmt_controller_status.hpp"
#include "peic/lcmt_robot_command.hpp"
#include "peic/lcmt_robot_state.hpp"

namespace {

using Bytes = std::vector<std::uint8_t>;

template <class Msg>
Bytes encode(const Msg& m) {
  Bytes b(static_cast<std::size_t>(m.getEncodedSize()));
  if (m.encode(b.data(), 0, static_cast<int>(b.size())) != static_cast<int>(b.size())) std::abort();
  return b;
}

class Values {
 public:
  explicit Values(unsigned seed) : rng_(seed) {}
  /// A finite double of any sign and magnitude, now and then exactly 0 or -0.
  double any() {
    const int kind = static_cast<int>(rng_() % 16);
    if (kind == 0) return 0.0;
    if (kind == 1) return -0.0;
    std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
    std::uniform_int_distribution<int> exponent(kind == 2 ? -300 : -6, kind == 2 ? 300 : 3);
    return mantissa(rng_) * std::pow(10.0, exponent(rng_));
  }
  std::vector<double> many(int n) {
    std::vector<double> v(static_cast<std::size_t>(n));
    for (auto& x : v) x = any();
    return v;
  }
  int count(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  std::int64_t time(std::int64_t k) { return 2500 * k + count(0, 99); }
  Bytes garbage(std::size_t n) {
    Bytes b(n);
    for (auto& x : b) x = static_cast<std::uint8_t>(rng_());
    return b;
  }

 private:
  std::mt19937_64 rng_;
};

std::string join(const std::vector<double>& v) {
  std::string s;
  char buf[40];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof(buf), "%s%.17g", i ? " " : "", v[i]);
    s += buf;
  }
  return s;
}

/// The log and, beside it, the row peic_lcm_log is to print for each event.
class Writer {
 public:
  Writer(const std::string& path, const std::string& expected)
      : log_(path, "w"), expected_(std::fopen(expected.c_str(), "w")) {}
  ~Writer() {
    if (expected_) std::fclose(expected_);
  }
  bool good() const { return log_.good() && expected_ != nullptr; }
  /// fields: type,verdict,utime,sequence,mode_or_status,sender_us,values
  bool add(const std::string& channel, const Bytes& data, const std::string& fields) {
    lcm::LogEvent ev;
    ev.eventnum = events_;
    ev.timestamp = 1700000000000000 + 1250 * events_++;
    ev.channel = channel;
    ev.datalen = static_cast<std::int32_t>(data.size());
    ev.data = const_cast<std::uint8_t*>(data.data());
    std::fprintf(expected_, "%lld,%s,%s\n", static_cast<long long>(ev.timestamp), channel.c_str(), fields.c_str());
    return log_.writeEvent(&ev) == 0;
  }
  bool add(const std::string& channel, const Bytes& data) { return add(channel, data, "unknown,bad,,,,,"); }
  bool add(const peic::lcmt_robot_state& s, bool valid = true) {
    return add("PEIC_STATE", encode(s),
               std::string("state,") + (valid ? "ok," : "bad,") + std::to_string(s.utime) + "," +
                   std::to_string(s.sequence) + "," + std::to_string(s.status) + ",," + join(s.position));
  }
  bool add(const peic::lcmt_robot_command& c) {
    return add("PEIC_COMMAND", encode(c),
               "command,ok," + std::to_string(c.utime) + "," + std::to_string(c.sequence) + "," +
                   std::to_string(c.mode) + "," + std::to_string(c.controller_utime) + "," + join(c.input));
  }
  bool add(const peic::lcmt_controller_status& t) {
    return add("PEIC_STATUS", encode(t),
               "status,ok," + std::to_string(t.utime) + "," + std::to_string(t.sequence) + "," +
                   std::to_string(t.safety_flags) + ",," + join({t.step_us}));
  }

 private:
  lcm::LogFile log_;
  std::FILE* expected_;
  std::int64_t events_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: java_sample_log LOGFILE N EXPECTED_CSV\n");
    return 2;
  }
  const int n = std::atoi(argv[2]);
  if (n < 1) {
    std::fprintf(stderr, "java_sample_log: N must be a positive integer, not '%s'\n", argv[2]);
    return 2;
  }
  Writer w(argv[1], argv[3]);
  if (!w.good()) {
    std::fprintf(stderr, "java_sample_log: cannot write %s\n", argv[1]);
    return 1;
  }
  Values r(20261218u);
  bool ok = true;
  for (int k = 0; k < n; ++k) {
    peic::lcmt_robot_state s{};
    s.utime = r.time(k);
    s.sequence = k;
    s.sender_id = r.count(1, 1 << 30);
    s.status = r.count(0, 63);
    s.num_joints = static_cast<std::int8_t>(r.count(1, peic::lcmt_robot_state::MAX_JOINTS));
    s.position = r.many(s.num_joints);
    s.velocity = r.many(s.num_joints);
    s.applied_input = r.many(s.num_joints);
    ok &= w.add(s);

    peic::lcmt_robot_command c{};
    c.utime = s.utime;
    c.sequence = k;
    c.sender_id = r.count(1, 1 << 30);
    c.mode = static_cast<std::int8_t>(r.count(0, 2));
    c.controller_utime = 1000000 + r.time(k);
    c.num_inputs = static_cast<std::int8_t>(r.count(1, peic::lcmt_robot_command::MAX_INPUTS));
    c.input = c.mode == peic::lcmt_robot_command::MODE_RUN ? r.many(c.num_inputs)
                                                           : std::vector<double>(c.num_inputs, 0.0);
    ok &= w.add(c);

    peic::lcmt_controller_status t{};
    t.utime = s.utime;
    t.sequence = k;
    t.sender_id = c.sender_id;
    t.num_coords = static_cast<std::int8_t>(r.count(2, 6));
    t.reference = r.many(t.num_coords);
    t.error = r.many(t.num_coords);
    t.error_rate = r.many(t.num_coords);
    t.num_unactuated = static_cast<std::int8_t>(r.count(1, 3));
    t.bem = r.many(t.num_unactuated);
    t.bem_residual = std::abs(r.any());
    t.bem_failures = r.count(0, 1000);
    t.num_gp_channels = static_cast<std::int8_t>(r.count(0, 6));
    t.gp_variance = r.many(t.num_gp_channels);
    t.num_inputs = static_cast<std::int8_t>(r.count(1, 3));
    t.input = r.many(t.num_inputs);
    t.saturated = r.count(0, 1);
    t.step_us = std::abs(r.any());
    t.wake_latency_us = r.any();
    t.cycles = k;
    t.deadline_misses = r.count(0, 10);
    t.safe_stops = r.count(0, 10);
    t.safety_flags = r.count(0, 255);
    ok &= w.add(t);

    if (k % 25 == 7) {  // what a run's log holds beside peic's messages, and broken ones
      ok &= w.add("OTHER_TRAFFIC", r.garbage(static_cast<std::size_t>(r.count(0, 300))));
      Bytes truncated = encode(s);
      truncated.resize(truncated.size() - static_cast<std::size_t>(r.count(1, 8)));
      ok &= w.add("PEIC_STATE", truncated);
      Bytes wrong_fingerprint = encode(c);
      wrong_fingerprint[5] ^= 0x21;
      ok &= w.add("PEIC_COMMAND", wrong_fingerprint);
    }
    if (k == n / 2) {  // a state that decodes but is invalid: both decoders still show it
      peic::lcmt_robot_state bad = s;
      bad.sequence = n + 1;
      bad.position[0] = std::numeric_limits<double>::quiet_NaN();
      ok &= w.add(bad, false);
    }
  }
  if (!ok) {
    std::fprintf(stderr, "java_sample_log: could not write %s\n", argv[1]);
    return 1;
  }
  return 0;
}
