// libFuzzer target: GP model files (.gpm, peic::gp::deserialize_model and, for local GP
// experts, deserialize_local_model). A model that loads must also answer a query without
// touching memory it does not own.
// So that mutations reach the payload parser instead of stopping at the checksum,
// an input with the magic and a zero reserved field gets its header's payload size
// and FNV-1a checksum fixed up first (a non-zero reserved field leaves the header
// as mutated, which keeps the size / checksum checks fuzzed too).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "peic/core/error.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/gp/local.hpp"
#include "peic/gp/predict.hpp"

namespace {

void fix_header(std::string& b) {
  constexpr std::size_t kHeader = 32;  // magic, version, reserved, payload bytes, checksum
  std::uint32_t reserved = 0;
  if (b.size() < kHeader || b.compare(0, 8, "PEICGPM\n") != 0) return;
  std::memcpy(&reserved, b.data() + 12, 4);
  if (reserved != 0) return;
  const std::uint64_t payload = b.size() - kHeader;
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a-64, as in src/gp/model_file.cpp
  for (std::size_t i = kHeader; i < b.size(); ++i) h = (h ^ static_cast<unsigned char>(b[i])) * 1099511628211ull;
  std::memcpy(&b[16], &payload, 8);
  std::memcpy(&b[24], &h, 8);
}

/// A loaded model answers a query at 0 with a variance >= 0 (never NaN), either kind.
template <class Model, class Workspace>
void query(const Model& model) {
  Workspace ws(model);
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(model.input_dim());
  Eigen::VectorXd mean(model.num_outputs()), var(model.num_outputs());
  peic::gp::predict(model, ws, x, mean, var);
  for (int c = 0; c < model.num_outputs(); ++c) {
    if (!(var[c] >= 0.0)) __builtin_trap();  // the documented guarantee: never NaN, never negative
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  fix_header(bytes);
  try {
    query<peic::gp::GpModel, peic::gp::GpWorkspace>(peic::gp::deserialize_model(bytes, "fuzz.gpm"));
  } catch (const peic::Error&) {
    // a clear, expected refusal
  }
  try {  // either kind of file (a single GP loads as one expert)
    query<peic::gp::LocalGpModel, peic::gp::LocalGpWorkspace>(peic::gp::deserialize_local_model(bytes, "fuzz.gpm"));
  } catch (const peic::Error&) {
  }
  return 0;
}
