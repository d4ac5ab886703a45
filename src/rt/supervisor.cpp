#include "peic/rt/supervisor.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace peic::rt {
namespace {
std::int64_t to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }
}  // namespace

void SafetyOptions::validate() const {
  auto need = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw std::invalid_argument(std::string("SafetyOptions.") + field + ": " + what);
  };
  need(stale_s > 0 && std::isfinite(stale_s), "stale_s", "must be a positive time (a few control periods)");
  need(grace_s >= 0 && std::isfinite(grace_s), "grace_s", "must be >= 0 (0: exit on the first safety event's second cycle)");
  need(wait_first_s > 0 && std::isfinite(wait_first_s), "wait_first_s", "must be a positive time");
  need(velocity_limit > 0, "velocity_limit", "must be > 0 (+inf: no limit)");
  for (int i = 0; i < position_limits.size(); ++i)
    need(position_limits[i] > 0, "position_limits", "entry " + std::to_string(i) + " must be > 0 (+inf: no limit)");
}

const char* reason_name(unsigned r) noexcept {
  if (r & kNonFinite) return "non_finite";
  if (r & kOutOfRange) return "out_of_range";
  if (r & kPlantFault) return "plant_fault";
  if (r & kBadCommand) return "bad_command";
  if (r & kStale) return "stale";
  return "none";
}

const char* reason_text(unsigned r) noexcept {
  if (r & kNonFinite) return "non-finite reading in the state";
  if (r & kOutOfRange) return "reading out of range (balance lost or velocity beyond the limit)";
  if (r & kPlantFault) return "the plant reports a fault";
  if (r & kBadCommand) return "the control law's command is not finite";
  if (r & kStale) return "state is stale (plant silent)";
  return "none";
}

Supervisor::Supervisor(const SafetyOptions& options, std::int64_t start_ns)
    : opt_((options.validate(), options)),
      start_ns_(start_ns),
      stale_ns_(to_ns(options.stale_s)),
      grace_ns_(to_ns(options.grace_s)),
      wait_first_ns_(to_ns(options.wait_first_s)) {}

void Supervisor::restart(std::int64_t start_ns) noexcept {
  start_ns_ = start_ns;
  safe_cycles_ = safe_events_ = since_ns_ = 0;
  seen_ = kSafetyNone;
  in_event_ = false;
}

Verdict Supervisor::before_first_state(std::int64_t now_ns) noexcept {
  Verdict v;
  if (now_ns - start_ns_ > wait_first_ns_) {
    v.reaction = Reaction::kExit;
    v.exit_cause = ExitCause::kNoFirstState;
  }
  return v;
}

unsigned Supervisor::assess(std::int64_t now_ns, const StateView& s) const noexcept {
  unsigned r = kSafetyNone;
  if (now_ns - s.receive_ns > stale_ns_) r |= kStale;
  if (!s.finite) r |= kNonFinite;
  if (s.plant_fault) r |= kPlantFault;
  if (s.finite) {
    if (s.q)
      for (int i = 0; i < s.q->size() && i < opt_.position_limits.size(); ++i)
        if (std::abs((*s.q)[i]) > opt_.position_limits[i]) r |= kOutOfRange;
    if (s.qd)
      for (int i = 0; i < s.qd->size(); ++i)
        if (std::abs((*s.qd)[i]) > opt_.velocity_limit) r |= kOutOfRange;
  }
  return r;
}

Verdict Supervisor::react(std::int64_t now_ns, unsigned reasons) noexcept {
  Verdict v;
  v.reasons = reasons;
  if (reasons == kSafetyNone) {
    in_event_ = false;
    v.reaction = Reaction::kRun;
    return v;
  }
  if (!in_event_) {
    in_event_ = true;
    since_ns_ = now_ns;
    ++safe_events_;
    v.event_start = true;
  }
  ++safe_cycles_;
  seen_ |= reasons;
  if (now_ns - since_ns_ > grace_ns_) {
    v.reaction = Reaction::kExit;
    v.exit_cause = ExitCause::kGraceExceeded;
  } else {
    v.reaction = Reaction::kSafeStop;
  }
  return v;
}

}  // namespace peic::rt
