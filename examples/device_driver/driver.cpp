// peic_device_driver: a robot behind a serial port as the plant side of a peic run.
// A skeleton to fill in: the two functions under "YOUR RIG" below -- read the
// encoders, write the amplifier -- speak this example's microcontroller protocol
// (serial_protocol.hpp); replace them with your rig's. Everything else is peic's:
// rt::PlantLoop paces the periods on CLOCK_MONOTONIC, zeroes the input when the
// controller falls silent (the command watchdog), turns a silent device into a lost
// state and then a flagged sensor fault with zero input, and ends the run with the
// end-of-run states; lcm::LcmPlantLink carries state and command to and from
// peic_controller. The experiment file gives the rate, the robot and the safety:
// and realtime: settings; the flags override them. See README.md beside this file.
#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "common/cli.hpp"
#include "common/lcm_cli.hpp"
#include "common/summary_json.hpp"
#include "peic/core/error.hpp"
#include "peic/core/run_settings.hpp"
#include "peic/lcm/links.hpp"
#include "peic/rt/device.hpp"
#include "peic/rt/doorbell.hpp"
#include "peic/rt/mailbox.hpp"
#include "peic/rt/histogram.hpp"
#include "peic/rt/periodic_clock.hpp"
#include "peic/rt/plant_loop.hpp"
#include "peic/rt/realtime.hpp"
#include "serial_protocol.hpp"

namespace {

const char* kUsage =
    "usage: peic_device_driver --config EXPERIMENT.yaml --port TTY [options]\n"
    "Drives a robot on a serial port (this example's microcontroller protocol) as the plant side of a\n"
    "run: each period it asks for the encoders, publishes the state over LCM, and writes the newest\n"
    "command to the amplifier. The file's safety: and realtime: sections give the settings marked\n"
    "(file); a flag overrides the file.";
const char* kFooter =
    "Exit status: 0 done, 1 setup error, 2 usage, 4 the port closed (device gone), 5 the device stayed silent\n"
    "(safety.device_lost_s) or never answered (2 s at the start).";

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

/// The rig: a microcontroller on a serial port with the robot's encoders and amplifier.
///
/// The port's input is read by a thread of its own, never by the loop: on Linux a tty's
/// input (a USB serial adapter's as a pseudo-terminal's) reaches its reader through the
/// kernel's flip-buffer work, run by a kworker at normal priority, and a read() or poll() of
/// the tty waits for that work (n_tty's tty_buffer_flush_work). Under CPU contention a
/// SCHED_FIFO loop reading the port itself was held up to 138 ms behind that kworker
/// (measured, two busy loops beside). The receive thread takes that wait; the loop waits on
/// a doorbell until its deadline and stays on its schedule: a late reading is a missed one.
class SerialRobot final : public peic::rt::Device {
 public:
  /// resolution: metres or radians per encoder count, per joint.
  SerialRobot(const std::string& port, int inputs, std::vector<double> resolution, int writes_per_period)
      : port_(port), inputs_(inputs), resolution_(std::move(resolution)), writes_per_period_(writes_per_period) {
    last_u_.setConstant(inputs, std::nan(""));
  }
  ~SerialRobot() override { stop(); }
  /// Starts the receive thread (after configure_realtime: it inherits the loop's SCHED_FIFO).
  void start() {
    running_ = true;
    receiver_ = std::thread([this] { receive(); });
  }
  void stop() {
    running_ = false;
    if (receiver_.joinable()) receiver_.join();
  }
  /// Before the loop: asks for samples until the device answers one, at most timeout_ns; false
  /// if it never does (a wrong port, a device not powered). Its answer is not a reading.
  bool connect(std::int64_t timeout_ns) {
    const std::int64_t give_up = peic::rt::monotonic_ns() + timeout_ns;
    peic::rt::DeviceReading r;
    while (peic::rt::monotonic_ns() < give_up)
      if (read_encoders(r, std::min(give_up, peic::rt::monotonic_ns() + 20'000'000))) {
        counts_ = Counts{};
        reply_us_.reset();
        return true;
      }
    return false;
  }
  int num_joints() const noexcept override { return static_cast<int>(resolution_.size()); }
  int num_inputs() const noexcept override { return inputs_; }
  bool read(peic::rt::DeviceReading& r, std::int64_t until_ns) noexcept override { return read_encoders(r, until_ns); }
  void write(const peic::VecNd& u) noexcept override { write_amplifier(u); }
  const char* fault() noexcept override { return gone_ ? "the serial port closed (the device is gone)" : nullptr; }

  struct Counts {
    std::uint64_t replies = 0, late = 0, timeouts = 0, malformed = 0, write_errors = 0, amplifier_frames = 0;
  };
  const Counts& counts() const noexcept { return counts_; }
  /// The receive thread's frame reader (read it after stop()).
  const peic::device::FrameReader& frames() const noexcept { return reader_; }
  /// From a sample request to its reply (late replies included) [us].
  const peic::rt::LatencyHistogram& reply_us() const noexcept { return reply_us_; }

