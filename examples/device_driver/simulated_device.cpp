// peic_simulated_device: the far end of the example's serial port -- a
// microcontroller with the robot's encoders and amplifier, the robot MuJoCo --
// behind a real operating-system interface: a pseudo-terminal pair, whose slave
// side (/dev/pts/N) the driver opens as it would /dev/ttyACM0, or a UNIX-domain
// stream socket (--unix-socket), which the driver connects to. Its physics runs
// on its own clock, one MJCF timestep at a time, whatever the host does; it
// answers each sample request with the sensors' reading (quantized encoder
// counts, filtered velocities) and applies each amplifier frame at its next
// physics step, with an amplifier watchdog of its own. Fault injection: one
// corrupt reply (--corrupt-reply-at), a silent transmitter (--silent-at,
// --silent-for). It ends after --duration of robot time, on SIGTERM, or when the
// host closes the port, and writes what the robot did (--summary).
//
// A tty's bytes reach their reader through the kernel's flip-buffer work, a kworker at
// normal priority: with CPU load beside it, that work waits behind the load, whatever
// the two ends' priorities (measured: pty round trip p99 18.9 ms, max 26 ms, two busy
// loops beside). A socket's write wakes its reader directly, so the real-time tests use
// the socket; the pty is the same driver code bar the open.
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <thread>

#include "common/cli.hpp"
#include "common/summary_json.hpp"
#include "peic/core/error.hpp"
#include "peic/rt/mailbox.hpp"
#include "peic/rt/periodic_clock.hpp"
#include "peic/rt/realtime.hpp"
#include "peic/sim/plant.hpp"
#include "peic/sim/plant_setup.hpp"
#include "peic/sim/sensors.hpp"
#include "serial_protocol.hpp"

