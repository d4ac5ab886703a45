// The fixed-rate loop of a controller, as a library (after libfranka's
// Robot::control(callback)): the loop owns the timing -- the period, what
// starts a cycle, the phase lock to the plant, deadline misses, wake-up and
// step-time histograms -- and the reactions: every cycle the rt::Supervisor
// looks at the newest state, and the loop runs the user's law (state in,
// command out), commands a safe stop (zero input) or exits; it runs the plant's
// end-of-run protocol and leaves the robot with zero input; it returns an
// ExitReport. States and commands go through an rt::ControlLink (link.hpp);
// time comes from an injected rt::Clock, so tests run it on a fake clock.
//
//   kArrival  (default) compute on arrival: a cycle as soon as a fresh state is
//             there, its deadline arrival + period. The clock is the watchdog:
//             when no state came by the previous cycle + period + arrival_slack_ns,
//             a cycle without one (the last command is re-sent, and the state's age
//             decides a stale state), then one each period until a state arrives.
//   kClock    fixed rate on absolute deadlines; with phase_lock_ns > 0 the grid is
//             anchored phase_lock_ns after the earliest arrival of the first
//             phase_lock_samples states, so each cycle finds a fresh state.
//   kState    one cycle per fresh state (lockstep runs, where the plant waits);
//             after state_wait_ns without one, a cycle without a fresh state
//             (nothing is re-sent). Deadline: arrival + period.
//
// The end of run: a state flagged kStatusEndOfRun is not acted on; a second one
// in a row, or a stale state after one, ends the loop (ExitCause::kEndOfRun), so
// that one corrupted status bit ends nothing. On leaving, the loop sends
// shutdown_commands zero-input shutdown commands (answering the plant's last
// state) once it has seen a state.
//
// run_cycles() is the timing alone, for a loop that does its own I/O and checks:
// poll(receive_ns, until_ns) may wait for a state until the absolute time
// until_ns (as lcm::StateListener::wait_newer does, woken by the receive
// thread); a poll that returns at once is called again every state_poll_ns.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>

#include "peic/rt/clock.hpp"
#include "peic/rt/histogram.hpp"
#include "peic/rt/link.hpp"
#include "peic/rt/supervisor.hpp"

namespace peic::rt {

enum class Trigger { kArrival, kClock, kState };

struct LoopOptions {
  std::int64_t period_ns = 2'500'000;
  Trigger trigger = Trigger::kArrival;
  std::int64_t arrival_slack_ns = 1'250'000;  ///< kArrival: how late a state may be before a cycle goes without it
  std::int64_t phase_lock_ns = 300'000;  ///< kClock: wake this long after the plant's state (0: free-running)
  int phase_lock_samples = 40;           ///< kClock: states the phase lock looks at
  std::int64_t state_wait_ns = 200'000'000;  ///< kState: longest wait for a fresh state
  std::int64_t state_poll_ns = 20'000;       ///< kArrival, kState: poll interval of a poll that does not wait
  std::int64_t max_wait_ns = 10'000'000;     ///< kArrival, kState: longest single wait in poll (the stop flag is seen within it)
  int end_of_run_states = 2;   ///< run(): consecutive end-of-run states that end the loop
  int shutdown_commands = 3;   ///< run(): zero-input shutdown commands sent on leaving (a lost datagram does not matter)

