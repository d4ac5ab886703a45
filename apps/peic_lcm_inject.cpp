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
    "Publishes bad messages on an LCM channel.\n"
    "  --kind KIND     garbage | truncated-state | truncated-command | nan-state | nan-command | wrong-type\n"
    "  --count N       messages to send (default 100)\n"
    "  --rate HZ       messages per second (default 200)\n"
    "  --joints N      joints/inputs in the messages (default 2)\n"
    "  --sender-id N   sender id in the messages (default 1)\n"
    "  --sequence N    first sequence number (default 0)\n"
    "  --seed N        random seed (default 1)\n"
    "  --lcm-url URL   (default udpm://239.255.76.67:7667?ttl=0&recv_buf_size=2097152)\n";
}  // namespace

int main(int argc, char** argv) {
  peic::cli::Args args(argc, argv, kUsage);
  args.allow({"channel", "kind", "count", "rate", "joints", "sender-id", "sequence", "seed", "lcm-url"});
  const std::string channel = args.required("channel"), kind = args.required("kind");
  const long count = args.integer("count", 100);
  const double rate = args.num("rate", 200.0);
  const int joints = static_cast<int>(args.integer("joints", 2));
  if (rate <= 0 || joints < 1 || joints > peic::lcm::kMaxJoints) args.fail("--rate must be > 0 and --joints in 1..16");
  lcm::LCM lc(args.str("lcm-url", peic::lcm::kDefaultUrl));
  if (!lc.good()) {
    std::fprintf(stderr, "peic_lcm_inject: LCM could not start\n");
    return 1;
  }
  std::mt19937 rng(static_cast<unsigned>(args.integer("seed", 1)));
  peic::lcmt_robot_state st{};
  st.sender_id = static_cast<std::int32_t>(args.integer("sender-id", 1));
  st.num_joints = static_cast<int8_t>(joints);
  st.position.assign(joints, 0.0);
  st.velocity.assign(joints, 0.0);
  st.applied_input.assign(joints, 0.0);
  peic::lcmt_robot_command cmd{};
  cmd.sender_id = st.sender_id;
  cmd.num_inputs = static_cast<int8_t>(joints);
  cmd.input.assign(joints, 0.0);
  std::int64_t seq = args.integer("sequence", 0);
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
    } else {
      args.fail("unknown --kind '" + kind + "'");
    }
    lc.publish(channel, buf.data(), static_cast<unsigned>(buf.size()));
    std::this_thread::sleep_for(period);
  }
  return 0;
}
