// peic_lcm_log decodes an LCM log deterministically: a log written here with
// lcm::LogFile (as lcm-logger writes it) holding exactly N messages of each
// peic type on its channel, K corrupted ones on the peic channels (truncated,
// garbage bytes, wrong fingerprint, a non-finite state) and F foreign ones
// (another channel, arbitrary bytes) gives exactly those counts in
// `peic_lcm_log FILE --summary`. Each test writes into a fresh directory of
// its own (ctest runs the cases as parallel processes).
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <ostream>
#include <random>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

#include "peic/lcmt_controller_status.hpp"
#include "peic/lcmt_robot_command.hpp"
#include "peic/lcmt_robot_state.hpp"

#ifndef PEIC_LCM_LOG_EXE  // the program's path, from test/lcm/extra.cmake when peic_lcm_log is built
#define PEIC_LCM_LOG_EXE ""
#endif

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

constexpr int kN = 7;  // valid messages of each type

class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string tmpl = (fs::path(::testing::TempDir()) / ("peic_log_decode_" + std::string(info->name()) + "_" +
                                                          std::to_string(::getpid()) + "_XXXXXX"))
                           .string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed for " + tmpl);
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

template <class Msg>
Bytes encode(const Msg& m) {
  Bytes b(static_cast<std::size_t>(m.getEncodedSize()));
  EXPECT_EQ(m.encode(b.data(), 0, static_cast<int>(b.size())), static_cast<int>(b.size()));
  return b;
}

peic::lcmt_robot_state state(int k) {
  peic::lcmt_robot_state m{};
  m.utime = 2500 * k;
  m.sequence = k;
  m.sender_id = 1;
  m.num_joints = 3;
  m.position = {0.1 * k, -0.2, 0.3};
  m.velocity = {0.0, 1.0, -1.0};
  m.applied_input = {0.5, 0.0, 0.0};
  return m;
}

peic::lcmt_robot_command command(int k) {
  peic::lcmt_robot_command m{};
  m.utime = 2500 * k;
  m.sequence = k;
  m.sender_id = 2;
  m.mode = peic::lcmt_robot_command::MODE_RUN;
  m.controller_utime = 1000000 + k;
  m.num_inputs = 1;
  m.input = {0.01 * k};
  return m;
}

peic::lcmt_controller_status status(int k) {
  peic::lcmt_controller_status m{};
  m.utime = 2500 * k;
  m.sequence = k;
  m.sender_id = 2;
  m.num_coords = 2;
  m.reference = {0.0, 0.1};
  m.error = {0.01, -0.02};
  m.error_rate = {0.0, 0.0};
  m.num_unactuated = 1;
  m.bem = {0.1};
  m.bem_residual = 1e-9;
  m.num_gp_channels = 1;
  m.gp_variance = {std::numeric_limits<double>::quiet_NaN()};  // telemetry's "not available": still decoded
  m.num_inputs = 1;
  m.input = {0.2};
  m.step_us = 12.5;
  m.cycles = k;
  return m;
}

Bytes garbage(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  Bytes b(n);
  for (auto& x : b) x = static_cast<std::uint8_t>(rng());
  return b;
}

Bytes truncated(Bytes b, std::size_t drop) {
  b.resize(b.size() - drop);
  return b;
}

Bytes wrong_fingerprint(Bytes b) {
  b[3] ^= 0x5a;  // the first 8 bytes are the type's fingerprint
  return b;
}

class LogWriter {
 public:
  explicit LogWriter(const fs::path& path) : log_(path.string(), "w") {}
  bool good() const { return log_.good(); }
  void add(const std::string& channel, Bytes data) {
    lcm::LogEvent ev;
    ev.eventnum = 0;  // set by LCM
    ev.timestamp = 1700000000000000 + 2500 * events_++;
    ev.channel = channel;
    ev.datalen = static_cast<std::int32_t>(data.size());
    ev.data = data.data();
    ASSERT_EQ(log_.writeEvent(&ev), 0);
  }

 private:
  lcm::LogFile log_;
  std::int64_t events_ = 0;
};

struct ProgramRun {
  int exit_code = -1;
  std::string out;
};

ProgramRun run_peic_lcm_log(const std::string& args) {
  ProgramRun r;
  if (std::string(PEIC_LCM_LOG_EXE).empty()) {
    ADD_FAILURE() << "peic_lcm_log is not built (test/lcm/extra.cmake)";
    return r;
  }
  const std::string cmd = std::string("'") + PEIC_LCM_LOG_EXE + "' " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) r.out.append(buf, n);
  const int st = ::pclose(p);
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// One summary line: "CHANNEL: E events, D decoded, M malformed or invalid; TYPE K ...".
struct Summary {
  long events = -1, decoded = -1, malformed = -1;
  std::map<std::string, long> types;
  bool operator==(const Summary& o) const {
    return events == o.events && decoded == o.decoded && malformed == o.malformed && types == o.types;
  }
};

