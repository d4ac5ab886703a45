#include "peic/rt/plant_loop.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace peic::rt {

void PlantLoopOptions::validate() const {
  auto need = [](bool ok, const char* field, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("PlantLoopOptions.") + field + ": " + what);
  };
  need(period_ns > 0, "period_ns", "must be > 0 (1e9 / rate_hz)");
  need(substeps >= 1 && period_ns % substeps == 0, "substeps", "must be >= 1 and divide period_ns");
  need(periods >= -1, "periods", "must be >= 0, or -1: until stopped");
  need(watchdog_ns > 0, "watchdog_ns", "must be > 0 (a few periods; an amplifier's watchdog)");
  need(stall_ns > 0, "stall_ns", "must be > 0");
  need(resend_ns > 0, "resend_ns", "must be > 0");
  need(silence_exit_ns > 0, "silence_exit_ns", "must be > 0");
  need(lockstep_poll_ns > 0, "lockstep_poll_ns", "must be > 0");
  need(read_timeout_ns >= 0 && read_timeout_ns < period_ns, "read_timeout_ns", "must be in [0, period_ns)");
  need(missing_readings_fault >= 1, "missing_readings_fault", "must be >= 1 (periods)");
  need(device_lost_ns > 0, "device_lost_ns", "must be > 0");
  need(end_of_run_states >= 0, "end_of_run_states", "must be >= 0 (3: a lost datagram does not matter)");
}

PlantLoop::PlantLoop(const PlantLoopOptions& options, Clock& clock) : opt_((options.validate(), options)), clock_(clock) {}

// State k from a fresh reading. A period without one publishes nothing (a lost state),
// until missing_readings_fault in a row: then the last reading, flagged, and zero input.
// Returns whether a state went out.
bool PlantLoop::publish_state(std::int64_t k, std::int64_t planned_ns) noexcept {
  const std::int64_t T = opt_.period_ns;
  const bool fresh = device_->read(reading_, clock_.now_ns() + opt_.read_timeout_ns);
  const std::int64_t now = clock_.now_ns();
  if (fresh) {
    if (missing_ >= opt_.missing_readings_fault) {  // the device is back
      if (report_.sensor_faults <= PlantReport::kOutagesKept) {
        SensorOutage& o = report_.outages[report_.sensor_faults - 1];
        o.periods = missing_;
        o.resumed = true;
      }
      if (observer_) observer_->event(PlantEvent::kSensorBack, k, now - last_reading_ns_);
      status_ &= ~kStatusSensorFault;
    }
    missing_ = 0;
    have_reading_ = true;
    last_reading_ns_ = now;
    last_reading_k_ = k;
    safe_command_ns_ = -1;
  } else {
    ++report_.readings_missed;
    if (!have_reading_) return false;  // nothing to publish yet (the silence counts from the first reading)
    if (++missing_ < opt_.missing_readings_fault) return false;  // a lost state: the controller holds
    if (missing_ == opt_.missing_readings_fault) {
      ++report_.sensor_faults;
      if (report_.sensor_faults <= PlantReport::kOutagesKept) {
        SensorOutage& o = report_.outages[report_.sensor_faults - 1];
        o.t_s = last_reading_k_ * (T * 1e-9);
        // the schedule: this period's start plus its wait for a reading
        o.planned_ms = (planned_ns + opt_.read_timeout_ns - last_reading_ns_) * 1e-6;
        o.flagged_ms = (now - last_reading_ns_) * 1e-6;
        if (safe_command_ns_ >= 0) o.safe_command_ms = (safe_command_ns_ - last_reading_ns_) * 1e-6;
      }
      if (observer_) observer_->event(PlantEvent::kSensorFault, k, now - last_reading_ns_);
    } else if (report_.sensor_faults <= PlantReport::kOutagesKept) {
      report_.outages[report_.sensor_faults - 1].periods = missing_;
    }
    status_ |= kStatusSensorFault;
    u_.setZero();  // the driver's own safe stop: no input on a robot it cannot see
  }
  state_.utime = k * (T / 1000);
  state_.sequence = k;
  state_.status = status_ | (fresh ? reading_.status : 0);
  state_.finite = reading_.q.allFinite() && reading_.qd.allFinite();
  state_.q = reading_.q;
  state_.qd = reading_.qd;
  state_.u = u_;
  sent_ns_[k % kSent] = clock_.now_ns();
  if (observer_) observer_->before_publish(k, state_);
  link_->publish(state_, false);
  if (observer_) observer_->published(k, state_);
  return true;
}

