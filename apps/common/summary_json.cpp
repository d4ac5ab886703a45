#include "summary_json.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "peic/core/error.hpp"
#include "peic/core/version.hpp"

namespace peic::cli {

namespace {
void write_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) throw FileError(path, "cannot open for writing");
    f << text;
    f.close();
    if (!f) {
      std::remove(tmp.c_str());
      throw FileError(path, "could not write");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw FileError(path, "could not write");
}
}  // namespace

Json percentiles(const rt::LatencyHistogram& h) {
  Json j;
  j["count"] = h.count();
  const bool any = h.count() > 0;
  j["mean"] = any ? Json(h.mean()) : Json(nullptr);
  j["p50"] = any ? Json(h.percentile(0.5)) : Json(nullptr);
  j["p99"] = any ? Json(h.percentile(0.99)) : Json(nullptr);
  j["p999"] = any ? Json(h.percentile(0.999)) : Json(nullptr);
  j["max"] = any ? Json(h.max()) : Json(nullptr);
  return j;
}

Json plant_report_json(const rt::PlantReport& r, const rt::PlantLoopOptions& loop, const std::string& stall_policy) {
  Json j;
  j["periods"] = r.periods_run;
  j["duration_s"] = r.periods_run * (loop.period_ns * 1e-9);
  j["commands_applied"] = r.commands_applied;
  j["watchdog_periods"] = r.watchdog_periods;
  j["watchdog"] = {{"timeout_ms", loop.watchdog_ns * 1e-6}, {"trips", r.watchdog_trips}};
  if (r.watchdog_trips > 0) {
    j["watchdog"]["first_trip"] = {{"t_s", r.first_trip.t_s}, {"after_last_command_ms", r.first_trip.after_ms}};
    j["watchdog"]["last_trip"] = {{"t_s", r.last_trip.t_s},
                                  {"after_last_command_ms", r.last_trip.after_ms},
                                  {"planned_after_last_command_ms", r.last_trip.planned_after_ms}};
  }
  j["round_trip_us"] = percentiles(r.round_trip_us);
  if (loop.pacing == rt::Pacing::kRealtime) {
    j["step_lateness_us"] = percentiles(r.step_lateness_us);
    j["host_stalls"] = {{"policy", stall_policy},
                        {"threshold_ms", loop.stall_ns * 1e-6},
                        {"count", r.host_stalls},
                        {"total_ms", r.stalled_ns * 1e-6},
                        {"longest_ms", r.longest_stall_ns * 1e-6},
                        {"paused_ms", r.paused_ns * 1e-6},
                        {"caught_up_periods", r.late_periods}};
  }
  if (r.readings_missed > 0) {
    Json outages = Json::array();
    for (std::int64_t i = 0; i < std::min<std::int64_t>(r.sensor_faults, rt::PlantReport::kOutagesKept); ++i) {
      const rt::SensorOutage& o = r.outages[i];
      outages.push_back({{"t_s", o.t_s},
                         {"planned_ms", o.planned_ms},
                         {"flagged_ms", o.flagged_ms},
                         {"safe_command_ms", o.safe_command_ms < 0 ? Json(nullptr) : Json(o.safe_command_ms)},
                         {"periods", o.periods},
                         {"resumed", o.resumed}});
    }
    j["readings"] = {{"missed", r.readings_missed}, {"sensor_faults", r.sensor_faults}, {"outages", outages}};
  }
  return j;
}

Json provenance() { return {{"version", peic::version()}, {"revision", peic::source_revision()}}; }

// Invalid UTF-8 (a file name) is replaced, not an exception.
void write_json_file(const std::string& path, const Json& j) {
  if (j.is_object() && !j.contains("peic")) {
    Json with = {{"peic", provenance()}};
    for (auto it = j.begin(); it != j.end(); ++it) with[it.key()] = it.value();
    return write_json_file(path, with);
  }
  write_file(path, j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n");
}

void write_ready_file(const std::string& path, const std::string& program) {
  write_file(path, Json{{"program", program}, {"pid", static_cast<long>(::getpid())}}.dump(-1, ' ', false, Json::error_handler_t::replace) + "\n");
}

}  // namespace peic::cli
