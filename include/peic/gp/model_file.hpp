// Versioned binary model files (.gpm). Layout, little-endian:
//   "PEICGPM\n" | u32 format version | u32 reserved | u64 payload bytes | u64 FNV-1a-64 of payload | payload
// The payload holds input/output names, input offset and scaling, per channel the
// hyperparameters, basis points (pre-scaled), alpha and the variance matrix.
#pragma once

#include <string>

#include "peic/gp/gp_model.hpp"

namespace peic::gp {

inline constexpr unsigned kModelFormatVersion = 1;

/// Loads a model; throws peic::FileError naming the reason (missing, not a model file,
/// wrong version, truncated, checksum mismatch, inconsistent content).
GpModel load_model(const std::string& path);
/// Saves atomically (temporary file in the same folder, then rename); throws peic::FileError.
void save_model(const GpModel& model, const std::string& path);

/// The same, to / from memory.
std::string serialize_model(const GpModel& model);
GpModel deserialize_model(const std::string& bytes, const std::string& name_for_errors);

}  // namespace peic::gp
