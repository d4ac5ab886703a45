// Pieces of the programs' JSON summaries (--results, --summary).
#pragma once

#include <cstdio>

#include "peic/rt/histogram.hpp"

namespace peic::cli {

/// `  "name": {"count": .., "mean": .., "p50": .., "p99": .., "p999": .., "max": ..}` and a
/// comma unless it is the last member.
inline void json_percentiles(std::FILE* f, const char* name, const rt::LatencyHistogram& h, bool comma) {
  std::fprintf(f, "  \"%s\": {\"count\": %llu, \"mean\": %.3f, \"p50\": %.3f, \"p99\": %.3f, \"p999\": %.3f, \"max\": %.3f}%s\n",
               name, static_cast<unsigned long long>(h.count()), h.mean(), h.percentile(0.5), h.percentile(0.99),
               h.percentile(0.999), h.max(), comma ? "," : "");
}

}  // namespace peic::cli
