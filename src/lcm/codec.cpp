#include "peic/lcm/codec.hpp"

#include <cmath>
#include <exception>
#include <vector>

namespace peic::lcm {
namespace {

bool all_finite(const std::vector<double>& v) noexcept {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// Generated decode() returns the number of bytes consumed or a negative value.
// It may allocate the arrays (bounded by the int8 length fields) and throw
// only std::bad_alloc; a message must use every byte it was sent in.
template <class Msg>
DecodeStatus decode_exact(const void* data, int size, Msg& out) noexcept {
  if (data == nullptr || size <= 0) return DecodeStatus::kMalformed;
  try {
    out = Msg{};  // generated decode() leaves zero-length arrays untouched
    const int used = out.decode(data, 0, size);
    if (used < 0 || used != size) return DecodeStatus::kMalformed;
  } catch (const std::exception&) {
    return DecodeStatus::kMalformed;
  }
  return DecodeStatus::kOk;
}

}  // namespace

const char* to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kOk: return "ok";
    case DecodeStatus::kMalformed: return "malformed message";
    case DecodeStatus::kBadDimension: return "bad array dimension";
    case DecodeStatus::kNonFinite: return "non-finite value";
  }
  return "unknown";
}

DecodeStatus validate(const lcmt_robot_state& m, int expected_joints) noexcept {
  if (m.num_joints < 0 || m.num_joints > lcmt_robot_state::MAX_JOINTS) return DecodeStatus::kBadDimension;
  if (expected_joints >= 0 && m.num_joints != expected_joints) return DecodeStatus::kBadDimension;
  const auto n = static_cast<std::size_t>(m.num_joints);
  if (m.position.size() != n || m.velocity.size() != n || m.applied_input.size() != n)
    return DecodeStatus::kBadDimension;
  if (!all_finite(m.position) || !all_finite(m.velocity) || !all_finite(m.applied_input))
    return DecodeStatus::kNonFinite;
  return DecodeStatus::kOk;
}

DecodeStatus validate(const lcmt_robot_command& m, int expected_inputs) noexcept {
  if (m.num_inputs < 0 || m.num_inputs > lcmt_robot_command::MAX_INPUTS) return DecodeStatus::kBadDimension;
  if (expected_inputs >= 0 && m.num_inputs != expected_inputs) return DecodeStatus::kBadDimension;
  if (m.input.size() != static_cast<std::size_t>(m.num_inputs)) return DecodeStatus::kBadDimension;
  if (!all_finite(m.input)) return DecodeStatus::kNonFinite;
  return DecodeStatus::kOk;
}

DecodeStatus validate(const lcmt_controller_status& m) noexcept {
  if (m.num_coords < 0 || m.num_unactuated < 0 || m.num_gp_channels < 0 || m.num_inputs < 0)
    return DecodeStatus::kBadDimension;
  const auto nc = static_cast<std::size_t>(m.num_coords);
  if (m.reference.size() != nc || m.error.size() != nc || m.error_rate.size() != nc ||
      m.bem.size() != static_cast<std::size_t>(m.num_unactuated) ||
      m.gp_variance.size() != static_cast<std::size_t>(m.num_gp_channels) ||
      m.input.size() != static_cast<std::size_t>(m.num_inputs))
    return DecodeStatus::kBadDimension;
  // Telemetry may carry NaN for "not available" (e.g. no GP): only dimensions are checked.
  return DecodeStatus::kOk;
}

DecodeStatus decode_state(const void* data, int size, lcmt_robot_state& out, int expected_joints) noexcept {
  const DecodeStatus s = decode_exact(data, size, out);
  return s == DecodeStatus::kOk ? validate(out, expected_joints) : s;
}

DecodeStatus decode_command(const void* data, int size, lcmt_robot_command& out, int expected_inputs) noexcept {
  const DecodeStatus s = decode_exact(data, size, out);
  return s == DecodeStatus::kOk ? validate(out, expected_inputs) : s;
}

DecodeStatus decode_status(const void* data, int size, lcmt_controller_status& out) noexcept {
  const DecodeStatus s = decode_exact(data, size, out);
  return s == DecodeStatus::kOk ? validate(out) : s;
}

}  // namespace peic::lcm
