// A small command-line parser shared by the programs: --name VALUE and
// --flag options, --help, and one clear error line (exit status 2) for a bad
// or unknown option.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

namespace peic::cli {

class Args {
 public:
  Args(int argc, char** argv, std::string usage) : prog_(argv[0]), usage_(std::move(usage)) {
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      if (a == "-h" || a == "--help") {
        std::printf("%s", usage_.c_str());
        std::exit(0);
      }
      if (a.rfind("--", 0) != 0) {
        positional_.push_back(a);
        continue;
      }
      const auto eq = a.find('=');
      if (eq != std::string::npos) {
        opts_[a.substr(2, eq - 2)] = a.substr(eq + 1);
      } else if (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) {
        opts_[a.substr(2)] = argv[++i];
      } else {
        opts_[a.substr(2)] = "";
      }
    }
  }

  /// Declares the options this program knows; any other one is an error.
  void allow(const std::vector<std::string>& names) {
    for (const auto& [k, v] : opts_) {
      bool ok = false;
      for (const auto& n : names) ok = ok || n == k;
      if (!ok) fail("unknown option --" + k);
    }
  }

  bool has(const std::string& name) const { return opts_.count(name) != 0; }
  const std::vector<std::string>& positional() const { return positional_; }

  std::string str(const std::string& name, const std::string& def = "") const {
    auto it = opts_.find(name);
    return it == opts_.end() ? def : it->second;
  }
  std::string required(const std::string& name) const {
    auto it = opts_.find(name);
    if (it == opts_.end() || it->second.empty()) fail("--" + name + " is required");
    return it->second;
  }
  double num(const std::string& name, double def) const {
    auto it = opts_.find(name);
    if (it == opts_.end()) return def;
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(it->second.c_str(), &end);
    if (it->second.empty() || *end != '\0' || errno != 0) fail("--" + name + " needs a number, got '" + it->second + "'");
    return v;
  }
  long integer(const std::string& name, long def) const {
    auto it = opts_.find(name);
    if (it == opts_.end()) return def;
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(it->second.c_str(), &end, 10);
    if (it->second.empty() || *end != '\0' || errno != 0) fail("--" + name + " needs an integer, got '" + it->second + "'");
    return v;
  }

  [[noreturn]] void fail(const std::string& what) const {
    std::fprintf(stderr, "%s: %s (see --help)\n", prog_.c_str(), what.c_str());
    std::exit(2);
  }

 private:
  std::string prog_, usage_;
  std::map<std::string, std::string> opts_;
  std::vector<std::string> positional_;
};

/// A path given on the command line, made absolute against the working directory.
std::string absolute(const std::string& path);

/// The repository/data root: --repo, else the build's source tree if it exists, else the install's data dir.
std::string data_root(const Args& a);

}  // namespace peic::cli