// The newest command; true if it answers state `answering` (or a later one).
bool PlantLoop::take_command(std::int64_t answering) noexcept {
  if (!link_->receive(command_)) return false;
  const RobotCommand& c = command_;
  last_cmd_ns_ = c.receive_ns;
  // the first command echoing a state (a controller re-sends its last answer when no new
  // state came: not a round trip of its own)
  if (c.sequence > last_answered_ && c.sequence <= answering && answering - c.sequence < kSent)
    if (const std::int64_t t0 = sent_ns_[c.sequence % kSent]; t0 > 0 && c.receive_ns >= t0) {
      report_.round_trip_us.record((c.receive_ns - t0) * 1e-3);
      last_answered_ = c.sequence;
    }
  if (missing_ > 0 && c.mode == CommandMode::kSafeStop && safe_command_ns_ < 0) {  // the first since the last reading
    safe_command_ns_ = c.receive_ns;
    if (missing_ >= opt_.missing_readings_fault && report_.sensor_faults <= PlantReport::kOutagesKept)
      report_.outages[report_.sensor_faults - 1].safe_command_ms = (c.receive_ns - last_reading_ns_) * 1e-6;
  }
  const bool run = c.mode == CommandMode::kRun && missing_ < opt_.missing_readings_fault;
  for (int i = 0; i < u_.size(); ++i) u_[i] = run && i < c.u.size() ? c.u[i] : 0.0;
  ++report_.commands_applied;
  status_ &= ~kStatusWatchdogZeroInput;
  return c.sequence >= answering;
}

// Watchdog trips on this loop's clock: the first and the last one's time after the last
// command (a trip at the start, before the controller's first command, is the first), and
// the last one's from the check's planned time, which the schedule fixes and a late wake-up
// does not move.
bool PlantLoop::watchdog(std::int64_t k, std::int64_t planned_ns) noexcept {
  const std::int64_t silent_ns = clock_.now_ns() - last_cmd_ns_;
  if (silent_ns <= opt_.watchdog_ns) return false;
  if (!(status_ & kStatusWatchdogZeroInput)) {
    const double t = k * (opt_.period_ns * 1e-9);
    if (report_.watchdog_trips++ == 0) report_.first_trip = {t, silent_ns * 1e-6, -1.0};
    report_.last_trip = {t, silent_ns * 1e-6, (planned_ns - last_cmd_ns_) * 1e-6};
    if (observer_) observer_->event(PlantEvent::kWatchdogTrip, k, silent_ns);
  }
  u_.setZero();
  status_ |= kStatusWatchdogZeroInput;
  return true;
}

// Lockstep: wait for the command answering state k, re-sending the state now and then in
// case it was lost; zero the input when silent.
void PlantLoop::run_lockstep_period(std::int64_t k, bool published) noexcept {
  const std::int64_t sent = clock_.now_ns();
  std::int64_t resend = sent + opt_.resend_ns;
  bool answered = false;
  while (published && !stop_->load(std::memory_order_relaxed) && !(answered = take_command(k))) {
    const std::int64_t now = clock_.now_ns();
    if (now - sent > opt_.watchdog_ns) break;
    if (now > resend) {
      link_->publish(state_, true);
      resend = now + opt_.resend_ns;
    }
    clock_.sleep_until(now + opt_.lockstep_poll_ns);
  }
  if (!answered) {
    if (watchdog(k, clock_.now_ns())) ++report_.watchdog_periods;
    if (clock_.now_ns() - last_cmd_ns_ > opt_.silence_exit_ns) {
      report_.exit = PlantExit::kControllerSilent;
      if (observer_) observer_->event(PlantEvent::kControllerSilent, k, clock_.now_ns() - last_cmd_ns_);
      return;
    }
  }
  for (int j = 0; j < opt_.substeps; ++j) device_->write(u_);
}

