// What the programs that link peic::lcm share on their command lines and in their JSON
// files: the run's LCM options, and a listener's counters. Header-only.
#pragma once

#include <cstdint>
#include <string>

#include "common/cli.hpp"
#include "common/summary_json.hpp"
#include "peic/lcm/links.hpp"
#include "peic/lcm/transport.hpp"

namespace peic::cli {

/// --lcm-url, --state-channel, --command-channel, --sender-id (this process's id, `sender_what`
/// its default) and the peer's id option (`peer_option`: --plant-id, --controller-id).
inline void add_lcm_options(CLI::App& app, std::string& url, lcm::LinkChannels& channels, std::int32_t& sender_id,
                            const std::string& sender_what, const std::string& peer_option, std::int32_t& peer_id,
                            const std::string& peer_what) {
  app.add_option("--lcm-url", url, std::string("(default ") + lcm::kDefaultUrl + ")")->option_text("URL");
  app.add_option("--state-channel", channels.state, "(default PEIC_STATE)")->option_text("NAME");
  app.add_option("--command-channel", channels.command, "(default PEIC_COMMAND)")->option_text("NAME");
  app.add_option("--sender-id", sender_id, sender_what)->option_text("N");
  app.add_option(peer_option, peer_id, peer_what)->option_text("N");
}

inline Json counters_json(const lcm::ListenerCounters& c) {
  return {{"accepted", c.accepted.load()},       {"malformed", c.malformed.load()},
          {"non_finite", c.non_finite.load()},   {"other_sender", c.other_sender.load()},
          {"out_of_order", c.out_of_order.load()}, {"resyncs", c.resyncs.load()}};
}

}  // namespace peic::cli
