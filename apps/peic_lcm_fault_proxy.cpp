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
#include "peic/rt/periodic_clock.hpp"

namespace {
const char* kUsage =
    "usage: peic_lcm_fault_proxy --plant-url URL --controller-url URL [options]\n"
    "Forwards STATE from the plant's URL to the controller's and COMMAND back,\n"
    "applying to each message, independently and with the given probabilities:\n"
    "  --drop P          drop it\n"
    "  --duplicate P     send it twice\n"
    "  --reorder P       hold it back and send it after the next one (or after 50 ms)\n"
    "  --flip P          flip 1 to 4 random bits anywhere in it\n"
    "  --delay-ms MS     delay it by MS (default 0) ...\n"
    "  --delay-p P       ... with this probability (default 1 when --delay-ms is given)\n"
    "  --direction D     both | state | command: where the faults apply (default both)\n"
    "  --state-channel NAME    (default PEIC_STATE)\n"
    "  --command-channel NAME  (default PEIC_COMMAND)\n"
    "  --seed N          random seed (default 1)\n"
    "  --summary FILE    JSON with the counts per direction, written at exit\n"
    "Runs until SIGINT/SIGTERM. Exit status: 0 done, 1 LCM or file error, 2 usage.\n";

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Faults {
  double drop = 0, duplicate = 0, reorder = 0, flip = 0, delay_p = 0;
  std::int64_t delay_ns = 0;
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
    if (chance(f_.drop)) {
      ++c_.dropped;
      return;
    }
    if (chance(f_.flip) && !bytes.empty()) {
      ++c_.flipped;
      const int bits = 1 + static_cast<int>(rng_() % 4);
      for (int i = 0; i < bits; ++i) bytes[rng_() % bytes.size()] ^= static_cast<std::uint8_t>(1u << (rng_() % 8));
    }
    std::int64_t release = peic::rt::monotonic_ns();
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
};

void write_counts(std::FILE* f, const char* name, const Link& l, bool last) {
  const Counts& c = l.counts();
  std::fprintf(f,
               "  \"%s\": {\"channel\": \"%s\", \"received\": %ld, \"forwarded\": %ld, \"dropped\": %ld, "
               "\"duplicated\": %ld, \"reordered\": %ld, \"flipped\": %ld, \"delayed\": %ld}%s\n",
               name, l.channel().c_str(), c.received, c.forwarded, c.dropped, c.duplicated, c.reordered, c.flipped,
               c.delayed, last ? "" : ",");
}

}  // namespace

int main(int argc, char** argv) {
  peic::cli::Args args(argc, argv, kUsage);
  args.allow({"plant-url", "controller-url", "drop", "duplicate", "reorder", "flip", "delay-ms", "delay-p",
              "direction", "state-channel", "command-channel", "seed", "summary"});
  const std::string plant_url = args.required("plant-url"), ctl_url = args.required("controller-url");
  if (plant_url == ctl_url) args.fail("--plant-url and --controller-url must differ");
  Faults f;
  f.drop = args.num("drop", 0.0);
  f.duplicate = args.num("duplicate", 0.0);
  f.reorder = args.num("reorder", 0.0);
  f.flip = args.num("flip", 0.0);
  const double delay_ms = args.num("delay-ms", 0.0);
  f.delay_ns = static_cast<std::int64_t>(delay_ms * 1e6);
  f.delay_p = args.num("delay-p", delay_ms > 0 ? 1.0 : 0.0);
  for (double p : {f.drop, f.duplicate, f.reorder, f.flip, f.delay_p})
    if (!(p >= 0.0 && p <= 1.0)) args.fail("probabilities must be in [0, 1]");
  if (!(delay_ms >= 0.0 && delay_ms <= 10'000.0)) args.fail("--delay-ms must be in [0, 10000]");
  const std::string direction = args.str("direction", "both");
  if (direction != "both" && direction != "state" && direction != "command")
    args.fail("--direction must be both, state or command");
  const Faults none;

  lcm::LCM plant(plant_url), ctl(ctl_url);
  if (!plant.good() || !ctl.good()) {
    std::fprintf(stderr, "peic_lcm_fault_proxy: LCM could not start (scripts/lcm-loopback)\n");
    return 1;
  }
  std::mt19937_64 rng(static_cast<std::uint64_t>(args.integer("seed", 1)));
  Link state(plant, ctl, args.str("state-channel", "PEIC_STATE"), direction != "command" ? f : none, rng);
  Link command(ctl, plant, args.str("command-channel", "PEIC_COMMAND"), direction != "state" ? f : none, rng);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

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
  const std::string summary = args.str("summary");
  if (!summary.empty()) {
    std::FILE* out = std::fopen(summary.c_str(), "w");
    if (!out) {
      std::fprintf(stderr, "peic_lcm_fault_proxy: cannot write %s\n", summary.c_str());
      return 1;
    }
    std::fprintf(out, "{\n");
    write_counts(out, "state", state, false);
    write_counts(out, "command", command, true);
    std::fprintf(out, "}\n");
    std::fclose(out);
  }
  std::fprintf(stderr, "peic_lcm_fault_proxy: state %ld in, %ld out; command %ld in, %ld out\n",
               state.counts().received, state.counts().forwarded, command.counts().received,
               command.counts().forwarded);
  return 0;
}
