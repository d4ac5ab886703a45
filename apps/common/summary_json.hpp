// The programs' JSON files (--results, --summary, --ready-file): built as
// nlohmann::ordered_json (keys in the order written), dumped with indent 2 to
// PATH.tmp and renamed to PATH. A non-finite number is written as null. Every
// file records which peic wrote it: {"peic": {"version", "revision"}} first.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

#include "peic/rt/histogram.hpp"
#include "peic/rt/plant_loop.hpp"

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

/// {"version": peic::version(), "revision": peic::source_revision()}.
Json provenance();

/// What a plant's loop did (rt::PlantReport), as the summaries of peic_plant and a device
/// driver write it: periods, watchdog, round trip; real time: step lateness and host stalls;
/// a device's readings and sensor faults (when any was missed).
Json plant_report_json(const rt::PlantReport& r, const rt::PlantLoopOptions& loop, const std::string& stall_policy);

/// Writes j (indent 2) to path.tmp and renames it to path; throws peic::FileError. An object
/// without a "peic" key gets provenance() as its first entry.
void write_json_file(const std::string& path, const Json& j);

/// The readiness signal: one line {"program": program, "pid": this process} in path.tmp,
/// renamed to path. Throws peic::FileError.
void write_ready_file(const std::string& path, const std::string& program);

}  // namespace peic::cli
