// Versioned binary model files (.gpm). Layout, little-endian:
//   "PEICGPM\n" | u32 format version | u32 reserved | u64 payload bytes | u64 FNV-1a-64 of payload | payload
// Version 2 (written): the payload starts with a u32 model kind,
//   0 single GP:        the single-GP payload below
//   1 local experts:    u32 K | u32 L (active) | u32 nx | nx gate scale | K x nx centers (column-major) |
//                       K x (u64 bytes | single-GP payload)                              (local.hpp)
// Version 1 (still read): the single-GP payload alone. A single-GP payload holds input/output
// names, input offset and scaling, per channel the hyperparameters, basis points (pre-scaled),
// alpha and the variance matrix.
#pragma once

#include <cstdint>
#include <string>

#include "peic/gp/gp_model.hpp"
#include "peic/gp/local.hpp"

namespace peic::gp {

inline constexpr unsigned kModelFormatVersion = 2;

enum class ModelKind : std::uint32_t { kSingle = 0, kLocal = 1 };

/// The kind of model a file holds; throws peic::FileError as load_model does.
ModelKind model_file_kind(const std::string& path);

/// Loads a single GP; throws peic::FileError naming the reason (missing, not a model file,
/// wrong version, truncated, checksum mismatch, inconsistent content, local experts).
GpModel load_model(const std::string& path);
/// Loads local GP experts; a single GP loads as one expert. Throws peic::FileError.
LocalGpModel load_local_model(const std::string& path);
/// Saves atomically (temporary file in the same folder, then rename); throws peic::FileError.
void save_model(const GpModel& model, const std::string& path);
void save_model(const LocalGpModel& model, const std::string& path);

/// The same, to / from memory.
std::string serialize_model(const GpModel& model);
std::string serialize_model(const LocalGpModel& model);
ModelKind model_kind(const std::string& bytes, const std::string& name_for_errors);
GpModel deserialize_model(const std::string& bytes, const std::string& name_for_errors);
LocalGpModel deserialize_local_model(const std::string& bytes, const std::string& name_for_errors);

}  // namespace peic::gp
