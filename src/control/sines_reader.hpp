// Private to the loaders (not installed): sums of sines from an experiment file.
#pragma once

#include <vector>

#include "core/config_reader.hpp"
#include "peic/control/trajectory.hpp"

namespace peic::detail {

inline control::SumOfSines read_sines(const ConfigReader& r, const YAML::Node& n, const std::string& where) {
  r.check_keys(n, where, {"offset", "terms"});
  control::SumOfSines s;
  s.offset = r.num_or(n, where, "offset", 0.0);
  const YAML::Node t = r.need(n, where, "terms");
  if (!t.IsSequence()) r.fail(ConfigReader::join(where, "terms"), "expected a list");
  for (std::size_t i = 0; i < t.size(); ++i) {
    const std::string w = ConfigReader::join(where, "terms[" + std::to_string(i) + "]");
    r.check_keys(t[i], w, {"amplitude", "omega", "phase"});
    control::SineTerm term;
    term.amplitude = r.num(r.need(t[i], w, "amplitude"), ConfigReader::join(w, "amplitude"));
    term.omega = r.num(r.need(t[i], w, "omega"), ConfigReader::join(w, "omega"));
    term.phase = r.num_or(t[i], w, "phase", 0.0);
    s.terms.push_back(term);
  }
  return s;
}

inline std::vector<control::SumOfSines> read_sines_list(const ConfigReader& r, const YAML::Node& n,
                                                        const std::string& key) {
  if (!n.IsSequence()) r.fail(key, "expected a list (one entry per coordinate)");
  std::vector<control::SumOfSines> v;
  for (std::size_t i = 0; i < n.size(); ++i) v.push_back(read_sines(r, n[i], key + "[" + std::to_string(i) + "]"));
  return v;
}

}  // namespace peic::detail