// Real time: substep j of period k at its own time on the grid; the newest command takes
// effect at the next substep after it arrives. A late substep is caught up, not skipped:
// plant time stays locked to the clock and states go out on the same grid every period;
// only a host stall pauses the grid, by whole periods.
void PlantLoop::run_realtime_period(std::int64_t k) noexcept {
  const int S = opt_.substeps;
  const std::int64_t substep_ns = opt_.period_ns / S;
  bool zeroed = false;
  for (int j = 0; j < S; ++j) {
    std::int64_t target = t_start_ns_ + (k * S + j + 1) * substep_ns;
    if (clock_.now_ns() < target) clock_.sleep_until(target);
    const std::int64_t late_ns = clock_.now_ns() - target;
    report_.step_lateness_us.record(late_ns * 1e-3);
    if (j == 0 && late_ns > opt_.period_ns) ++report_.late_periods;  // a period or more late
    const bool stalled = late_ns > opt_.stall_ns;
    if (stalled && !in_stall_) {  // a stall's onset (catch-up stays late for a while)
      ++report_.host_stalls;
      report_.stalled_ns += late_ns;
      report_.longest_stall_ns = std::max(report_.longest_stall_ns, late_ns);
      if (observer_) observer_->event(PlantEvent::kHostStall, k, late_ns);
      if (opt_.stall_policy == StallPolicy::kPause) {
        // Plant time resumes where it stopped, on the same period grid (whole periods:
        // the controller's phase lock stays valid), and so does the watchdog.
        const std::int64_t pause_ns = (late_ns + opt_.period_ns - 1) / opt_.period_ns * opt_.period_ns;
        t_start_ns_ += pause_ns;
        last_cmd_ns_ += pause_ns;
        report_.paused_ns += pause_ns;
        target += pause_ns;
        clock_.sleep_until(target);
      }
    }
    in_stall_ = stalled && opt_.stall_policy != StallPolicy::kPause;
    take_command(k);
    zeroed |= watchdog(k, target);
    device_->write(u_);
  }
  if (zeroed) ++report_.watchdog_periods;
}

const PlantReport& PlantLoop::run(Device& device, PlantLink& link, const std::atomic<bool>& stop,
                                  PlantObserver* observer) noexcept {
  report_ = PlantReport{};
  device_ = &device;
  link_ = &link;
  observer_ = observer;
  stop_ = &stop;
  status_ = missing_ = 0;
  have_reading_ = in_stall_ = false;
  last_answered_ = safe_command_ns_ = -1;
  sent_ns_.fill(0);
  u_.setZero(device.num_inputs());
  reading_.q.setZero(device.num_joints());
  reading_.qd.setZero(device.num_joints());
  last_cmd_ns_ = t_start_ns_ = clock_.now_ns();  // the start of the run counts as "fresh"
  last_reading_ns_ = t_start_ns_;
  for (std::int64_t k = 0; (opt_.periods < 0 || k < opt_.periods) && !stop.load(std::memory_order_relaxed); ++k) {
    report_.periods_run = k + 1;
    const std::int64_t planned = opt_.pacing == Pacing::kRealtime ? t_start_ns_ + k * opt_.period_ns : clock_.now_ns();
    const bool published = publish_state(k, planned);
    if (clock_.now_ns() - last_reading_ns_ > opt_.device_lost_ns) {
      report_.exit = PlantExit::kDeviceLost;
      if (observer_) observer_->event(PlantEvent::kDeviceLost, k, clock_.now_ns() - last_reading_ns_);
      break;
    }
    if (opt_.pacing == Pacing::kLockstep) {
      run_lockstep_period(k, published);
      if (report_.exit != PlantExit::kDone) break;
    } else {
      run_realtime_period(k);
    }
    if (observer_) observer_->period_done(k);
    if (const char* why = device.fault()) {
      report_.exit = PlantExit::kPlantFault;
      report_.fault = why;
      status_ |= kStatusPlantFault;
      publish_state(k + 1, clock_.now_ns());
      if (observer_) observer_->event(PlantEvent::kDeviceFault, k, 0);
      break;
    }
  }
  if (report_.exit == PlantExit::kDone) {
    // End of run: the last state again, flagged, so that the controller stops instead of taking
    // the silence for a dead plant; the next sequence numbers (a receiver ignores a repeated
    // one), in case a datagram is lost. The reading as it was, without an injected fault.
    state_.status = status_ | kStatusEndOfRun;
    state_.q = reading_.q;
    state_.qd = reading_.qd;
    state_.finite = reading_.q.allFinite() && reading_.qd.allFinite();
    for (int i = 0; i < opt_.end_of_run_states; ++i) {
      ++state_.sequence;
      link.publish(state_, false);
    }
  }
  return report_;
}

}  // namespace peic::rt
