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
}

ControlLoop::ControlLoop(const LoopOptions& options, Clock& clock) : opt_((options.validate(), options)), clock_(clock) {}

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
