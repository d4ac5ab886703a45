#include "peic/rt/control_loop.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace peic::rt {

void LoopOptions::validate() const {
  auto need = [](bool ok, const char* field, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("LoopOptions.") + field + ": " + what);
  };
  need(period_ns > 0, "period_ns", "must be > 0 (1e9 / rate_hz)");
  need(arrival_slack_ns >= 0 && arrival_slack_ns < period_ns, "arrival_slack_ns",
       "must be in [0, period_ns) (how late a state may be; half a period is a good start)");
  need(phase_lock_ns >= 0 && phase_lock_ns < period_ns, "phase_lock_ns", "must be in [0, period_ns) (0: free-running)");
  need(phase_lock_samples >= 1, "phase_lock_samples", "must be >= 1");
  need(state_wait_ns > 0, "state_wait_ns", "must be > 0 (the stale time: how long to wait for a state)");
  need(state_poll_ns > 0 && state_poll_ns <= state_wait_ns, "state_poll_ns", "must be in (0, state_wait_ns]");
  need(max_wait_ns > 0, "max_wait_ns", "must be > 0 (how soon a waiting loop sees the stop flag)");
  need(end_of_run_states >= 1, "end_of_run_states", "must be >= 1 (2: one corrupted status bit ends nothing)");
  need(shutdown_commands >= 0, "shutdown_commands", "must be >= 0");
}

ControlLoop::ControlLoop(const LoopOptions& options, const SafetyOptions& safety, Clock& clock)
    : opt_((options.validate(), options)), supervisor_(safety, 0), clock_(clock) {}

void ControlLoop::record_safety_event(const Cycle& c, const Verdict& v, std::int64_t age_ns) noexcept {
  const std::int64_t n = supervisor_.safe_events();
  if (n < 1 || n > ExitReport::kEventsKept) return;
  SafetyEventRecord& e = report_.events[n - 1];
  if (e.cycles++ > 0) return;
  // the event's first cycle: its reaction, on this loop's clock
  e.t_s = last_.utime * 1e-6;
  e.reasons = v.reasons;
  e.reaction_ms = (clock_.now_ns() - last_.receive_ns) * 1e-6;
  e.wake_late_ms = c.wake_late_ns() * 1e-6;
  e.planned_ms = (c.planned_wake_ns - last_.receive_ns) * 1e-6;  // the loop's plan for this cycle
  e.age_ms = age_ns * 1e-6;                                       // the state's age it saw
}

void ControlLoop::begin_run() noexcept {
  report_ = ExitReport{};
  supervisor_.restart(clock_.now_ns());
  u_.setZero(0);
}

void ControlLoop::close_report() noexcept {
  ExitReport& r = report_;
  r.cycles = cycles_;
  r.deadline_misses = misses_;
  r.skipped_periods = skipped_;
  r.cycles_without_fresh_state = no_fresh_;
  r.safe_events = supervisor_.safe_events();
  r.safe_cycles = supervisor_.safe_cycles();
  r.reasons_seen = supervisor_.reasons_seen();
  r.wake_latency_us = wake_hist_;
  r.step_us = step_hist_;
}

void ControlLoop::wait_clock(Cycle& c) noexcept {
  clock_.sleep_until(next_wake_ns_);
  c.planned_wake_ns = next_wake_ns_;
  c.wake_ns = clock_.now_ns();
  c.deadline_ns = c.planned_wake_ns + opt_.period_ns;
  advance_grid(c.wake_ns);
  wake_hist_.record(c.wake_late_ns() * 1e-3);
}

void ControlLoop::advance_grid(std::int64_t now_ns) noexcept {
  next_wake_ns_ += opt_.period_ns;
  if (now_ns >= next_wake_ns_) {  // overran whole periods: stay on the grid, skip them
    const std::int64_t behind = (now_ns - next_wake_ns_) / opt_.period_ns + 1;
    skipped_ += behind;
    next_wake_ns_ += behind * opt_.period_ns;
  }
}

// The plant and this loop run at the same rate on the same clock: anchor the
// grid just after the plant's publications -- on the first state, and again
// whenever one of the first phase_lock_samples states arrives earlier in the
// period (start-up delays make the first states late; the earliest arrival is
// the plant's own phase).
void ControlLoop::lock_phase(const Cycle& c) noexcept {
  if (opt_.phase_lock_ns <= 0 || phase_samples_ > opt_.phase_lock_samples) return;
  const std::int64_t T = opt_.period_ns;
  if (!phase_anchored_) phase_ref_ns_ = c.state_receive_ns;
  std::int64_t d = (c.state_receive_ns - phase_ref_ns_) % T;
  if (d > T / 2) d -= T;
  if (d < -T / 2) d += T;
  const bool earlier = d < phase_min_ns_;
  phase_min_ns_ = std::min(phase_min_ns_, d);
  if (!phase_anchored_ || earlier) {
    const std::int64_t anchor = phase_ref_ns_ + phase_min_ns_ + opt_.phase_lock_ns;
    next_wake_ns_ = anchor + ((c.wake_ns - anchor) / T + 1) * T;
  }
  phase_anchored_ = true;
  ++phase_samples_;
}

void ControlLoop::finish(const Cycle& c) noexcept {
  const std::int64_t done_ns = clock_.now_ns();
  if (done_ns > c.deadline_ns) ++misses_;
  step_hist_.record((done_ns - c.wake_ns) * 1e-3);
}

}  // namespace peic::rt