 private:
  // ---- YOUR RIG: read the encoders ----------------------------------------------
  // Ask the microcontroller for a sample and wait for its answer until until_ns (the loop's
  // deadline); turn encoder counts into angles. false: no reading this period (the loop
  // treats it as a lost state, and a run of them as a sensor fault).
  bool read_encoders(peic::rt::DeviceReading& r, std::int64_t until_ns) noexcept {
    using namespace peic::device;
    std::uint8_t out[kMaxFrame];
    const int n = encode_frame(kSampleRequest, ++seq_, nullptr, 0, out);
    if (!port_.write(out, n)) {
      ++counts_.write_errors;
      return false;
    }
    asked_ns_[seq_ % kAsked] = peic::rt::monotonic_ns();
    Frame f;
    for (;;) {
      const std::uint32_t seen = arrived_.rings();  // before looking: a reply landing after this rings
      while (replies_.read_newer(f, &reply_version_)) {
        if (f.seq == seq_) return decode(f, r);
        late(f.seq);  // the answer to an earlier request, after its deadline
      }
      if (gone_ || peic::rt::monotonic_ns() >= until_ns) {
        ++counts_.timeouts;
        return false;
      }
      arrived_.wait(seen, until_ns);
    }
  }

  /// Encoder counts to angles, the velocity estimates as they came.
  bool decode(const peic::device::Frame& f, peic::rt::DeviceReading& r) noexcept {
    using namespace peic::device;
    reply_us_.record((peic::rt::monotonic_ns() - asked_ns_[seq_ % kAsked]) * 1e-3);
    const int N = num_joints();
    if (f.len != 2 + 8 * N || f.payload[1] != N) {
      ++counts_.malformed;
      return false;
    }
    r.status = f.payload[0];
    r.q.resize(N);
    r.qd.resize(N);
    for (int i = 0; i < N; ++i) {
      r.q[i] = get_i32(f.payload + 2 + 8 * i) * resolution_[static_cast<std::size_t>(i)];
      r.qd[i] = get_f32(f.payload + 6 + 8 * i);
    }
    ++counts_.replies;
    return true;
  }

  // ---- YOUR RIG: write the amplifier ----------------------------------------------
  // u in the robot's units (here volts); sent when it changes, and once a period regardless
  // so that the amplifier's own watchdog sees the host alive. Writing a tty does not wait for
  // the kernel's work; a full buffer is counted.
  void write_amplifier(const peic::VecNd& u) noexcept {
    using namespace peic::device;
    if (u == last_u_ && ++writes_since_sent_ < writes_per_period_) return;
    std::uint8_t payload[1 + 4 * kMaxChannels];
    payload[0] = static_cast<std::uint8_t>(inputs_);
    for (int i = 0; i < inputs_; ++i) put_f32(payload + 1 + 4 * i, static_cast<float>(u[i]));
    std::uint8_t out[kMaxFrame];
    const int n = encode_frame(kAmplifier, ++seq_, payload, 1 + 4 * inputs_, out);
    if (!port_.write(out, n)) {
      ++counts_.write_errors;
      return;
    }
    ++counts_.amplifier_frames;
    last_u_ = u;
    writes_since_sent_ = 0;
  }
  // ---------------------------------------------------------------------------------

  /// The receive thread: the port's frames, the readings handed to the loop.
  void receive() noexcept {
    using namespace peic::device;
    std::uint8_t buf[512];
    while (running_.load(std::memory_order_relaxed)) {
      const int w = port_.wait_readable(peic::rt::monotonic_ns() + 20'000'000);
      int got = w > 0 ? port_.read(buf, sizeof buf) : 0;
      if (w < 0 || got < 0) {
        gone_ = true;  // the other end closed the port
        arrived_.ring();
        return;
      }
      reader_.feed_each(buf, got, [this](const Frame& f) {
        if (f.type == kReading) {
          replies_.write(f);
          arrived_.ring();
        }
      });
    }
  }

  /// A reply to an earlier request: counted, and timed if the request is still known.
  void late(std::uint16_t seq) noexcept {
    ++counts_.late;
    if (static_cast<std::uint16_t>(seq_ - seq) < kAsked)
      reply_us_.record((peic::rt::monotonic_ns() - asked_ns_[seq % kAsked]) * 1e-3);
  }

