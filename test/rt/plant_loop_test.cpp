// rt::PlantLoop on a fake clock: the real-time grid of substeps, the zero-order hold of
// the newest command, the command watchdog, the host-stall pause and catch-up, the
// lockstep wait and re-send, the device's silence (a lost state, then the sensor fault
// with zero input, the resume, the lost device), a device fault, and the end of run.
// No processes, no sleeps.
#include "peic/rt/plant_loop.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <vector>

#include "fake_clock.hpp"
#include "refused.hpp"

namespace peic::rt {
namespace {

constexpr std::int64_t kT = 2'500'000;  // 400 Hz
constexpr std::int64_t kUs = 1'000;
constexpr std::int64_t kMs = 1'000'000;
constexpr int kSubsteps = 5;

/// Two joints, one input; reading q = (0.1 k, 0) for read call k; every write kept.
struct FakeDevice final : Device {
  test::FakeClock& clock;
  std::function<bool(int)> answers = [](int) { return true; };  ///< by read call
  std::function<std::int64_t(int)> write_takes = [](int) { return std::int64_t{0}; };  ///< by write call
  int reads = 0, writes = 0;
  const char* broken = nullptr;
  int fault_after_writes = -1;
  struct Write {
    std::int64_t at_ns;
    double u;
  };
  std::vector<Write> written;
  explicit FakeDevice(test::FakeClock& c) : clock(c) { written.reserve(200000); }
  int num_joints() const noexcept override { return 2; }
  int num_inputs() const noexcept override { return 1; }
  bool read(DeviceReading& r, std::int64_t) noexcept override {
    const int k = reads++;
    if (!answers(k)) return false;
    r.q.setZero(2);
    r.qd.setZero(2);
    r.q[0] = 0.1 * k;
    r.status = 0;
    return true;
  }
  void write(const VecNd& u) noexcept override {
    clock.advance(write_takes(writes));
    ++writes;
    written.push_back({clock.now_ns(), u[0]});
  }
  const char* fault() noexcept override {
    return fault_after_writes >= 0 && writes >= fault_after_writes ? "broken on purpose" : nullptr;
  }
};

/// The controller's side: answers each state `delay_ns` after it went out, u = its sequence / 100,
/// unless answers(sequence) says otherwise; every publication kept.
struct FakePlantLink final : PlantLink {
  test::FakeClock& clock;
  std::int64_t delay_ns = 300 * kUs;
  std::function<bool(std::int64_t)> answers = [](std::int64_t) { return true; };
  CommandMode mode = CommandMode::kRun;
  struct Published {
    std::int64_t at_ns, sequence, utime;
    int status;
    bool repeat;
    double q0, u0;
  };
  std::vector<Published> published;
  std::vector<RobotCommand> pending;
  explicit FakePlantLink(test::FakeClock& c) : clock(c) {
    published.reserve(200000);
    pending.reserve(200000);
  }
  void publish(const RobotState& s, bool repeat) noexcept override {
    published.push_back({clock.now_ns(), s.sequence, s.utime, s.status, repeat, s.q.size() ? s.q[0] : 0.0,
                         s.u.size() ? s.u[0] : 0.0});
    if ((s.status & kStatusEndOfRun) || !answers(s.sequence)) return;
    RobotCommand c;
    c.sequence = s.sequence;
    c.receive_ns = clock.now_ns() + delay_ns;
    c.mode = mode;
    c.u.setConstant(1, s.sequence * 0.01);
    pending.push_back(c);
  }
  bool receive(RobotCommand& out) noexcept override {
    bool got = false;
    std::size_t keep = 0;
    for (std::size_t i = 0; i < pending.size(); ++i) {
      if (pending[i].receive_ns <= clock.now_ns()) {
        out = pending[i];  // the newest that has arrived
        got = true;
      } else {
        pending[keep++] = pending[i];
      }
    }
    pending.resize(keep);
    return got;
  }
  std::vector<Published> states(bool with_end = false) const {
    std::vector<Published> out;
    for (const Published& p : published)
      if (!p.repeat && (with_end || !(p.status & kStatusEndOfRun))) out.push_back(p);
    return out;
  }
};

PlantLoopOptions realtime_options(std::int64_t periods) {
  PlantLoopOptions o;
  o.period_ns = kT;
  o.substeps = kSubsteps;
  o.periods = periods;
  o.watchdog_ns = 20 * kMs;
  o.read_timeout_ns = 0;
  return o;
}

TEST(PlantLoop, RealtimeKeepsTheGridHoldsTheNewestCommandAndEndsWithThreeFlaggedStates) {
  test::FakeClock clock;
  FakeDevice device(clock);
  FakePlantLink link(clock);
  PlantLoop loop(realtime_options(100), clock);
  std::atomic<bool> stop{false};
  const std::int64_t t0 = clock.now_ns();
  const PlantReport& r = loop.run(device, link, stop);
  EXPECT_EQ(r.exit, PlantExit::kDone);
  EXPECT_EQ(r.periods_run, 100);
  ASSERT_EQ(device.written.size(), 100u * kSubsteps);
  const std::int64_t substep = kT / kSubsteps;
  for (int i = 0; i < 100 * kSubsteps; ++i) EXPECT_EQ(device.written[i].at_ns, t0 + (i + 1) * substep) << i;
  // state k at the start of period k, utime k T; its answer (300 us later) acts from the
  // first substep after it arrives: substep 0 (at 500 us) of period k on, until the next answer
  const std::vector<FakePlantLink::Published> s = link.states();
  ASSERT_EQ(s.size(), 100u);
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(s[k].sequence, k);
    EXPECT_EQ(s[k].utime, k * 2500);
    EXPECT_EQ(s[k].at_ns, t0 + k * kT);
    EXPECT_DOUBLE_EQ(s[k].q0, 0.1 * k);
    for (int j = 0; j < kSubsteps; ++j) EXPECT_DOUBLE_EQ(device.written[k * kSubsteps + j].u, k * 0.01);
    if (k > 0) {
      EXPECT_DOUBLE_EQ(s[k].u0, (k - 1) * 0.01);  // the input applied when it was read
    }
  }
  EXPECT_EQ(r.round_trip_us.count(), 100u);
  EXPECT_DOUBLE_EQ(r.round_trip_us.max(), 300.0);
  EXPECT_EQ(r.watchdog_trips, 0);
  EXPECT_EQ(r.host_stalls, 0);
  EXPECT_EQ(r.commands_applied, 100);
  // the end of run: the last reading again, flagged, the next sequence numbers
  const std::vector<FakePlantLink::Published> all = link.states(true);
  ASSERT_EQ(all.size(), 103u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(all[100 + i].status & kStatusEndOfRun);
    EXPECT_EQ(all[100 + i].sequence, 100 + i);
    EXPECT_DOUBLE_EQ(all[100 + i].q0, 9.9);
  }
}

TEST(PlantLoop, TheWatchdogZeroesTheInputOneSubstepAfterItsTimeoutAndACommandLiftsIt) {
  test::FakeClock clock;
  FakeDevice device(clock);
  FakePlantLink link(clock);
  link.answers = [](std::int64_t k) { return k < 20 || k >= 60; };  // silent for 40 periods (100 ms)
  PlantLoop loop(realtime_options(100), clock);
  std::atomic<bool> stop{false};
  const PlantReport& r = loop.run(device, link, stop);
  EXPECT_EQ(r.watchdog_trips, 1);
  // the last command (answering state 19) came at 19 T + 300 us; 20 ms later the first
  // substep whose check sees the silence zeroes the input
  const double last_cmd_ms = (19 * kT + 300 * kUs) * 1e-6;
  EXPECT_GT(r.last_trip.after_ms, 20.0);
  EXPECT_LE(r.last_trip.planned_after_ms, 20.0 + kT / kSubsteps * 1e-6);
  EXPECT_GT(r.last_trip.planned_after_ms, 20.0);
  const std::int64_t t0 = link.published.front().at_ns;
  for (const FakeDevice::Write& w : device.written) {
    const double t_ms = (w.at_ns - t0) * 1e-6;
    if (t_ms > last_cmd_ms + 20.0 + 0.5 && t_ms <= 60 * kT * 1e-6 + 0.3) {
      EXPECT_EQ(w.u, 0.0) << t_ms;
    }
  }
  // the states carry the flag while the input is the watchdog's, and lose it with the next command
  for (const FakePlantLink::Published& p : link.states()) {
    if (p.sequence >= 29 && p.sequence <= 60) {
      EXPECT_TRUE(p.status & kStatusWatchdogZeroInput) << p.sequence;
    }
    if (p.sequence < 28 || p.sequence > 61) {
      EXPECT_FALSE(p.status & kStatusWatchdogZeroInput) << p.sequence;
    }
  }
  EXPECT_GT(r.watchdog_periods, 30);
  EXPECT_LT(r.watchdog_periods, 35);
  EXPECT_DOUBLE_EQ(device.written.back().u, 0.99);
}

TEST(PlantLoop, AHostStallPausesTheWorldByWholePeriodsAndTheWatchdogWithIt) {
  test::FakeClock clock;
  FakeDevice device(clock);
  device.write_takes = [](int w) { return w == 30 * kSubsteps + 2 ? 50 * kMs : 0; };  // the host froze 50 ms
  FakePlantLink link(clock);
  PlantLoop loop(realtime_options(100), clock);
  std::atomic<bool> stop{false};
  const std::int64_t t0 = clock.now_ns();
  const PlantReport& r = loop.run(device, link, stop);
  EXPECT_EQ(r.host_stalls, 1);
  EXPECT_GE(r.longest_stall_ns, 50 * kMs - kT);
  EXPECT_EQ(r.paused_ns % kT, 0);
  EXPECT_GE(r.paused_ns, r.longest_stall_ns);
  EXPECT_EQ(r.watchdog_trips, 0);  // its clock paused too
  EXPECT_EQ(r.periods_run, 100);
  // after the stall the states go out on the grid again, shifted by the pause
  const std::vector<FakePlantLink::Published> s = link.states();
  EXPECT_EQ(s[40].at_ns, t0 + 40 * kT + r.paused_ns);
  EXPECT_EQ(s[99].at_ns - s[40].at_ns, 59 * kT);
}

TEST(PlantLoop, CatchUpSimulatesTheFrozenTimeAtOnce) {
  test::FakeClock clock;
  FakeDevice device(clock);
  device.write_takes = [](int w) { return w == 30 * kSubsteps + 2 ? 50 * kMs : 0; };
  FakePlantLink link(clock);
  PlantLoopOptions o = realtime_options(100);
  o.stall_policy = StallPolicy::kCatchUp;
  PlantLoop loop(o, clock);
  std::atomic<bool> stop{false};
  const std::int64_t t0 = clock.now_ns();
  const PlantReport& r = loop.run(device, link, stop);
  EXPECT_EQ(r.host_stalls, 1);
  EXPECT_EQ(r.paused_ns, 0);
  EXPECT_GE(r.late_periods, 15);  // 50 ms = 20 periods, less the stall threshold
  EXPECT_EQ(link.states()[99].at_ns, t0 + 99 * kT);  // back on the wall-clock grid
}

TEST(PlantLoop, LockstepWaitsForTheAnswerResendsALostStateAndEndsWhenTheControllerIsSilent) {
  test::FakeClock clock;
  FakeDevice device(clock);
  FakePlantLink link(clock);
  int asked = 0;
  // state 10's first answer is lost; the re-sent state is answered; from state 50 on nothing
  link.answers = [&](std::int64_t k) { return k < 50 && !(k == 10 && asked++ == 0); };
  PlantLoopOptions o = realtime_options(1000);
  o.pacing = Pacing::kLockstep;
  o.watchdog_ns = 1000 * kMs;
  o.silence_exit_ns = 3000 * kMs;
  PlantLoop loop(o, clock);
  std::atomic<bool> stop{false};
  const PlantReport& r = loop.run(device, link, stop);
  EXPECT_EQ(r.exit, PlantExit::kControllerSilent);
  int resends = 0;
  for (const FakePlantLink::Published& p : link.published)
    if (p.repeat) {
      ++resends;
      if (p.sequence == 10) {
        EXPECT_GE(p.at_ns - link.states()[10].at_ns, 5 * kMs);
      }
    }
  EXPECT_GE(resends, 1);
  // every state up to 49 answered before the period ran: the input of period k is answer k
  for (int k = 0; k < 50; ++k)
    for (int j = 0; j < kSubsteps; ++j) EXPECT_DOUBLE_EQ(device.written[k * kSubsteps + j].u, k * 0.01);
  // then the watchdog's zero each period, and the exit after the silence: no end of run
  EXPECT_GT(r.watchdog_periods, 0);
  for (const FakePlantLink::Published& p : link.published) EXPECT_FALSE(p.status & kStatusEndOfRun);
  EXPECT_LT(r.periods_run, 1000);
}

TEST(PlantLoop, ASilentDeviceIsALostStateThenASensorFaultWithZeroInputThenResumes) {
  test::FakeClock clock;
  FakeDevice device(clock);
  device.answers = [](int k) { return k < 10 || k >= 20; };  // silent for 10 periods
  FakePlantLink link(clock);
  // the controller's safe stop: it answers the flagged states with zero input
  PlantLoop loop(realtime_options(60), clock);
  std::atomic<bool> stop{false};
  const PlantReport& r = loop.run(device, link, stop);
  EXPECT_EQ(r.exit, PlantExit::kDone);
  EXPECT_EQ(r.readings_missed, 10);
  ASSERT_EQ(r.sensor_faults, 1);
  const SensorOutage& o = r.outages[0];
  EXPECT_DOUBLE_EQ(o.t_s, 9 * 0.0025);
  EXPECT_DOUBLE_EQ(o.planned_ms, 2 * kT * 1e-6);  // the second period without a reading
  EXPECT_DOUBLE_EQ(o.flagged_ms, 2 * kT * 1e-6);
  EXPECT_TRUE(o.resumed);
  EXPECT_EQ(o.periods, 10);
  // period 10: nothing published (a lost state); 11..19: the last reading flagged; 20 on: fresh
  std::vector<std::int64_t> flagged, missing;
  const std::vector<FakePlantLink::Published> s = link.states();
  for (int k = 0, i = 0; k < 60; ++k) {
    if (i < static_cast<int>(s.size()) && s[i].sequence == k) {
      if (s[i].status & kStatusSensorFault) {
        flagged.push_back(k);
        EXPECT_DOUBLE_EQ(s[i].q0, 0.9);  // the last reading
      }
      ++i;
    } else {
      missing.push_back(k);
    }
  }
  EXPECT_EQ(missing, std::vector<std::int64_t>{10});
  EXPECT_EQ(flagged, (std::vector<std::int64_t>{11, 12, 13, 14, 15, 16, 17, 18, 19}));
  // zero input from the flagged period on, though the controller's answers asked for more
  for (int w = 11 * kSubsteps; w < 20 * kSubsteps; ++w) EXPECT_EQ(device.written[w].u, 0.0) << w;
  EXPECT_DOUBLE_EQ(device.written[25 * kSubsteps].u, 0.25);  // resumed
}

TEST(PlantLoop, ASafeStopAnsweringTheSensorFaultIsTimedAndADeviceThatStaysSilentEndsTheRun) {
  test::FakeClock clock;
  FakeDevice device(clock);
  device.answers = [](int k) { return k < 10; };
  FakePlantLink link(clock);
  link.mode = CommandMode::kSafeStop;  // a controller that answers with zero input
  PlantLoopOptions o = realtime_options(1000);
  o.device_lost_ns = 100 * kMs;
  PlantLoop loop(o, clock);
  std::atomic<bool> stop{false};
  const PlantReport& r = loop.run(device, link, stop);
  EXPECT_EQ(r.exit, PlantExit::kDeviceLost);
  EXPECT_EQ(r.periods_run, 9 + 41 + 1);  // the last reading at period 9, lost 100 ms (40 periods) later
  ASSERT_EQ(r.sensor_faults, 1);
  EXPECT_FALSE(r.outages[0].resumed);
  EXPECT_DOUBLE_EQ(r.outages[0].safe_command_ms, 2 * kT * 1e-6 + 0.3);  // the answer to the flagged state 11
  for (const FakePlantLink::Published& p : link.published) EXPECT_FALSE(p.status & kStatusEndOfRun);
}

TEST(PlantLoop, ADeviceFaultEndsTheRunWithOneFlaggedState) {
  test::FakeClock clock;
  FakeDevice device(clock);
  device.fault_after_writes = 10 * kSubsteps;
  FakePlantLink link(clock);
  PlantLoop loop(realtime_options(100), clock);
  std::atomic<bool> stop{false};
  const PlantReport& r = loop.run(device, link, stop);
  EXPECT_EQ(r.exit, PlantExit::kPlantFault);
  EXPECT_STREQ(r.fault, "broken on purpose");
  ASSERT_EQ(link.published.size(), 11u);
  EXPECT_TRUE(link.published.back().status & kStatusPlantFault);
  EXPECT_EQ(link.published.back().sequence, 10);
}

TEST(PlantLoop, NoPeriodsIsOnlyTheEndOfRun) {
  test::FakeClock clock;
  FakeDevice device(clock);
  FakePlantLink link(clock);
  PlantLoop loop(realtime_options(0), clock);
  std::atomic<bool> stop{false};
  const PlantReport& r = loop.run(device, link, stop);
  EXPECT_EQ(r.periods_run, 0);
  ASSERT_EQ(link.published.size(), 3u);
  for (const FakePlantLink::Published& p : link.published) EXPECT_TRUE(p.status & kStatusEndOfRun);
}

TEST(PlantLoopOptions, BadValuesAreRefusedWithTheFieldNamed) {
  const auto refused = [](const PlantLoopOptions& o, const char* field) { test::expect_refused(o, field); };
  PlantLoopOptions o;
  o.substeps = 3;  // does not divide 2.5 ms
  o.period_ns = 2'500'001;
  refused(o, "substeps");
  o = PlantLoopOptions();
  o.watchdog_ns = 0;
  refused(o, "watchdog_ns");
  o = PlantLoopOptions();
  o.read_timeout_ns = o.period_ns;
  refused(o, "read_timeout_ns");
  o = PlantLoopOptions();
  o.missing_readings_fault = 0;
  refused(o, "missing_readings_fault");
  o = PlantLoopOptions();
  o.periods = -2;
  refused(o, "periods");
}

}  // namespace
}  // namespace peic::rt
