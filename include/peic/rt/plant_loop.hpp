// The plant's (or a device driver's) loop, as a library: each period it reads the
// robot's sensors through an rt::Device, publishes the state through an
// rt::PlantLink, takes the newest command and applies it with a zero-order hold,
// `substeps` device writes a period. It owns
//   * pacing: kRealtime -- each substep on its own absolute time of the clock (a late
//     one is caught up, not skipped); kLockstep -- a period only when the command
//     answering its state came (re-sending the state now and then), for
//     deterministic simulated runs;
//   * the command watchdog (an amplifier's): no fresh command for watchdog_ns -> zero
//     input, flagged kStatusWatchdogZeroInput, until the next command;
//   * the host-stall pause (kRealtime, a simulation): a substep later than stall_ns
//     means the host itself froze; kPause shifts plant time and the watchdog by whole
//     periods, kCatchUp simulates the frozen time at once;
//   * the device's silence: a period without a reading publishes nothing (a lost
//     state: the controller holds); missing_readings_fault periods in a row -> the
//     last reading published flagged kStatusSensorFault and zero input (the driver's
//     own safe stop) until readings come back; none for device_lost_ns -> the run ends;
//   * the end of run: the last state again, flagged kStatusEndOfRun, end_of_run_states
//     times (the next sequence numbers), so that the controller stops instead of
//     taking the silence for a dead plant.
// Times are the injected rt::Clock's. run() neither allocates nor throws.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "peic/rt/clock.hpp"
#include "peic/rt/device.hpp"
#include "peic/rt/histogram.hpp"
#include "peic/rt/link.hpp"

namespace peic::rt {

enum class Pacing { kRealtime, kLockstep };
enum class StallPolicy { kPause, kCatchUp };

struct PlantLoopOptions {
  std::int64_t period_ns = 2'500'000;
  int substeps = 1;             ///< device writes per period (a simulation's physics steps), each paced
  Pacing pacing = Pacing::kRealtime;
  std::int64_t periods = -1;    ///< periods to run (-1: until stopped; 0: none, only the end of run)
  std::int64_t watchdog_ns = 20'000'000;         ///< no fresh command this long -> zero input
  std::int64_t stall_ns = 10'000'000;            ///< kRealtime: a substep this late means the host stalled
  StallPolicy stall_policy = StallPolicy::kPause;
  std::int64_t resend_ns = 5'000'000;            ///< kLockstep: re-send the state this often while waiting
  std::int64_t silence_exit_ns = 5'000'000'000;  ///< kLockstep: no command this long -> the run ends
  std::int64_t lockstep_poll_ns = 10'000;        ///< kLockstep: how often to look for the command
  std::int64_t read_timeout_ns = 500'000;        ///< longest wait of Device::read for a reading
  int missing_readings_fault = 2;                ///< periods without a reading in a row -> sensor fault
  std::int64_t device_lost_ns = 1'000'000'000;   ///< no reading this long -> the run ends
  int end_of_run_states = 3;