  /// Throws std::invalid_argument naming the field and what it needs.
  void validate() const;
};

/// One cycle as the step sees it.
struct Cycle {
  std::int64_t index = 0;            ///< 0, 1, ...
  std::int64_t wake_ns = 0;          ///< when the cycle began
  std::int64_t planned_wake_ns = 0;  ///< a fresh state's arrival (kArrival, kState), else the planned wake-up
  std::int64_t deadline_ns = 0;      ///< the step's result is due before this
  bool fresh = false;                ///< a state newer than the last cycle's is there
  std::int64_t state_receive_ns = 0; ///< fresh: its arrival
  /// How late the cycle began against its plan [ns].
  std::int64_t wake_late_ns() const noexcept { return wake_ns - planned_wake_ns; }
};

/// What a step did: acted (timed and checked against the deadline), had nothing
/// to do yet (not timed), or ends the loop.
enum class StepResult { kDone, kIdle, kStop };

/// One cycle of run() as an observer (telemetry, logging) sees it, after its command went out.
struct CycleReport {
  const Cycle* cycle = nullptr;
  const RobotState* state = nullptr;  ///< the newest state (the one acted on or checked)
  const VecNd* u = nullptr;           ///< the law's newest command (sent unless a safety reaction zeroed it)
  Reaction reaction = Reaction::kRun; ///< kRun: u sent (or, kState without a fresh state, nothing); kSafeStop: zero
  unsigned reasons = kSafetyNone;     ///< this cycle's SafetyReason bits
  bool stepped = false;               ///< the law ran on a fresh state this cycle
  std::int64_t state_age_ns = 0;      ///< the state's age at the wake-up
  std::int64_t deadline_misses = 0;   ///< so far
  std::int64_t safe_events = 0;       ///< so far
};

/// Sees every acting cycle of run() (not the one that ends it). Runs on the real-time
/// path, inside the step's time: hand the record off (a lock-free ring), never block.
class LoopObserver {
 public:
  virtual ~LoopObserver() = default;
  virtual void on_cycle(const CycleReport& report) noexcept = 0;
};

/// The first cycle of a safety event, on the loop's clock.
struct SafetyEventRecord {
  double t_s = 0;           ///< plant time of the newest state
  unsigned reasons = 0;     ///< SafetyReason bits
  double reaction_ms = 0;   ///< from that state's arrival to the zero command going out
  double planned_ms = 0;    ///< from that arrival to this cycle's planned wake-up (the loop's schedule)
  double wake_late_ms = 0;  ///< how late the host woke the loop for it
  double age_ms = 0;        ///< the state's age the supervisor saw
  std::int64_t cycles = 0;  ///< cycles of zero input in this event
};

/// What run() did, as it left.
struct ExitReport {
  ExitCause cause = ExitCause::kNone;  ///< kNone: stopped by the stop flag
  unsigned exit_reasons = 0;           ///< kGraceExceeded: the reasons of the event that lasted
  std::int64_t cycles = 0, steps = 0;  ///< cycles run; law evaluations (fresh states acted on)
  std::int64_t deadline_misses = 0, skipped_periods = 0, cycles_without_fresh_state = 0;
  std::int64_t safe_events = 0, safe_cycles = 0, bad_commands = 0;
  unsigned reasons_seen = 0;
  static constexpr int kEventsKept = 16;
  SafetyEventRecord events[kEventsKept] = {};  ///< the first min(safe_events, kEventsKept)
  LatencyHistogram wake_latency_us, step_us, state_age_us;
  /// A normal end (stopped, or the plant ended the run) rather than a safety exit.
  bool ok() const noexcept { return cause == ExitCause::kNone || cause == ExitCause::kEndOfRun; }
};

class ControlLoop {
 public:
  /// Validates the options (std::invalid_argument). The clock must outlive the loop.
  ControlLoop(const LoopOptions& options, const SafetyOptions& safety, Clock& clock);
  /// Default SafetyOptions (for run_cycles alone).
  ControlLoop(const LoopOptions& options, Clock& clock) : ControlLoop(options, SafetyOptions{}, clock) {}

  /// Runs the law until the plant ends the run, a safety exit, or `stop`:
  ///   law(const RobotState& state, VecNd& u): the command for a fresh state that passed
  ///     the supervisor's checks (u keeps its last value between calls).
  /// A non-finite u is not sent: a safe stop (kBadCommand). observer (optional) sees every
  /// acting cycle. The link, the law and the observer must not block or throw; the loop
  /// does not allocate. Returns the report (valid until the next run).
  template <class Law>
  const ExitReport& run(ControlLink& link, Law&& law, const std::atomic<bool>& stop,
                        LoopObserver* observer = nullptr) noexcept;

  /// The timing alone: runs until step returns kStop or `stop` is set.
  ///   poll(std::int64_t& receive_ns, std::int64_t until_ns) -> bool: true when a state
  ///     newer than at the last call is there (receive_ns: its arrival); the step then
  ///     reads it. It may wait for one until until_ns (never when until_ns is past).
  ///   step(const Cycle&) -> StepResult.
  /// Neither may block otherwise; the loop does not allocate.
  template <class Poll, class Step>
  void run_cycles(Poll&& poll, Step&& step, const std::atomic<bool>& stop) noexcept;

  const SafetyOptions& safety_options() const noexcept { return supervisor_.options(); }
  const ExitReport& report() const noexcept { return report_; }