  peic::device::SerialPort port_;
  peic::device::FrameReader reader_;  // the receive thread's
  peic::rt::LatestValue<peic::device::Frame> replies_;
  peic::rt::Doorbell arrived_;
  std::uint64_t reply_version_ = 0;
  std::atomic<bool> running_{false}, gone_{false};
  std::thread receiver_;
  int inputs_;
  std::vector<double> resolution_;
  int writes_per_period_, writes_since_sent_ = 0;
  peic::VecNd last_u_;
  std::uint16_t seq_ = 0;
  Counts counts_;
  static constexpr int kAsked = 64;  // request times kept (a power of two: seq wraps at 2^16)
  std::int64_t asked_ns_[kAsked] = {};
  peic::rt::LatencyHistogram reply_us_;
};

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_device_driver", kUsage, kFooter);
  std::string config, port, counts_text, rt_policy, url = peic::lcm::kDefaultUrl, summary, ready_file;
  peic::lcm::LinkChannels channels;
  double duration = 0, watchdog_ms = 0, device_lost_s = 0, read_timeout_us = 0;
  int missing_readings = 0, substeps = 5;
  std::int32_t sender_id = 1, controller_id = -1;
  app.add_option("--config", config, "experiment config (robot, rate, duration, safety:, realtime:)")
      ->required()
      ->option_text("FILE");
  app.add_option("--port", port, "the device's serial port (/dev/ttyACM0, a pseudo-terminal) or UNIX socket")
      ->required()
      ->option_text("TTY");
  app.add_option("--counts-per-rev", counts_text,
                 "encoder counts per revolution (per metre for a linear joint), one per joint\n"
                 "(default: the robot file's encoders)")
      ->option_text("N,...")
      ->check(peic::cli::number_list());
  CLI::Option* duration_opt =
      app.add_option("--duration", duration, "seconds to run (default: the config's duration_s)")
          ->option_text("S")
          ->check(peic::cli::non_negative());
  CLI::Option* watchdog_opt =
      app.add_option("--watchdog-ms", watchdog_ms, "no fresh command for this long -> zero input (file; default 20)")
          ->option_text("MS")
          ->check(peic::cli::positive());
  CLI::Option* missing_opt =
      app.add_option("--missing-readings", missing_readings,
                     "periods without a reading in a row -> sensor fault, zero input (file; default 2)")
          ->option_text("K")
          ->check(CLI::PositiveNumber);
  CLI::Option* lost_opt =
      app.add_option("--device-lost-s", device_lost_s, "no reading for this long -> exit 5 (file; default 1)")
          ->option_text("S")
          ->check(peic::cli::positive());
  CLI::Option* read_opt =
      app.add_option("--read-timeout-us", read_timeout_us,
                     "how long a period waits for the encoders (default: 80 % of the period)")
          ->option_text("US")
          ->check(peic::cli::positive());
  app.add_option("--substeps", substeps, "command checks per period (default 5)")
      ->option_text("N")
      ->check(CLI::Range(1, 100));
  CLI::Option* policy_opt = app.add_option("--rt-policy", rt_policy, "ignore | preferred (file; default) | required")
                                ->option_text("POLICY")
                                ->check(peic::cli::one_of({"ignore", "preferred", "required"}));
  peic::cli::add_lcm_options(app, url, channels, sender_id, "this plant's id in its states (default 1)",
                             "--controller-id", controller_id, "accept commands only from this sender (default: any)");
  app.add_option("--summary", summary, "JSON: the loop's report, the frames, the exit")->option_text("FILE");
  app.add_option("--ready-file", ready_file,
                 "right before the first period, write FILE (FILE.tmp renamed): {\"program\", \"pid\"}")
      ->option_text("FILE");
  app.parse_or_exit(argc, argv);