  /// Throws std::invalid_argument naming the field and what it needs.
  void validate() const;
};

/// Why the plant loop ended.
enum class PlantExit {
  kDone,              ///< its periods run, or stopped
  kControllerSilent,  ///< kLockstep: no command for silence_exit_ns
  kPlantFault,        ///< Device::fault() (PlantReport::fault says why)
  kDeviceLost,        ///< no reading for device_lost_ns
};

/// A watchdog trip on the loop's clock: plant time, time since the last command, and the
/// same from the check's planned time (its substep's place on the grid).
struct WatchdogTrip {
  double t_s = -1, after_ms = -1, planned_after_ms = -1;
};

/// One sensor fault (the device silent for missing_readings_fault periods or more), on the
/// loop's clock, from the last reading it had.
struct SensorOutage {
  double t_s = 0;              ///< plant time of the last reading
  double planned_ms = 0;       ///< to the end of the flagging period's wait for a reading, as planned
                               ///< (its start + read_timeout_ns): the schedule
  double flagged_ms = 0;       ///< to that period's flagged state going out (zero input from then on)
  double safe_command_ms = -1; ///< to the first safe-stop command received after the last reading (-1: none)
  std::int64_t periods = 0;    ///< periods without a reading
  bool resumed = false;        ///< readings came back
};

struct PlantReport {
  PlantExit exit = PlantExit::kDone;
  const char* fault = nullptr;  ///< kPlantFault: the device's reason
  std::int64_t periods_run = 0, commands_applied = 0;
  std::int64_t watchdog_periods = 0, watchdog_trips = 0;  ///< periods with the watchdog's zero; its trips
  WatchdogTrip first_trip, last_trip;
  LatencyHistogram round_trip_us;      ///< state published -> the command echoing it received
  LatencyHistogram step_lateness_us;   ///< kRealtime: how late each substep began
  std::int64_t host_stalls = 0, stalled_ns = 0, longest_stall_ns = 0, paused_ns = 0;
  std::int64_t late_periods = 0;       ///< kRealtime: periods begun a period or more late
  std::int64_t readings_missed = 0, sensor_faults = 0;
  static constexpr int kOutagesKept = 16;
  SensorOutage outages[kOutagesKept] = {};  ///< the first min(sensor_faults, kOutagesKept)
};

/// Something the plant loop tells the program around it (messages, evaluation records).
enum class PlantEvent { kWatchdogTrip, kHostStall, kSensorFault, kSensorBack, kControllerSilent, kDeviceLost, kDeviceFault };

/// Hooks into run(), on the real-time path: no blocking, no exception.
class PlantObserver {
 public:
  virtual ~PlantObserver() = default;
  /// State k is about to go out; may alter it (fault injection). The loop keeps its own reading.
  virtual void before_publish(std::int64_t k, RobotState& state) noexcept {}
  /// State k went out.
  virtual void published(std::int64_t k, const RobotState& state) noexcept {}
  /// Period k's device writes are done.
  virtual void period_done(std::int64_t k) noexcept {}
  /// e happened in period k; ns: how long (a stall's lateness, a silence, a watchdog's silence).
  virtual void event(PlantEvent e, std::int64_t k, std::int64_t ns) noexcept {}
};

class PlantLoop {
 public:
  /// Validates the options (std::invalid_argument). The clock must outlive the loop.
  PlantLoop(const PlantLoopOptions& options, Clock& clock);

  /// Runs until its periods are done, `stop` is set, or an exit of PlantExit. The device and
  /// the link must fit each other (num_joints states, num_inputs commands).
  const PlantReport& run(Device& device, PlantLink& link, const std::atomic<bool>& stop,
                         PlantObserver* observer = nullptr) noexcept;

  const PlantLoopOptions& options() const noexcept { return opt_; }
  const PlantReport& report() const noexcept { return report_; }

 private:
  static constexpr int kSent = 1024;  // publication times kept for the round trip
  bool publish_state(std::int64_t k, std::int64_t planned_ns) noexcept;
  bool take_command(std::int64_t answering) noexcept;
  bool watchdog(std::int64_t k, std::int64_t planned_ns) noexcept;
  void run_lockstep_period(std::int64_t k, bool published) noexcept;
  void run_realtime_period(std::int64_t k) noexcept;

  PlantLoopOptions opt_;
  Clock& clock_;
  PlantReport report_;
  Device* device_ = nullptr;
  PlantLink* link_ = nullptr;
  PlantObserver* observer_ = nullptr;
  const std::atomic<bool>* stop_ = nullptr;
  DeviceReading reading_;
  RobotState state_;
  RobotCommand command_;
  VecNd u_;
  int status_ = 0, missing_ = 0;
  bool have_reading_ = false;
  std::int64_t t_start_ns_ = 0, last_cmd_ns_ = 0, last_reading_ns_ = 0, last_reading_k_ = 0, last_answered_ = -1;
  std::int64_t safe_command_ns_ = -1;  // the first safe-stop command since the last reading
  bool in_stall_ = false;
  std::array<std::int64_t, kSent> sent_ns_{};
};

}  // namespace peic::rt
