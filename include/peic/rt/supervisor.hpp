// The safety supervisor of a control loop: every cycle it looks at the newest
// state and says what to do -- run the controller, command a safe stop (zero
// input), or give up. Its checks: a stale state (the plant silent), a
// non-finite reading, a position or velocity beyond its limit, a fault the
// plant reports, a command the law made non-finite, no state at all since the
// start (a dead peer). rt::ControlLoop runs it every cycle. A safety event
// lasting longer than the grace period ends the loop. Times are the caller's
// clock [ns]; nothing here allocates, blocks or throws after construction.
#pragma once

#include <cstdint>
#include <limits>

#include "peic/core/types.hpp"

namespace peic::rt {

struct SafetyOptions {
  double stale_s = 0.005;          ///< a state older than this -> safe stop (e.g. 2 periods)
  double grace_s = 0.25;           ///< one safety event longer than this -> exit
  double wait_first_s = 10.0;      ///< no state within this from the start -> exit
  double velocity_limit = 100.0;   ///< |qd_i| beyond this is out of range [rad/s]
  /// |q_i| beyond position_limits[i] is out of range (balance lost); an empty
  /// vector or +inf entries: no limit.
  VecNd position_limits;

  /// Throws std::invalid_argument naming the field and what it needs.
  void validate() const;
};

/// Why a state is not acted on; bits, so several can hold at once.
enum SafetyReason : unsigned {
  kSafetyNone = 0,
  kStale = 1,
  kNonFinite = 2,
  kOutOfRange = 4,
  kPlantFault = 8,
  kBadCommand = 16,  ///< the law's command is not finite (it is not sent)
};
/// The most severe reason, as a word ("non_finite", "out_of_range", "plant_fault", "bad_command",
/// "stale", "none").
const char* reason_name(unsigned reasons) noexcept;
/// The same as a phrase for messages ("state is stale (plant silent)", ...).
const char* reason_text(unsigned reasons) noexcept;

/// What the newest state says, in the coordinates of the limits.
struct StateView {
  std::int64_t receive_ns = 0;  ///< its arrival, on the supervisor's clock
  bool finite = true;           ///< every reading finite
  bool plant_fault = false;     ///< the plant flags a fault of its own or of a sensor
  const VecNd* q = nullptr;     ///< positions (checked against position_limits); null: not checked
  const VecNd* qd = nullptr;    ///< velocities (checked against velocity_limit); null: not checked
};

enum class Reaction {
  kWaitForFirstState,  ///< no state yet: command nothing
  kRun,                ///< act on the state
  kSafeStop,           ///< command zero input
  kExit,               ///< give up (exit_cause says why); the caller leaves the robot safe
};
/// Why a control loop ended: stopped from outside (the stop flag), no state within
/// wait_first_s, one safety event longer than grace_s, the plant's end of run.
enum class ExitCause { kNone, kNoFirstState, kGraceExceeded, kEndOfRun };

struct Verdict {
  Reaction reaction = Reaction::kWaitForFirstState;
  unsigned reasons = kSafetyNone;  ///< this cycle's SafetyReason bits
  bool event_start = false;        ///< the first cycle of a safety event
  ExitCause exit_cause = ExitCause::kNone;
};

class Supervisor {
 public:
  /// Validates the options (std::invalid_argument); start_ns: when the loop started.
  Supervisor(const SafetyOptions& options, std::int64_t start_ns);
  /// Forgets every count and event; the loop (re)starts at start_ns.
  void restart(std::int64_t start_ns) noexcept;

  /// Before the first state: wait, or exit once wait_first_s has passed.
  Verdict before_first_state(std::int64_t now_ns) noexcept;
  /// What is wrong with the state at now_ns (SafetyReason bits; 0: nothing).
  unsigned assess(std::int64_t now_ns, const StateView& state) const noexcept;
  /// The reaction to this cycle's reasons: run, safe stop, or exit when one
  /// safety event has lasted longer than grace_s. Counts the events.
  Verdict react(std::int64_t now_ns, unsigned reasons) noexcept;
  /// assess, then react.
  Verdict check(std::int64_t now_ns, const StateView& state) noexcept { return react(now_ns, assess(now_ns, state)); }

  const SafetyOptions& options() const noexcept { return opt_; }
  std::int64_t safe_cycles() const noexcept { return safe_cycles_; }  ///< cycles with a safe stop
  std::int64_t safe_events() const noexcept { return safe_events_; }  ///< runs of such cycles
  unsigned reasons_seen() const noexcept { return seen_; }
  bool in_event() const noexcept { return in_event_; }
  std::int64_t event_since_ns() const noexcept { return since_ns_; }  ///< start of the current or last event

 private:
  SafetyOptions opt_;
  std::int64_t start_ns_, stale_ns_, grace_ns_, wait_first_ns_;
  std::int64_t safe_cycles_ = 0, safe_events_ = 0, since_ns_ = 0;
  unsigned seen_ = kSafetyNone;
  bool in_event_ = false;
};

}  // namespace peic::rt
