// peic_lcm_fault_proxy: sits between the plant and the controller, each on an
// LCM URL of its own, and forwards the state (plant -> controller) and the
// command (controller -> plant), dropping, delaying, duplicating, reordering
// or corrupting messages with given probabilities. For robustness tests of the
// controller's and the plant's reactions; never between a real robot and its
// controller.
#include <lcm/lcm-cpp.hpp>
#include <poll.h>

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/summary_json.hpp"
#include "peic/rt/periodic_clock.hpp"

namespace {
const char* kUsage =
    "usage: peic_lcm_fault_proxy --plant-url URL --controller-url URL [options]\n"
    "Forwards STATE from the plant's URL to the controller's and COMMAND back,\n"
    "applying to each message, independently and with the given probabilities,\n"
    "the faults below. Runs until SIGINT/SIGTERM.";
const char* kFooter = "Exit status: 0 done, 1 LCM or file error, 2 usage.";

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Faults {
  double drop = 0, duplicate = 0, reorder = 0, flip = 0, delay_p = 0;
  std::int64_t delay_ns = 0;
  std::int64_t after_ns = 0;   // faults apply from this long after the link's first message ...
  std::int64_t until_ns = -1;  // ... until this long after it (-1: to the end)
};

struct Counts {
  long received = 0, forwarded = 0, dropped = 0, duplicated = 0, reordered = 0, flipped = 0, delayed = 0;
};

struct Pending {
  std::int64_t release_ns;
  std::vector<std::uint8_t> bytes;
};

/// One direction: messages from `in` on `channel`, republished on `out`.
class Link {
 public:
  Link(lcm::LCM& in, lcm::LCM& out, std::string channel, const Faults& f, std::mt19937_64& rng)
      : out_(out), channel_(std::move(channel)), f_(f), rng_(rng) {
    // C API with a plain function: see src/lcm/transport.cpp (GCC's vptr sanitizer).
    lcm_subscribe(in.getUnderlyingLCM(), channel_.c_str(), &Link::dispatch, this);
  }

  static void dispatch(const lcm_recv_buf_t* rb, const char*, void* self) {
    static_cast<Link*>(self)->on_message(rb->data, rb->data_size);
  }

  void on_message(const void* data, std::uint32_t size) {
    ++c_.received;
    const auto* p = static_cast<const std::uint8_t*>(data);
    std::vector<std::uint8_t> bytes(p, p + size);
    const std::int64_t now = peic::rt::monotonic_ns();
    if (first_ns_ < 0) first_ns_ = now;
    const std::int64_t since = now - first_ns_;
    if (since < f_.after_ns || (f_.until_ns >= 0 && since >= f_.until_ns)) {  // outside the faults' window: as it came
      queue_.push_back({now, std::move(bytes)});
      return;
    }
    // The window's first message, on the sender's clock: every peic type has utime first
    // (int64, big-endian, after the 8-byte fingerprint).
    if (window_first_utime_ < 0 && size >= 16) {
      std::int64_t u = 0;
      for (int i = 8; i < 16; ++i) u = static_cast<std::int64_t>((static_cast<std::uint64_t>(u) << 8) | bytes[i]);
      window_first_utime_ = u;
    }
    if (chance(f_.drop)) {
      ++c_.dropped;
      return;
    }
    if (chance(f_.flip) && !bytes.empty()) {
      ++c_.flipped;
      const int bits = 1 + static_cast<int>(rng_() % 4);
      for (int i = 0; i < bits; ++i) bytes[rng_() % bytes.size()] ^= static_cast<std::uint8_t>(1u << (rng_() % 8));
    }
    std::int64_t release = now;
    if (f_.delay_ns > 0 && chance(f_.delay_p)) {
      ++c_.delayed;
      release += f_.delay_ns;
    }
    const int copies = chance(f_.duplicate) ? 2 : 1;
    if (copies == 2) ++c_.duplicated;
    if (!held_ && chance(f_.reorder)) {
      ++c_.reordered;
      held_ = true;
      held_msg_ = {release + 50'000'000, bytes};  // sent after the next message, or after 50 ms
      return;
    }
    for (int i = 0; i < copies; ++i) queue_.push_back({release, bytes});
    if (held_) {  // the held-back message goes out right after this one
      queue_.push_back({release, std::move(held_msg_.bytes)});
      held_ = false;
    }
  }