std::ostream& operator<<(std::ostream& os, const Summary& s) {
  os << s.events << " events, " << s.decoded << " decoded, " << s.malformed << " malformed;";
  for (const auto& [t, k] : s.types) os << " " << t << " " << k;
  return os;
}

std::map<std::string, Summary> parse_summary(const std::string& out) {
  static const std::regex line_re(R"(^([^:\s]+): (\d+) events, (\d+) decoded, (\d+) malformed[^;]*;(.*)$)");
  static const std::regex type_re(R"(([A-Za-z_]+) (\d+))");
  std::map<std::string, Summary> result;
  std::size_t pos = 0;
  while (pos < out.size()) {
    std::size_t eol = out.find('\n', pos);
    if (eol == std::string::npos) eol = out.size();
    const std::string line = out.substr(pos, eol - pos);
    pos = eol + 1;
    if (line.empty()) continue;
    std::smatch m;
    if (!std::regex_match(line, m, line_re)) {
      ADD_FAILURE() << "unexpected line in the summary: '" << line << "'";
      continue;
    }
    Summary s;
    s.events = std::stol(m[2]);
    s.decoded = std::stol(m[3]);
    s.malformed = std::stol(m[4]);
    const std::string types = m[5];
    for (auto it = std::sregex_iterator(types.begin(), types.end(), type_re); it != std::sregex_iterator(); ++it)
      s.types[(*it)[1]] = std::stol((*it)[2]);
    EXPECT_FALSE(result.count(m[1])) << "channel " << m[1] << " twice";
    result[m[1]] = s;
  }
  return result;
}

TEST(LogDecode, SummaryCountsEveryMessageExactly) {
  const TempDir dir;
  const fs::path log = dir.path() / "peic.lcmlog";
  constexpr int kForeign = 4;
  {
    LogWriter w(log);
    ASSERT_TRUE(w.good()) << log;
    // Interleaved as a run logs them: state, command, status per period.
    for (int k = 1; k <= kN; ++k) {
      w.add("PEIC_STATE", encode(state(k)));
      w.add("PEIC_COMMAND", encode(command(k)));
      w.add("PEIC_STATUS", encode(status(k)));
      if (k <= kForeign) w.add("OTHER_TRAFFIC", garbage(16 + 13 * static_cast<std::size_t>(k), 100u + k));
    }
    // Corrupted ones on the peic channels.
    w.add("PEIC_STATE", truncated(encode(state(50)), 3));
    w.add("PEIC_STATE", garbage(77, 1));
    w.add("PEIC_STATE", wrong_fingerprint(encode(state(51))));
    auto nan_state = state(52);
    nan_state.velocity[1] = std::numeric_limits<double>::quiet_NaN();
    w.add("PEIC_STATE", encode(nan_state));  // decodes as a state, but invalid
    w.add("PEIC_COMMAND", truncated(encode(command(53)), 1));
    w.add("PEIC_COMMAND", wrong_fingerprint(encode(command(54))));
    Bytes trailing = encode(command(55));
    trailing.push_back(0);  // one byte too many
    w.add("PEIC_COMMAND", trailing);
    w.add("PEIC_STATUS", garbage(200, 2));
  }
  const ProgramRun r = run_peic_lcm_log("'" + log.string() + "' --summary");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto got = parse_summary(r.out);
  std::map<std::string, Summary> want;
  want["OTHER_TRAFFIC"] = {kForeign, 0, kForeign, {{"unknown", kForeign}}};
  want["PEIC_COMMAND"] = {kN + 3, kN, 3, {{"command", kN}, {"unknown", 3}}};
  want["PEIC_STATE"] = {kN + 4, kN, 4, {{"state", kN + 1}, {"unknown", 3}}};
  want["PEIC_STATUS"] = {kN + 1, kN, 1, {{"status", kN}, {"unknown", 1}}};
  EXPECT_EQ(got.size(), want.size()) << r.out;
  for (const auto& [channel, s] : want) {
    const auto it = got.find(channel);
    if (it == got.end()) {
      ADD_FAILURE() << "no summary line for " << channel << " in:\n" << r.out;
      continue;
    }
    EXPECT_EQ(it->second, s) << channel << " in:\n" << r.out;
  }
}

TEST(LogDecode, EmptyLogHasNoChannels) {
  const TempDir dir;
  const fs::path log = dir.path() / "empty.lcmlog";
  {
    LogWriter w(log);
    ASSERT_TRUE(w.good()) << log;
  }
  const ProgramRun r = run_peic_lcm_log("'" + log.string() + "' --summary");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_TRUE(parse_summary(r.out).empty()) << r.out;
}

TEST(LogDecode, MissingLogFailsWithStatusOne) {
  const TempDir dir;
  const ProgramRun r = run_peic_lcm_log("'" + (dir.path() / "no_such.lcmlog").string() + "' --summary");
  EXPECT_EQ(r.exit_code, 1) << r.out;
}

}  // namespace
