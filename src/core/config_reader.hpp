// Private to peic's loaders of experiment files (not installed): strict reading
// of a YAML node with errors "<path>: <key path>: <what>" (peic::FileError).
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "peic/core/error.hpp"
#include "peic/core/run_settings.hpp"

namespace peic::detail {

class ConfigReader {
 public:
  explicit ConfigReader(std::string path) : path_(std::move(path)) {}
  const std::string& path() const { return path_; }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw FileError(path_, (key.empty() ? std::string() : key + ": ") + what);
  }

  void check_keys(const YAML::Node& n, const std::string& where, const std::set<std::string>& allowed) const {
    if (!n.IsMap()) fail(where, "expected a map");
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) fail(where, "a key is a list or a map (expected plain key: value entries)");
      const std::string k = as<std::string>(kv.first, where, "a plain key");
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(join(where, k), "unknown key (allowed: " + list + ")");
      }
    }
  }

  /// Parses the file; `what` names it in the errors ("the experiment config", "the robot file").
  YAML::Node load(const std::string& what) const {
    try {
      return YAML::LoadFile(path_);
    } catch (const YAML::BadFile&) {
      throw FileError(path_, "cannot open " + what);
    } catch (const YAML::Exception& e) {
      throw FileError(path_, std::string("YAML syntax: ") + e.what());
    }
  }

  static std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

  YAML::Node need(const YAML::Node& n, const std::string& where, const std::string& key) const {
    YAML::Node c = n[key];
    if (!c) fail(join(where, key), "missing field");
    return c;
  }

  template <class T>
  T as(const YAML::Node& n, const std::string& key, const char* type) const {
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
      fail(key, std::string("expected ") + type);
    }
  }
  double num(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected a number");
    return as<double>(n, key, "a number");
  }
  std::string str(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected a string");
    return as<std::string>(n, key, "a string");
  }
  long integer(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected an integer");
    return as<long>(n, key, "an integer");
  }
  int int32(const YAML::Node& n, const std::string& key) const {
    const long v = integer(n, key);
    if (v < -2147483647L || v > 2147483647L) fail(key, "integer out of range (|value| < 2^31)");
    return static_cast<int>(v);
  }
  std::vector<double> numbers(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence()) fail(key, "expected a list of numbers");
    std::vector<double> v;
    for (std::size_t i = 0; i < n.size(); ++i) v.push_back(num(n[i], key + "[" + std::to_string(i) + "]"));
    return v;
  }
  double num_or(const YAML::Node& n, const std::string& where, const std::string& key, double def) const {
    return n[key] ? num(n[key], join(where, key)) : def;
  }

 private:
  std::string path_;
};

/// rel taken from the directory of `file` (absolute, normalized); an absolute rel as it is.
inline std::string beside_file(const std::string& file, const std::string& rel) {
  if (rel.empty() || rel[0] == '/') return rel;
  const std::filesystem::path dir = std::filesystem::absolute(std::filesystem::path(file)).parent_path();
  return (dir / rel).lexically_normal().string();
}

/// Every top-level key of an experiment file (configs/README.md), whichever side reads it.
inline const std::set<std::string>& experiment_top_level_keys() {
  static const std::set<std::string> keys{"name", "robot", "controller", "plant", "rate_hz", "duration_s",
                                          "input_limits", "balance_loss_limit", "initial_q", "trajectory",
                                          "reference_ramp_s", "sensors", "excitation", "safety", "realtime"};
  return keys;
}

/// Parses the file, checks its top-level keys and reads the shared part.
/// Throws peic::FileError (cannot open, YAML syntax, unknown key, ...).
std::pair<YAML::Node, RunSettings> open_experiment_file(const ConfigReader& r);

/// Runs a loader; a yaml-cpp exception not already turned into a message naming
/// the key (a node of an unexpected kind somewhere) still becomes a FileError.
template <class F>
auto with_yaml_errors(const std::string& path, F&& load) -> decltype(load()) {
  try {
    return load();
  } catch (const YAML::Exception& e) {
    throw FileError(path, std::string("unexpected YAML structure (") + e.what() +
                              "); see configs/README.md for the schema");
  }
}

}  // namespace peic::detail
