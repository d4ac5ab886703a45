// A controller's gain schedules as JSON (peic_controller's --results, peic_design's --report).
// Apart from summary_json.hpp: the plant program includes that one and no control/ header.
#pragma once

#include <utility>
#include <vector>

#include "common/summary_json.hpp"
#include "peic/control/gains.hpp"

namespace peic::cli {

/// {"kp1": [{"k0", "k1", "min", "max"}, ...], "kd1", "kp2", "kd2"}.
inline Json gains_json(const control::GainSchedule& g) {
  Json j;
  const std::pair<const char*, const std::vector<control::ScheduledGain>*> all[] = {
      {"kp1", &g.kp1}, {"kd1", &g.kd1}, {"kp2", &g.kp2}, {"kd2", &g.kd2}};
  for (const auto& [name, list] : all) {
    Json a = Json::array();
    for (const auto& k : *list) a.push_back({{"k0", k.k0}, {"k1", k.k1}, {"min", k.min}, {"max", k.max}});
    j[name] = a;
  }
  return j;
}

}  // namespace peic::cli