  const LoopOptions& options() const noexcept { return opt_; }
  std::int64_t cycles() const noexcept { return cycles_; }
  std::int64_t deadline_misses() const noexcept { return misses_; }
  std::int64_t skipped_periods() const noexcept { return skipped_; }  ///< kClock, kArrival: wake-ups skipped after an overrun
  std::int64_t cycles_without_fresh_state() const noexcept { return no_fresh_; }
  std::int64_t start_ns() const noexcept { return start_ns_; }
  /// wake_late_ns: of every cycle (kClock); arrival to wake-up of fresh cycles (kArrival, kState)
  const LatencyHistogram& wake_latency_us() const noexcept { return wake_hist_; }
  const LatencyHistogram& step_us() const noexcept { return step_hist_; }          ///< wake-up to the step's return, kDone cycles

 private:
  /// kClock: sleeps to the next planned wake-up, skipping wake-ups already past.
  void wait_clock(Cycle& c) noexcept;
  /// kArrival, kState: polls (waiting in poll where it can) until a fresh state, until_ns or stop.
  template <class Poll>
  bool wait_fresh(Poll& poll, std::int64_t until_ns, std::int64_t& receive_ns, const std::atomic<bool>& stop) noexcept;
  /// The next planned wake-up one period on; wake-ups already past (now_ns) are skipped.
  void advance_grid(std::int64_t now_ns) noexcept;
  void lock_phase(const Cycle& c) noexcept;
  void finish(const Cycle& c) noexcept;
  /// run(): a zero-input command for the first cycle of a safety event, recorded.
  void record_safety_event(const Cycle& c, const Verdict& v, std::int64_t age_ns) noexcept;
  /// run(): a fresh report and supervisor.
  void begin_run() noexcept;
  /// run(): the counters of the timing and of the supervisor into report_.
  void close_report() noexcept;

