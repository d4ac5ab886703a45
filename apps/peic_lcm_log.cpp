// peic_lcm_log: decodes an LCM log (lcm-logger's file) with peic's generated
// types and prints one CSV row per event, or a per-channel summary.
#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <map>
#include <string>

#include "common/cli.hpp"
#include "peic/lcm/codec.hpp"

namespace {

const char* kUsage =
    "usage: peic_lcm_log LOGFILE [--summary] [--channel NAME]\n"
    "Decodes an LCM log of peic traffic with the generated types.\n"
    "  (default)       CSV: log_us,channel,type,status,utime,sequence,mode_or_status,sender_us,values...\n"
    "                  (sender_us: a command's controller_utime, the controller's monotonic clock)\n"
    "                  type is state|command|status|unknown; status is the decoder's verdict;\n"
    "                  values (a state's positions, a command's inputs, a status's step_us) at\n"
    "                  full precision (%.17g: each parses back to the same double)";
const char* kFooter = "Exit status: 0 ok, 1 the log cannot be read, 2 usage.";

struct Count {
  long events = 0, ok = 0, bad = 0;
  std::map<std::string, long> types;
};

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_lcm_log", kUsage, kFooter);
  std::string path, only;
  bool summary = false;
  app.add_option("LOGFILE", path, "the log (lcm-logger's file)")->required();
  app.add_flag("--summary", summary, "one line per channel: events, decoded, malformed, by type");
  app.add_option("--channel", only, "only this channel")->option_text("NAME");
  app.parse_or_exit(argc, argv);
  lcm::LogFile log(path, "r");
  if (!log.good()) {
    std::fprintf(stderr, "peic_lcm_log: %s: cannot open as an LCM log\n", path.c_str());
    return 1;
  }
  std::map<std::string, Count> counts;
  if (!summary) std::printf("log_us,channel,type,status,utime,sequence,mode_or_status,sender_us,values\n");
  peic::lcmt_robot_state st;
  peic::lcmt_robot_command cmd;
  peic::lcmt_controller_status tel;
  for (const lcm::LogEvent* ev = log.readNextEvent(); ev != nullptr; ev = log.readNextEvent()) {
    if (!only.empty() && ev->channel != only) continue;
    Count& c = counts[ev->channel];
    ++c.events;
    // Each peic type has its own fingerprint: try them in turn.
    std::string type = "unknown";
    peic::lcm::DecodeStatus s = peic::lcm::DecodeStatus::kMalformed;
    char line[2048] = "";
    if ((s = peic::lcm::decode_state(ev->data, ev->datalen, st)) != peic::lcm::DecodeStatus::kMalformed) {
      type = "state";
      int len = std::snprintf(line, sizeof(line), "%lld,%lld,%d,,", static_cast<long long>(st.utime),
                              static_cast<long long>(st.sequence), st.status);
      for (std::size_t i = 0; i < st.position.size() && len < 1900; ++i) len += std::snprintf(line + len, sizeof(line) - len, "%s%.17g", i ? " " : "", st.position[i]);
    } else if ((s = peic::lcm::decode_command(ev->data, ev->datalen, cmd)) != peic::lcm::DecodeStatus::kMalformed) {
      type = "command";
      int len = std::snprintf(line, sizeof(line), "%lld,%lld,%d,%lld,", static_cast<long long>(cmd.utime),
                              static_cast<long long>(cmd.sequence), cmd.mode,
                              static_cast<long long>(cmd.controller_utime));
      for (std::size_t i = 0; i < cmd.input.size() && len < 1900; ++i) len += std::snprintf(line + len, sizeof(line) - len, "%s%.17g", i ? " " : "", cmd.input[i]);
    } else if ((s = peic::lcm::decode_status(ev->data, ev->datalen, tel)) != peic::lcm::DecodeStatus::kMalformed) {
      type = "status";
      std::snprintf(line, sizeof(line), "%lld,%lld,%d,,%.17g", static_cast<long long>(tel.utime),
                    static_cast<long long>(tel.sequence), tel.safety_flags, tel.step_us);
    } else {
      std::snprintf(line, sizeof(line), ",,,,");
    }
    ++c.types[type];
    if (s == peic::lcm::DecodeStatus::kOk) ++c.ok; else ++c.bad;
    if (!summary)
      std::printf("%lld,%s,%s,%s,%s\n", static_cast<long long>(ev->timestamp), ev->channel.c_str(), type.c_str(),
                  s == peic::lcm::DecodeStatus::kOk ? "ok" : "bad", line);
  }
  if (summary) {
    for (const auto& [ch, c] : counts) {
      std::printf("%s: %ld events, %ld decoded, %ld malformed or invalid;", ch.c_str(), c.events, c.ok, c.bad);
      for (const auto& [t, k] : c.types) std::printf(" %s %ld", t.c_str(), k);
      std::printf("\n");
    }
  }
  return 0;
}
