// The fixed-rate loop of a controller, as a library (after libfranka's
// Robot::control(callback)): the loop owns the timing -- the period, what
// starts a cycle, the phase lock to the plant, deadline misses, wake-up and
// step-time histograms -- and calls the user's step once per cycle. Time comes
// from an injected rt::Clock, so tests run it on a fake clock.
//
//   kArrival  (default) compute on arrival: a cycle as soon as a fresh state is
//             there, its deadline arrival + period. The clock is the watchdog:
//             when no state came by the previous cycle + period + arrival_slack_ns,
//             a cycle without one (the step sees the state age and so a stale
//             state), then one each period until a state arrives.
//   kClock    fixed rate on absolute deadlines; with phase_lock_ns > 0 the grid is
//             anchored phase_lock_ns after the earliest arrival of the first
//             phase_lock_samples states, so each cycle finds a fresh state.
//   kState    one cycle per fresh state (lockstep runs, where the plant waits);
//             after state_wait_ns without one, a cycle without a fresh state.
//             Deadline: arrival + period.
//
// poll(receive_ns, until_ns) may wait for a state until the absolute time
// until_ns (as lcm::StateListener::wait_newer does, woken by the receive
// thread); a poll that returns at once is called again every state_poll_ns.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>

#include "peic/rt/clock.hpp"
#include "peic/rt/histogram.hpp"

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

class ControlLoop {
 public:
  /// Validates the options (std::invalid_argument). The clock must outlive the loop.
  ControlLoop(const LoopOptions& options, Clock& clock);

  /// Runs until step returns kStop or `stop` is set.
  ///   poll(std::int64_t& receive_ns, std::int64_t until_ns) -> bool: true when a state
  ///     newer than at the last call is there (receive_ns: its arrival); the step then
  ///     reads it. It may wait for one until until_ns (never when until_ns is past).
  ///   step(const Cycle&) -> StepResult.
  /// Neither may block otherwise; the loop does not allocate.
  template <class Poll, class Step>
  void run(Poll&& poll, Step&& step, const std::atomic<bool>& stop) noexcept;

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

  LoopOptions opt_;
  Clock& clock_;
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
void ControlLoop::run(Poll&& poll, Step&& step, const std::atomic<bool>& stop) noexcept {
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

}  // namespace peic::rt
