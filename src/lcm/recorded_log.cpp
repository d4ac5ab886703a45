#include "peic/lcm/recorded_log.hpp"

#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <fstream>

#include "peic/core/error.hpp"
#include "peic/lcm/codec.hpp"

namespace peic::lcm {

bool is_lcm_log(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  unsigned char b[4] = {};
  if (!f.read(reinterpret_cast<char*>(b), 4)) return false;
  return b[0] == 0xED && b[1] == 0xA1 && b[2] == 0xDA && b[3] == 0x01;  // lcm-logger's sync word
}

RecordedStates read_state_log(const std::string& path, const std::string& channel) {
  ::lcm::LogFile log(path, "r");
  if (!log.good()) throw FileError(path, "cannot open as an LCM log");
  RecordedStates r;
  std::vector<std::vector<double>> pos, vel, inp;
  lcmt_robot_state st;
  for (const ::lcm::LogEvent* ev = log.readNextEvent(); ev != nullptr; ev = log.readNextEvent()) {
    if (ev->channel != channel) continue;
    if (decode_state(ev->data, ev->datalen, st) != DecodeStatus::kOk) {
      ++r.skipped;
      continue;
    }
    if (st.status & lcmt_robot_state::STATUS_END_OF_RUN) continue;  // the last state again, at the end
    if (!pos.empty() && st.position.size() != pos.front().size())
      throw FileError(path, channel + ": a state with " + std::to_string(st.position.size()) + " joints after states with " +
                                std::to_string(pos.front().size()));
    r.utime.push_back(st.utime);
    r.sequence.push_back(st.sequence);
    pos.push_back(st.position);
    vel.push_back(st.velocity);
    inp.push_back(st.applied_input);
  }
  if (pos.empty())
    throw FileError(path, "no valid lcmt_robot_state on channel " + channel +
                              (r.skipped ? " (" + std::to_string(r.skipped) + " malformed)" : std::string()) +
                              ": is it a log of a peic run (--state-channel)?");
  const Eigen::Index K = static_cast<Eigen::Index>(pos.size()), J = static_cast<Eigen::Index>(pos.front().size());
  r.position.resize(K, J);
  r.velocity.resize(K, J);
  r.applied_input.resize(K, J);
  for (Eigen::Index k = 0; k < K; ++k)
    for (Eigen::Index j = 0; j < J; ++j) {
      r.position(k, j) = pos[k][j];
      r.velocity(k, j) = vel[k][j];
      r.applied_input(k, j) = inp[k][j];
    }
  return r;
}

}  // namespace peic::lcm
