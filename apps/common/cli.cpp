#include "cli.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <climits>

namespace peic::cli {

std::string absolute(const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  char buf[PATH_MAX];
  if (!getcwd(buf, sizeof(buf))) return path;
  return std::string(buf) + "/" + path;
}

std::string data_root(const Args& a) {
  if (a.has("repo")) return a.str("repo");
  struct stat st;
  const std::string src = PEIC_DEFAULT_DATA_DIR;
  if (stat((src + "/models").c_str(), &st) == 0) return src;
  return PEIC_INSTALLED_DATA_DIR;
}

}  // namespace peic::cli