  LoopOptions opt_;
  Supervisor supervisor_;
  Clock& clock_;
  ExitReport report_;
  RobotState incoming_, last_, end_state_;  // run(): the state received, the one acted on, the plant's end
  VecNd u_;
  std::int64_t start_ns_ = 0, next_wake_ns_ = 0;
  std::int64_t cycles_ = 0, misses_ = 0, skipped_ = 0, no_fresh_ = 0;
  int phase_samples_ = 0;
  bool phase_anchored_ = false;
  std::int64_t phase_ref_ns_ = 0, phase_min_ns_ = 0;
  LatencyHistogram wake_hist_, step_hist_;
};

template <class Poll>
bool ControlLoop::wait_fresh(Poll& poll, std::int64_t until_ns, std::int64_t& receive_ns,
                             const std::atomic<bool>& stop) noexcept {
  std::int64_t now = clock_.now_ns();
  while (!stop.load(std::memory_order_relaxed)) {
    const std::int64_t wait_to = std::min(until_ns, now + opt_.max_wait_ns);
    if (poll(receive_ns, wait_to)) return true;
    now = clock_.now_ns();
    if (now >= until_ns) return false;
    if (now < wait_to) clock_.sleep_until(std::min(until_ns, now + opt_.state_poll_ns));  // poll did not wait
  }
  return false;
}

template <class Poll, class Step>
void ControlLoop::run_cycles(Poll&& poll, Step&& step, const std::atomic<bool>& stop) noexcept {
  start_ns_ = clock_.now_ns();
  next_wake_ns_ = start_ns_ + opt_.period_ns;
  Cycle c;
  while (!stop.load(std::memory_order_relaxed)) {
    std::int64_t receive_ns = 0;
    if (opt_.trigger == Trigger::kClock) {
      wait_clock(c);
      c.fresh = poll(receive_ns, std::int64_t{0});
      if (c.fresh) {
        c.state_receive_ns = receive_ns;
        lock_phase(c);
      }
    } else {
      const std::int64_t until =
          opt_.trigger == Trigger::kArrival ? next_wake_ns_ : clock_.now_ns() + opt_.state_wait_ns;
      c.fresh = wait_fresh(poll, until, receive_ns, stop);
      c.wake_ns = clock_.now_ns();
      c.state_receive_ns = c.fresh ? receive_ns : 0;
      c.planned_wake_ns = c.fresh ? receive_ns : (opt_.trigger == Trigger::kArrival ? until : c.wake_ns);
      c.deadline_ns = c.planned_wake_ns + opt_.period_ns;
      if (c.fresh) wake_hist_.record(c.wake_late_ns() * 1e-3);
      if (opt_.trigger == Trigger::kArrival) {
        if (c.fresh) next_wake_ns_ = receive_ns + opt_.period_ns + opt_.arrival_slack_ns;
        else advance_grid(c.wake_ns);  // the watchdog's grid
      }
    }
    if (stop.load(std::memory_order_relaxed)) break;
    c.index = cycles_++;
    if (!c.fresh) ++no_fresh_;
    const StepResult r = step(static_cast<const Cycle&>(c));
    if (r == StepResult::kStop) break;
    if (r == StepResult::kDone) finish(c);
  }
}

template <class Law>
const ExitReport& ControlLoop::run(ControlLink& link, Law&& law, const std::atomic<bool>& stop,
                                   LoopObserver* observer) noexcept {
  begin_run();
  bool have_state = false;
  int end_states = 0;  // consecutive states flagged kStatusEndOfRun
  auto poll = [&](std::int64_t& receive_ns, std::int64_t until_ns) {
    if (!link.receive(incoming_, until_ns)) return false;
    receive_ns = incoming_.receive_ns;
    return true;
  };
  auto step = [&](const Cycle& c) {
    const bool fresh = c.fresh;
    if (fresh && (incoming_.status & kStatusEndOfRun)) {  // the plant's end: nothing to act on
      end_state_ = incoming_;
      if (++end_states >= opt_.end_of_run_states) {
        report_.cause = ExitCause::kEndOfRun;
        return StepResult::kStop;
      }
      return StepResult::kIdle;
    }
    if (fresh) {
      end_states = 0;
      last_ = incoming_;
      have_state = true;
    }
    if (!have_state) {
      if (supervisor_.before_first_state(c.wake_ns).reaction == Reaction::kExit) {
        report_.cause = ExitCause::kNoFirstState;
        return StepResult::kStop;
      }
      return StepResult::kIdle;
    }
    StateView view;
    view.receive_ns = last_.receive_ns;
    view.finite = last_.finite;
    view.plant_fault = (last_.status & (kStatusPlantFault | kStatusSensorFault)) != 0;
    view.q = &last_.q;
    view.qd = &last_.qd;
    const std::int64_t age_ns = c.wake_ns - last_.receive_ns;
    unsigned reasons = supervisor_.assess(c.wake_ns, view);
    // kState (lockstep): the plant waits for this state's answer, so a fresh state is not stale
    // however late the loop wakes for it; only a missing state is (a cycle without a fresh one)
    if (opt_.trigger == Trigger::kState && fresh) reasons &= ~kStale;
    if ((reasons & kStale) && end_states > 0) {  // silent after its end of run: not a dead plant
      report_.cause = ExitCause::kEndOfRun;
      return StepResult::kStop;
    }
    bool stepped = false;
    if (reasons == kSafetyNone && fresh) {
      law(static_cast<const RobotState&>(last_), u_);
      stepped = true;
      ++report_.steps;
      if (!u_.allFinite()) {
        reasons |= kBadCommand;
        ++report_.bad_commands;
      }
    }
    const Verdict v = supervisor_.react(c.wake_ns, reasons);
    if (v.reaction == Reaction::kSafeStop || v.reaction == Reaction::kExit) {
      link.send(last_, CommandMode::kSafeStop, u_);
      record_safety_event(c, v, age_ns);
      if (v.reaction == Reaction::kExit) {  // one event longer than the grace period
        report_.cause = v.exit_cause;
        report_.exit_reasons = v.reasons;
        return StepResult::kStop;
      }
    } else if (fresh || opt_.trigger != Trigger::kState) {  // without a fresh state: the last command again
      link.send(last_, CommandMode::kRun, u_);
    }
    report_.state_age_us.record(age_ns * 1e-3);
    if (observer) {
      CycleReport r;
      r.cycle = &c;
      r.state = &last_;
      r.u = &u_;
      r.reaction = v.reaction;
      r.reasons = v.reasons;
      r.stepped = stepped;
      r.state_age_ns = age_ns;
      r.deadline_misses = misses_;
      r.safe_events = supervisor_.safe_events();
      observer->on_cycle(r);
    }
    return StepResult::kDone;
  };
  run_cycles(poll, step, stop);
  // leave the robot safe: zero input, answering the plant's end-of-run state when that ended the run
  const bool ended = report_.cause == ExitCause::kEndOfRun;
  if (have_state || ended)
    for (int i = 0; i < opt_.shutdown_commands; ++i) link.send(ended ? end_state_ : last_, CommandMode::kShutdown, u_);
  close_report();
  return report_;
}

}  // namespace peic::rt
