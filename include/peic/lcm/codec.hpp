// Safe decoding of peic's LCM messages: a buffer from the wire is decoded and
// validated (dimensions, finite numbers) before anything uses it. A malformed
// message is reported by a status code, never by a crash or an exception.
#pragma once

#include <cstdint>
#include <string>

#include "peic/lcmt_controller_status.hpp"
#include "peic/lcmt_robot_command.hpp"
#include "peic/lcmt_robot_state.hpp"

namespace peic::lcm {

enum class DecodeStatus {
  kOk = 0,
  kMalformed,       // wrong fingerprint, truncated, or trailing garbage
  kBadDimension,    // array length negative, beyond the type's MAX, or not the expected one
  kNonFinite,       // a NaN or an Inf where a number must be finite
};

const char* to_string(DecodeStatus s) noexcept;

/// Decodes and validates a robot state. expected_joints < 0 accepts any count.
DecodeStatus decode_state(const void* data, int size, lcmt_robot_state& out, int expected_joints = -1) noexcept;
/// Decodes and validates a command. expected_inputs < 0 accepts any count.
DecodeStatus decode_command(const void* data, int size, lcmt_robot_command& out, int expected_inputs = -1) noexcept;
/// Decodes and validates controller telemetry.
DecodeStatus decode_status(const void* data, int size, lcmt_controller_status& out) noexcept;

/// Checks a decoded (or locally built) message.
DecodeStatus validate(const lcmt_robot_state& m, int expected_joints = -1) noexcept;
DecodeStatus validate(const lcmt_robot_command& m, int expected_inputs = -1) noexcept;
DecodeStatus validate(const lcmt_controller_status& m) noexcept;

}  // namespace peic::lcm