namespace {

const char* kUsage =
    "usage: peic_simulated_device --config EXPERIMENT.yaml --port-file FILE [options]\n"
    "A microcontroller with the experiment's MuJoCo robot behind a pseudo-terminal (or a UNIX socket,\n"
    "--unix-socket): writes the port's path (/dev/pts/N, the socket's) to FILE for the driver, and\n"
    "runs the robot in real time from the driver's first frame on.";
const char* kFooter = "Exit status: 0 done (duration, SIGTERM, or the host closed the port), 1 setup error, 2 usage.";

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

void write_text_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f || std::fputs(text.c_str(), f) < 0 || std::fclose(f) != 0 || std::rename(tmp.c_str(), path.c_str()) != 0)
    throw peic::FileError(path, "could not write");
}

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_simulated_device", kUsage, kFooter);
  std::string config, port_file, plant_model, repo_arg, summary, unix_socket, rt_policy = "preferred";
  double duration = 0, corrupt_at = -1, silent_at = -1, silent_for = 0, amplifier_watchdog_ms = 50, settle_s = 3.0;
  app.add_option("--config", config, "experiment config (robot, plant MJCF, sensors, rate)")
      ->required()
      ->option_text("FILE");
  app.add_option("--port-file", port_file, "write the terminal's path here once it is open (FILE.tmp renamed)")
      ->required()
      ->option_text("FILE");
  app.add_option("--unix-socket", unix_socket,
                 "listen on a UNIX-domain stream socket at PATH instead of a pseudo-terminal")
      ->option_text("PATH");
  app.add_option("--plant-model", plant_model, "another MJCF of the same robot")->option_text("FILE");
  CLI::Option* duration_opt = app.add_option("--duration", duration, "robot time to run (default: the config's)")
                                  ->option_text("S")
                                  ->check(peic::cli::non_negative());
  app.add_option("--corrupt-reply-at", corrupt_at, "flip a byte of the first reply at or after robot time S")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  app.add_option("--silent-at", silent_at, "from robot time S on, answer nothing (the amplifier still listens)")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  app.add_option("--silent-for", silent_for, "... for this long, then answer again (default 0: for good)")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  app.add_option("--amplifier-watchdog-ms", amplifier_watchdog_ms,
                 "no amplifier frame for this long -> zero input (default 50)")
      ->option_text("MS")
      ->check(peic::cli::positive());
  app.add_option("--settle-s", settle_s, "max |q_u| in the summary from this robot time on (default 3)")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  app.add_option("--rt-policy", rt_policy, "ignore | preferred (default) | required")
      ->option_text("POLICY")
      ->check(peic::cli::one_of({"ignore", "preferred", "required"}));
  app.add_option("--summary", summary, "JSON: the robot's run, the frames, the faults injected")->option_text("FILE");
  std::string ready_file;
  app.add_option("--ready-file", ready_file,
                 "once the terminal is open (after --port-file), write FILE: {\"program\", \"pid\"}")
      ->option_text("FILE");
  app.add_option("--repo", repo_arg, "where the config's relative paths start (default: the source tree)")
      ->option_text("DIR");
  app.parse_or_exit(argc, argv);
  const std::string repo = peic::cli::data_root(repo_arg);
  using namespace peic::device;

  try {
    peic::sim::PlantSetup cfg = peic::sim::load_plant_setup(config);
    if (!plant_model.empty()) cfg.mjcf = peic::cli::absolute(plant_model);
    peic::sim::MujocoPlant plant = peic::sim::make_plant(cfg, repo);
    peic::sim::SensorOptions sensor_options = cfg.sensors;
    sensor_options.dt = plant.timestep();  // the MCU's sensor task runs each physics step
    peic::sim::SensorModel sensors(sensor_options);
    const peic::RobotDescription& rd = cfg.run.description;
    const int N = plant.dof(), n = plant.num_inputs();
    if (!duration_opt->count()) duration = cfg.run.duration_s;
    const auto dt_ns = static_cast<std::int64_t>(std::llround(plant.timestep() * 1e9));
    const auto steps = static_cast<std::int64_t>(std::llround(duration / plant.timestep()));

    // The port: a pseudo-terminal pair (this side the master; the driver opens the slave), or
    // a socket the driver connects to (accepted below, once the port file is written).
    std::optional<SerialPort> port;
    std::string slave_path = unix_socket;
    int slave = -1, listener = -1;
    if (unix_socket.empty()) {
      const int master = posix_openpt(O_RDWR | O_NOCTTY);
      if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0)
        throw peic::Error("cannot open a pseudo-terminal (posix_openpt)");
      port.emplace(master);
      slave_path = ptsname(master);
      // Raw mode on the slave's line discipline; the slave stays open here until the host's
      // first frame, so that the master does not see a hang-up before anyone connected.
      slave = ::open(slave_path.c_str(), O_RDWR | O_NOCTTY);
      if (slave < 0 || !make_raw(slave)) throw peic::Error("cannot set " + slave_path + " to raw mode");
      ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
    } else {
      listener = listen_unix(unix_socket);
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);

    Eigen::VectorXd q0 = Eigen::VectorXd::Zero(N);
    if (!cfg.initial_q.empty()) q0 = Eigen::Map<const Eigen::VectorXd>(cfg.initial_q.data(), N);
    plant.reset(rd.joint_from_model * q0);
    sensors.reset(plant.q());

    // What the two threads share: the newest sensor sample (physics -> port), the newest
    // amplifier value (port -> physics), the robot's start.
    struct Sample {
      std::int32_t counts[kMaxChannels];
      float velocity[kMaxChannels];
    };
    struct Amplifier {
      double u[kMaxChannels];
      std::int64_t receive_ns;
    };
    peic::rt::LatestValue<Sample> latest;
    peic::rt::LatestValue<Amplifier> amplifier;
    Eigen::VectorXd q, qm, qdm;
    auto sample = [&] {  // the MCU's sensor task, each physics step
      plant.q(q);
      sensors.sample(q, qm, qdm);
      Sample smp{};
      for (int i = 0; i < N; ++i) {
        const double res = sensors.resolution(i);
        smp.counts[i] = static_cast<std::int32_t>(std::llround(res > 0 ? qm[i] / res : qm[i] * 1e6));
        smp.velocity[i] = static_cast<float>(qdm[i]);
      }
      latest.write(smp);
    };
    sample();
    std::atomic<bool> connected{false}, hung_up{false}, running{true};
    std::atomic<std::int64_t> t0{0};
    // the port's side (counts read after the join)
    std::uint64_t requests = 0, replies = 0, corrupted = 0, amplifier_frames = 0;
    std::int64_t last_reply_ns = -1, silence_begin_ns = -1;
    double zero_after_silence_ms = -1, first_reply_after_silence_ms = -1;
    FrameReader reader;

    // One frame from the host: answer a sample request (unless silent), take an amplifier value.
    auto handle = [&](const Frame& fr, std::int64_t now) {
      const double t = (now - t0.load()) * 1e-9;
      const bool silent = silent_at >= 0 && t >= silent_at && (silent_for <= 0 || t < silent_at + silent_for);
      if (fr.type == kSampleRequest) {
        ++requests;
        if (silent) {
          if (silence_begin_ns < 0) silence_begin_ns = now;
          return;
        }
        Sample smp{};
        std::uint64_t version = 0;
        latest.read_newer(smp, &version);
        std::uint8_t payload[kMaxPayload], out[kMaxFrame];
        payload[0] = 0;
        payload[1] = static_cast<std::uint8_t>(N);
        for (int i = 0; i < N; ++i) {
          put_i32(payload + 2 + 8 * i, smp.counts[i]);
          put_f32(payload + 6 + 8 * i, smp.velocity[i]);
        }
        const int len = encode_frame(kReading, fr.seq, payload, 2 + 8 * N, out);
        if (corrupt_at >= 0 && corrupted == 0 && t >= corrupt_at) {
          out[kHeader + 3] ^= 0x10;  // one bit of a count: the CRC no longer matches
          ++corrupted;
        }
        if (port->write(out, len)) ++replies;
        if (silence_begin_ns >= 0 && first_reply_after_silence_ms < 0)
          first_reply_after_silence_ms = (now - last_reply_ns) * 1e-6;
        last_reply_ns = now;
      } else if (fr.type == kAmplifier && fr.len == 1 + 4 * n && fr.payload[0] == n) {
        ++amplifier_frames;
        Amplifier a{};
        a.receive_ns = now;
        bool all_zero = true;
        for (int i = 0; i < n; ++i) {
          const double v = get_f32(fr.payload + 1 + 4 * i);
          a.u[i] = std::isfinite(v) ? v : 0.0;  // never a non-finite input to the motor
          all_zero = all_zero && a.u[i] == 0.0;
        }
        amplifier.write(a);
        if (silence_begin_ns >= 0 && zero_after_silence_ms < 0 && all_zero)
          zero_after_silence_ms = (now - last_reply_ns) * 1e-6;
      }
    };
    // The port's thread: a tty's read and poll may wait for the kernel's flip-buffer work (a
    // normal-priority kworker); the physics must not, so the port is served here.
    auto serve = [&] {
      std::uint8_t buf[512];
      while (running.load()) {
        const int w = port->wait_readable(peic::rt::monotonic_ns() + 20'000'000);
        const int got = w > 0 ? port->read(buf, sizeof buf) : 0;
        if ((w < 0 || got < 0) && connected.load()) {  // the host closed the port
          hung_up = true;
          return;
        }
        if (got <= 0) {
          if (w < 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // nobody there yet
          continue;
        }
        reader.feed_each(buf, got, [&](const Frame& f) {
          const std::int64_t now = peic::rt::monotonic_ns();
          if (!connected.load()) {  // the host's first frame: the robot's time starts now
            t0 = now;
            Amplifier a{};
            a.receive_ns = now;
            amplifier.write(a);
            connected = true;
            if (slave >= 0) ::close(slave);
            slave = -1;
          }
          handle(f, now);
        });
      }
    };

    peic::rt::RealtimeOptions ro;
    ro.policy = peic::rt::parse_realtime_policy(rt_policy);
    ro.fifo_priority = cfg.run.realtime.plant.priority;
    const peic::rt::RealtimeStatus rs = peic::rt::configure_realtime(ro);
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_simulated_device: %s\n", rs.message.c_str());
    if (!rs.ok) return 1;
    write_text_file(port_file, slave_path + "\n");
    if (!ready_file.empty()) peic::cli::write_ready_file(ready_file, "peic_simulated_device");
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_simulated_device: %s on %s, waiting for the host\n", rd.robot.c_str(),
                   slave_path.c_str());
    if (listener >= 0) {  // the socket: the host's connection
      SerialPort waiting(listener);
      while (!g_stop && waiting.wait_readable(peic::rt::monotonic_ns() + 20'000'000) <= 0) {
      }
      const int conn = g_stop ? -1 : ::accept4(listener, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (conn < 0 && !g_stop) throw peic::Error("socket " + unix_socket + ": accept failed");
      if (conn >= 0) port.emplace(conn);
      ::unlink(unix_socket.c_str());
    }
    if (!port) return 0;  // stopped before anyone connected
    std::thread port_thread(serve);  // after configure_realtime: SCHED_FIFO too

    // The physics: one MJCF step at a time on the robot's clock, the newest amplifier value
    // held over each (zero when none came for the amplifier's watchdog time).
    while (!connected.load() && !g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
    Amplifier a{};
    std::uint64_t amp_version = 0;
    std::uint64_t watchdog_trips = 0;
    std::int64_t k = 0, last_amplifier_ns = t0.load(), max_late_ns = 0;
    double max_qu = 0, max_qu_settled = 0, diverge_time = -1;
    bool zeroed = false, diverged = false;
    std::string diverge_reason;
    const auto watchdog_ns = static_cast<std::int64_t>(std::llround(amplifier_watchdog_ms * 1e6));
    for (; k < steps && !g_stop && !hung_up.load(); ++k) {
      const std::int64_t target = t0.load() + (k + 1) * dt_ns;
      if (peic::rt::monotonic_ns() < target) peic::rt::sleep_until_ns(target);
      max_late_ns = std::max(max_late_ns, peic::rt::monotonic_ns() - target);  // the robot's clock, not the host's
      if (amplifier.read_newer(a, &amp_version)) {
        last_amplifier_ns = a.receive_ns;
        for (int i = 0; i < n; ++i) u[i] = a.u[i];
      }
      if (peic::rt::monotonic_ns() - last_amplifier_ns > watchdog_ns) {
        if (!zeroed) ++watchdog_trips;
        zeroed = true;
        u.setZero();
      } else {
        zeroed = false;
      }
      plant.set_input(u);
      plant.step(1);
      sample();
      const Eigen::VectorXd qmodel = rd.model_from_joint * q;
      for (int i = n; i < N; ++i) {
        max_qu = std::max(max_qu, std::abs(qmodel[i]));
        if ((k + 1) * plant.timestep() >= settle_s) max_qu_settled = std::max(max_qu_settled, std::abs(qmodel[i]));
      }
      if (!diverged) {
        diverge_reason = peic::sim::divergence(plant, rd.model_from_joint, cfg.run.balance_loss_limit);
        if (!diverge_reason.empty()) {
          diverged = true;
          diverge_time = (k + 1) * plant.timestep();
          if (peic::cli::verbosity() >= 1)
            std::fprintf(stderr, "peic_simulated_device: diverged at t = %.3f s: %s\n", diverge_time,
                       diverge_reason.c_str());
        }
      }
      if (!q.allFinite()) break;
    }
    running = false;
    port_thread.join();
    if (slave >= 0) ::close(slave);
    const bool ended_by_host = hung_up.load();
    const double ran_s = k * plant.timestep();
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr,
                 "peic_simulated_device: %.3f s of robot time%s; %llu requests, %llu replies, %llu corrupted, "
                 "%llu amplifier frames, %llu broken frames from the host\n",
                 ran_s, ended_by_host ? ", until the host closed the port" : "", static_cast<unsigned long long>(requests),
                 static_cast<unsigned long long>(replies), static_cast<unsigned long long>(corrupted),
                 static_cast<unsigned long long>(amplifier_frames), static_cast<unsigned long long>(reader.crc_errors()));
    if (!summary.empty()) {
      peic::cli::Json j;
      j["robot"] = rd.robot;
      j["port"] = slave_path;
      j["duration_s"] = ran_s;
      j["ended"] = ended_by_host ? "host closed the port" : g_stop ? "signal" : "duration";
      j["diverged"] = diverged;
      j["diverge_time_s"] = diverge_time;
      j["diverge_reason"] = diverge_reason;
      j["step_lateness_max_us"] = max_late_ns * 1e-3;  // how far the physics fell behind its clock
      j["max_abs_qu"] = max_qu;
      j["max_abs_qu_settled"] = max_qu_settled;
      j["settle_s"] = settle_s;
      j["frames"] = {{"requests", requests},        {"replies", replies},
                     {"corrupted", corrupted},      {"amplifier", amplifier_frames},
                     {"crc_errors", reader.crc_errors()}};
      j["amplifier_watchdog"] = {{"timeout_ms", amplifier_watchdog_ms}, {"trips", watchdog_trips}};
      j["silence"] = {{"at_s", silent_at},
                      {"for_s", silent_for},
                      {"began", silence_begin_ns >= 0},
                      {"zero_input_after_last_reply_ms", zero_after_silence_ms < 0 ? peic::cli::Json(nullptr)
                                                                                  : peic::cli::Json(zero_after_silence_ms)},
                      {"reply_gap_ms", first_reply_after_silence_ms < 0 ? peic::cli::Json(nullptr)
                                                                        : peic::cli::Json(first_reply_after_silence_ms)}};
      peic::cli::write_json_file(summary, j);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_simulated_device: error: %s\n", e.what());
    return 1;
  }
}
