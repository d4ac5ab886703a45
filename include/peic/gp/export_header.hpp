// Writes a trained model as a C++ header of constexpr arrays (a StaticModel,
// see static_model.hpp), so that a binary carries the model without a file.
#pragma once

#include <string>

#include "peic/gp/gp_model.hpp"
#include "peic/gp/static_model.hpp"

namespace peic::gp {

/// Header text defining, in namespace `ns`, kInputDim, kNumOutputs, kMaxBasis, kInputNames,
/// kOutputNames, kXOffset, per channel kSqrtW<c>, kBasis<c>, kAlpha<c>, kVarQ<c>, kChannels
/// and `inline constexpr peic::gp::StaticModel kModel`. Doubles are written with 17 digits
/// (exact round trip). Throws peic::Error if ns is not a C++ identifier path.
std::string export_header_string(const GpModel& model, const std::string& ns);
/// The same, written atomically to path; throws peic::FileError.
void export_header(const GpModel& model, const std::string& path, const std::string& ns);

/// A GpModel copied from static arrays (e.g. to use predict() on an exported model).
GpModel from_static(const StaticModel& s);

}  // namespace peic::gp
