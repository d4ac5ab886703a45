// The programs' JSON files (--results, --summary, --ready-file): built as
// nlohmann::ordered_json (keys in the order written), dumped with indent 2 to
// PATH.tmp and renamed to PATH. A non-finite number is written as null.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

#include "peic/rt/histogram.hpp"

namespace peic::cli {

using Json = nlohmann::ordered_json;

/// {"count", "mean", "p50", "p99", "p999", "max"} of h; an empty histogram's statistics are null.
Json percentiles(const rt::LatencyHistogram& h);

/// A vector (Eigen or std) as a JSON array of its entries.
template <class Vec>
Json json_vector(const Vec& v) {
  Json j = Json::array();
  for (const auto& x : v) j.push_back(x);
  return j;
}

/// Writes j (indent 2) to path.tmp and renames it to path; throws peic::FileError.
void write_json_file(const std::string& path, const Json& j);

/// The readiness signal: one line {"program": program, "pid": this process} in path.tmp,
/// renamed to path. Throws peic::FileError.
void write_ready_file(const std::string& path, const std::string& program);

}  // namespace peic::cli