  /// Sends what is due; returns the time of the next pending message (or -1).
  std::int64_t flush(std::int64_t now) {
    if (held_ && now >= held_msg_.release_ns) {
      queue_.push_back({now, std::move(held_msg_.bytes)});
      held_ = false;
    }
    std::int64_t next = -1;
    for (auto it = queue_.begin(); it != queue_.end();) {
      if (it->release_ns <= now) {
        out_.publish(channel_, it->bytes.data(), static_cast<unsigned>(it->bytes.size()));
        ++c_.forwarded;
        it = queue_.erase(it);
      } else {
        if (next < 0 || it->release_ns < next) next = it->release_ns;
        ++it;
      }
    }
    if (held_ && (next < 0 || held_msg_.release_ns < next)) next = held_msg_.release_ns;
    return next;
  }

  const Counts& counts() const { return c_; }
  /// utime of the first message the faults applied to (-1: none yet).
  std::int64_t window_first_utime() const { return window_first_utime_; }
  const std::string& channel() const { return channel_; }

 private:
  bool chance(double p) { return p > 0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < p; }

  lcm::LCM& out_;
  std::string channel_;
  Faults f_;
  std::mt19937_64& rng_;
  Counts c_;
  std::deque<Pending> queue_;  // release times are nondecreasing except for delayed ones: scanned
  bool held_ = false;
  Pending held_msg_;
  std::int64_t first_ns_ = -1;
  std::int64_t window_first_utime_ = -1;
};

peic::cli::Json counts_json(const Link& l) {
  const Counts& c = l.counts();
  return {{"channel", l.channel()}, {"received", c.received}, {"forwarded", c.forwarded}, {"dropped", c.dropped},
          {"duplicated", c.duplicated}, {"reordered", c.reordered}, {"flipped", c.flipped}, {"delayed", c.delayed},
          {"window_first_utime", l.window_first_utime() >= 0 ? peic::cli::Json(l.window_first_utime()) : peic::cli::Json()}};
}

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_lcm_fault_proxy", kUsage, kFooter);
  std::string plant_url, ctl_url, direction = "both", state_ch = "PEIC_STATE", command_ch = "PEIC_COMMAND";
  std::string summary, ready_file;
  Faults f;
  double delay_ms = 0.0;
  long seed = 1;
  app.add_option("--plant-url", plant_url, "the plant's LCM URL")->required()->option_text("URL");
  app.add_option("--controller-url", ctl_url, "the controller's LCM URL")->required()->option_text("URL");
  const auto p01 = peic::cli::in_range(0.0, 1.0);
  app.add_option("--drop", f.drop, "drop it")->option_text("P")->check(p01);
  app.add_option("--duplicate", f.duplicate, "send it twice")->option_text("P")->check(p01);
  app.add_option("--reorder", f.reorder, "hold it back and send it after the next one (or after 50 ms)")
      ->option_text("P")
      ->check(p01);
  app.add_option("--flip", f.flip, "flip 1 to 4 random bits anywhere in it")->option_text("P")->check(p01);
  app.add_option("--delay-ms", delay_ms, "delay it by MS (default 0) ...")
      ->option_text("MS")
      ->check(peic::cli::in_range(0.0, 10'000.0));
  CLI::Option* delay_p = app.add_option("--delay-p", f.delay_p, "... with this probability (default 1 when --delay-ms is given)")
                             ->option_text("P")
                             ->check(p01);
  double after_s = 0.0;
  app.add_option("--after-s", after_s,
                 "faults begin S seconds after a direction's first message (default 0: at once);\n"
                 "a delay that begins mid-run leaves a gap the controller sees as a stale state")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  double until_s = -1.0;
  app.add_option("--until-s", until_s,
                 "faults end S seconds after a direction's first message (default: never), e.g. so that\n"
                 "a run's end-of-run states are measured apart from the faults")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  app.add_option("--direction", direction, "both | state | command: where the faults apply (default both)")
      ->option_text("D")
      ->check(peic::cli::one_of({"both", "state", "command"}));
  app.add_option("--state-channel", state_ch, "(default PEIC_STATE)")->option_text("NAME");
  app.add_option("--command-channel", command_ch, "(default PEIC_COMMAND)")->option_text("NAME");
  app.add_option("--seed", seed, "random seed (default 1)")->option_text("N");
  app.add_option("--summary", summary, "JSON with the counts per direction, written at exit")->option_text("FILE");
  app.add_option("--ready-file", ready_file,
                 "once subscribed on both URLs, write FILE (FILE.tmp renamed):\n"
                 "{\"program\": \"peic_lcm_fault_proxy\", \"pid\": PID}")
      ->option_text("FILE");
  app.parse_or_exit(argc, argv);
  if (plant_url == ctl_url) app.fail("--plant-url and --controller-url must differ");
  f.delay_ns = static_cast<std::int64_t>(delay_ms * 1e6);
  f.after_ns = static_cast<std::int64_t>(after_s * 1e9);
  f.until_ns = until_s < 0 ? -1 : static_cast<std::int64_t>(until_s * 1e9);
  if (until_s >= 0 && until_s <= after_s) app.fail("--until-s must be later than --after-s");
  if (delay_p->count() == 0) f.delay_p = delay_ms > 0 ? 1.0 : 0.0;
  const Faults none;

  lcm::LCM plant(plant_url), ctl(ctl_url);
  if (!plant.good() || !ctl.good()) {
    std::fprintf(stderr, "peic_lcm_fault_proxy: LCM could not start (scripts/lcm-loopback)\n");
    return 1;
  }
  std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
  Link state(plant, ctl, state_ch, direction != "command" ? f : none, rng);
  Link command(ctl, plant, command_ch, direction != "state" ? f : none, rng);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (!ready_file.empty()) {
    try {
      peic::cli::write_ready_file(ready_file, "peic_lcm_fault_proxy");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "peic_lcm_fault_proxy: %s\n", e.what());
      return 1;
    }
  }

  pollfd fds[2] = {{plant.getFileno(), POLLIN, 0}, {ctl.getFileno(), POLLIN, 0}};
  while (!g_stop) {
    const std::int64_t now = peic::rt::monotonic_ns();
    const std::int64_t a = state.flush(now), b = command.flush(now);
    std::int64_t next = a < 0 ? b : (b < 0 ? a : std::min(a, b));
    int timeout_ms = 20;
    if (next >= 0) timeout_ms = static_cast<int>(std::max<std::int64_t>(0, (next - now + 999'999) / 1'000'000));
    if (poll(fds, 2, std::min(timeout_ms, 20)) > 0) {
      if (fds[0].revents & POLLIN) plant.handle();
      if (fds[1].revents & POLLIN) ctl.handle();
    }
  }
  if (!summary.empty()) {
    try {
      peic::cli::write_json_file(summary, {{"state", counts_json(state)}, {"command", counts_json(command)}});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "peic_lcm_fault_proxy: %s\n", e.what());
      return 1;
    }
  }
  if (peic::cli::verbosity() >= 1)
    std::fprintf(stderr, "peic_lcm_fault_proxy: state %ld in, %ld out; command %ld in, %ld out\n",
               state.counts().received, state.counts().forwarded, command.counts().received,
               command.counts().forwarded);
  return 0;
}
