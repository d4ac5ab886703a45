#include "summary_json.hpp"

#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "peic/core/error.hpp"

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

// Invalid UTF-8 (a file name) is replaced, not an exception.
void write_json_file(const std::string& path, const Json& j) {
  write_file(path, j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n");
}

void write_ready_file(const std::string& path, const std::string& program) {
  write_file(path, Json{{"program", program}, {"pid", static_cast<long>(::getpid())}}.dump(-1, ' ', false, Json::error_handler_t::replace) + "\n");
}

}  // namespace peic::cli