  try {
    const peic::RunSettings run = peic::load_run_settings(config);
    const peic::RobotDescription& rd = run.description;
    const int N = rd.dof(), n = rd.num_actuated;
    std::vector<double> counts = counts_text.empty() ? std::vector<double>{} : peic::cli::split_numbers(counts_text);
    std::vector<double> resolution;
    if (counts.empty()) {
      if (rd.encoder_resolution.empty()) app.fail("--counts-per-rev: needed, the robot " + rd.robot + " gives no encoders");
      resolution = rd.encoder_resolution;
    } else {
      if (static_cast<int>(counts.size()) != N) app.fail("--counts-per-rev: expected " + std::to_string(N) + " entries");
      for (int i = 0; i < N; ++i) {
        if (!(counts[i] > 0)) app.fail("--counts-per-rev: entries must be > 0");
        const bool linear = i < static_cast<int>(rd.prismatic.size()) && rd.prismatic[static_cast<std::size_t>(i)];
        resolution.push_back(linear ? 1.0 / counts[i] : 2.0 * M_PI / counts[i]);
      }
    }
    if (!policy_opt->count()) rt_policy = run.realtime.plant.policy;
    if (!watchdog_opt->count()) watchdog_ms = run.safety.watchdog_ms;
    if (!missing_opt->count()) missing_readings = run.safety.missing_readings;
    if (!lost_opt->count()) device_lost_s = run.safety.device_lost_s;
    if (!duration_opt->count()) duration = run.duration_s;

    peic::rt::PlantLoopOptions lo;
    lo.period_ns = static_cast<std::int64_t>(std::llround(1e9 / run.rate_hz / substeps)) * substeps;
    lo.substeps = substeps;
    lo.pacing = peic::rt::Pacing::kRealtime;
    lo.periods = static_cast<std::int64_t>(std::llround(duration * run.rate_hz));
    lo.watchdog_ns = static_cast<std::int64_t>(watchdog_ms * 1e6);
    lo.stall_policy = peic::rt::StallPolicy::kCatchUp;  // a robot's time goes on while its host is frozen
    lo.stall_ns = static_cast<std::int64_t>(run.realtime.stall_ms * 1e6);
    lo.read_timeout_ns = read_opt->count() ? static_cast<std::int64_t>(read_timeout_us * 1e3) : lo.period_ns * 4 / 5;
    lo.missing_readings_fault = missing_readings;
    lo.device_lost_ns = static_cast<std::int64_t>(device_lost_s * 1e9);
    peic::rt::MonotonicClock clock;
    peic::rt::PlantLoop loop(lo, clock);  // validates the options

    SerialRobot robot(port, n, resolution, substeps);
    peic::lcm::Node node(url);
    peic::lcm::LcmPlantLink link(node, channels, N, n, sender_id, controller_id);
    const peic::lcm::StopGuard stop_node(node);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    peic::rt::RealtimeOptions ro;
    ro.policy = peic::rt::parse_realtime_policy(rt_policy);
    ro.fifo_priority = run.realtime.plant.priority;
    ro.cpu = run.realtime.plant.cpu;
    const peic::rt::RealtimeStatus rs = peic::rt::configure_realtime(ro);
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_device_driver: %s\n", rs.message.c_str());
    if (!rs.ok) return 1;
    node.start();  // after configure_realtime: the receive threads inherit SCHED_FIFO
    robot.start();
    if (!robot.connect(2'000'000'000)) {
      std::fprintf(stderr, "peic_device_driver: error: no answer from a device on %s within 2 s\n", port.c_str());
      return 5;
    }
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_device_driver: %s on %s, %d joints, %.0f Hz, %lld periods\n", rd.robot.c_str(),
                 port.c_str(), N, run.rate_hz, static_cast<long long>(lo.periods));
    if (!ready_file.empty()) peic::cli::write_ready_file(ready_file, "peic_device_driver");

    const peic::rt::PlantReport& report = loop.run(robot, link, g_stop);
    robot.stop();
    const int exit_code = report.exit == peic::rt::PlantExit::kDeviceLost   ? 5
                          : report.exit == peic::rt::PlantExit::kPlantFault ? 4
                                                                            : 0;
    const char* exit_reason = report.exit == peic::rt::PlantExit::kDeviceLost
                                  ? "the device stayed silent"
                                  : report.exit == peic::rt::PlantExit::kPlantFault ? report.fault : "done";
    node.stop();
    const SerialRobot::Counts& c = robot.counts();
    if (!summary.empty()) {
      peic::cli::Json j;
      j["robot"] = rd.robot;
      j["port"] = port;
      j["rate_hz"] = run.rate_hz;
      j.update(peic::cli::plant_report_json(report, lo, "catch-up"));
      j["commands"] = peic::cli::counters_json(link.counters());
      j["frames"] = {{"replies", c.replies},
                     {"crc_errors", robot.frames().crc_errors()},
                     {"late", c.late},
                     {"timeouts", c.timeouts},
                     {"malformed", c.malformed},
                     {"bytes_skipped", robot.frames().bytes_skipped()},
                     {"amplifier_frames", c.amplifier_frames},
                     {"write_errors", c.write_errors}};
      j["read_timeout_us"] = lo.read_timeout_ns * 1e-3;
      j["reply_us"] = peic::cli::percentiles(robot.reply_us());
      j["exit_code"] = exit_code;
      j["exit_reason"] = exit_reason;
      peic::cli::write_json_file(summary, j);
    }
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr,
                 "peic_device_driver: %s: %lld periods, %llu readings, %lld missed, %lld sensor faults, "
                 "%llu frames dropped (CRC), %llu late, %lld watchdog periods\n",
                 exit_reason, static_cast<long long>(report.periods_run), static_cast<unsigned long long>(c.replies),
                 static_cast<long long>(report.readings_missed), static_cast<long long>(report.sensor_faults),
                 static_cast<unsigned long long>(robot.frames().crc_errors()),
                 static_cast<unsigned long long>(c.late), static_cast<long long>(report.watchdog_periods));
    return exit_code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_device_driver: error: %s\n", e.what());
    return 1;
  }
}
