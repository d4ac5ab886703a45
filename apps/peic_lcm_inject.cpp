// peic_lcm_inject: puts bad traffic on an LCM channel, to check that the plant
// and the controller survive it (garbage bytes, truncated messages, NaNs,
// wrong types). For tests and robustness checks; never for a real robot.
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>
#include <vector>

#include "common/cli.hpp"
#include "peic/lcm/codec.hpp"
#include "peic/lcm/transport.hpp"

namespace {
const char* kUsage =
    "usage: peic_lcm_inject --channel NAME --kind KIND [options]\n"
    "Publishes bad messages on an LCM channel.";
const char* kFooter = "Exit status: 0 done, 1 LCM could not start, 2 usage.";
}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_lcm_inject", kUsage, kFooter);
  std::string channel, kind, url = peic::lcm::kDefaultUrl;
  long count = 100, seed = 1;
  double rate = 200.0;
  int joints = 2;
  std::int32_t sender_id = 1;
  std::int64_t seq = 0;
  app.add_option("--channel", channel, "channel to publish on")->required()->option_text("NAME");
  app.add_option("--kind", kind, "garbage | truncated-state | truncated-command | nan-state | nan-command | wrong-type")
      ->required()
      ->option_text("KIND")
      ->check(peic::cli::one_of({"garbage", "truncated-state", "truncated-command", "nan-state", "nan-command",
                                 "wrong-type"}));
  app.add_option("--count", count, "messages to send (default 100)")->option_text("N");
  app.add_option("--rate", rate, "messages per second (default 200)")->option_text("HZ")->check(peic::cli::positive());
  app.add_option("--joints", joints, "joints/inputs in the messages (default 2)")
      ->option_text("N")
      ->check(peic::cli::in_range(1, peic::lcm::kMaxJoints));
  app.add_option("--sender-id", sender_id, "sender id in the messages (default 1)")->option_text("N");
  app.add_option("--sequence", seq, "first sequence number (default 0)")->option_text("N");
  app.add_option("--seed", seed, "random seed (default 1)")->option_text("N");
  app.add_option("--lcm-url", url, std::string("(default ") + peic::lcm::kDefaultUrl + ")")->option_text("URL");
  app.parse_or_exit(argc, argv);
  lcm::LCM lc(url);
  if (!lc.good()) {
    std::fprintf(stderr, "peic_lcm_inject: LCM could not start\n");
    return 1;
  }
  std::mt19937 rng(static_cast<unsigned>(seed));
  peic::lcmt_robot_state st{};
  st.sender_id = sender_id;
  st.num_joints = static_cast<int8_t>(joints);
  st.position.assign(joints, 0.0);
  st.velocity.assign(joints, 0.0);
  st.applied_input.assign(joints, 0.0);
  peic::lcmt_robot_command cmd{};
  cmd.sender_id = st.sender_id;
  cmd.num_inputs = static_cast<int8_t>(joints);
  cmd.input.assign(joints, 0.0);
  const auto period = std::chrono::duration<double>(1.0 / rate);
  for (long i = 0; i < count; ++i, ++seq) {
    std::vector<std::uint8_t> buf;
    st.sequence = cmd.sequence = seq;
    st.utime = cmd.utime = seq * 2500;
    auto encode = [&](const auto& msg) {
      buf.resize(msg.getEncodedSize());
      msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
    };
    if (kind == "garbage") {
      buf.resize(1 + rng() % 200);
      for (auto& b : buf) b = static_cast<std::uint8_t>(rng());
    } else if (kind == "truncated-state") {
      encode(st);
      buf.resize(rng() % buf.size());
    } else if (kind == "truncated-command") {
      encode(cmd);
      buf.resize(rng() % buf.size());
    } else if (kind == "nan-state") {
      st.position[rng() % joints] = std::nan("");
      encode(st);
      st.position.assign(joints, 0.0);
    } else if (kind == "nan-command") {
      cmd.input[rng() % joints] = std::nan("");
      encode(cmd);
      cmd.input.assign(joints, 0.0);
    } else if (kind == "wrong-type") {
      peic::lcmt_controller_status s{};
      encode(s);
    }
    lc.publish(channel, buf.data(), static_cast<unsigned>(buf.size()));
    std::this_thread::sleep_for(period);
  }
  return 0;
}
