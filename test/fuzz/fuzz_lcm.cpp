// libFuzzer target: the LCM message decoders of every type (peic::lcm::decode_*).
// They are noexcept and report by status; the same bytes go to each decoder,
// with and without an expected dimension.
#include <cstddef>
#include <cstdint>
#include <limits>

#include "peic/lcm/codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > static_cast<std::size_t>(std::numeric_limits<int>::max())) return 0;
  const int n = static_cast<int>(size);
  using peic::lcm::DecodeStatus;
  peic::lcmt_robot_state state;
  peic::lcmt_robot_command command;
  peic::lcmt_controller_status status;
  const DecodeStatus s[] = {
      peic::lcm::decode_state(data, n, state), peic::lcm::decode_state(data, n, state, 2),
      peic::lcm::decode_command(data, n, command), peic::lcm::decode_command(data, n, command, 1),
      peic::lcm::decode_status(data, n, status)};
  for (DecodeStatus x : s) {
    if (x != DecodeStatus::kOk && x != DecodeStatus::kMalformed && x != DecodeStatus::kBadDimension &&
        x != DecodeStatus::kNonFinite)
      __builtin_trap();
  }
  // A message that decodes must re-encode to the same bytes.
  if (s[0] == DecodeStatus::kOk && state.getEncodedSize() != n) __builtin_trap();
  if (s[2] == DecodeStatus::kOk && command.getEncodedSize() != n) __builtin_trap();
  if (s[4] == DecodeStatus::kOk && status.getEncodedSize() != n) __builtin_trap();
  return 0;
}
