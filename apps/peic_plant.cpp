// peic_plant: the MuJoCo "robot" as its own process. Publishes the sensed
// state (encoder angles, velocity estimates; never accelerations or
// simulator internals) once per control period and applies the newest
// command with a zero-order hold. An amplifier-style watchdog zeroes the
// input when no fresh command has come for --watchdog-ms.
#include <signal.h>

#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "common/cli.hpp"
#include "common/summary_json.hpp"
#include "peic/core/error.hpp"
#include "peic/lcm/transport.hpp"
#include "peic/rt/histogram.hpp"
#include "peic/rt/periodic_clock.hpp"
#include "peic/rt/realtime.hpp"
#include "peic/sim/plant.hpp"
#include "peic/sim/plant_setup.hpp"
#include "peic/sim/sensors.hpp"

namespace {

const char* kUsage =
    "usage: peic_plant --config EXPERIMENT.yaml [options]\n"
    "Runs the MuJoCo plant of an experiment and talks to a controller over LCM. At the end of\n"
    "its run (duration done, SIGINT/SIGTERM) it publishes its last state again flagged\n"
    "STATUS_END_OF_RUN (3 times), then writes its files.";
const char* kFooter =
    "Exit status: 0 done, 1 setup error, 2 usage, 3 controller silent (lockstep), 4 simulation became non-finite.";

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

struct TruthRow {
  double t;
  std::int64_t seq;
  std::vector<double> q, qd, u;
  int status;
};

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_plant", kUsage, kFooter);
  std::string config, plant_model, rt_policy = "preferred", stall_policy = "pause", url = peic::lcm::kDefaultUrl;
  std::string state_ch = "PEIC_STATE", cmd_ch = "PEIC_COMMAND", summary, truth_csv, repo_arg, ready_file, state_log;
  bool lockstep = false, realtime = false;
  double duration = 0, watchdog_ms = 0, stall_ms = 10.0, silence_s = 5.0, balance_limit = 0, inject_nan_s = 0;
  std::int32_t sender_id = 1, controller_id = -1;
  app.add_option("--config", config, "experiment config (robot, plant MJCF, sensors, rate)")
      ->required()
      ->option_text("FILE");
  app.add_option("--plant-model", plant_model, "another MJCF of the same robot (default: the config's plant.mjcf)")
      ->option_text("FILE");
  CLI::Option* lockstep_opt =
      app.add_flag("--lockstep", lockstep,
                   "advance one period only when the command answering the last state came (default)");
  app.add_flag("--realtime", realtime, "physics paced by the wall clock, state published every period regardless")
      ->excludes(lockstep_opt);
  app.add_option("--rt-policy", rt_policy,
                 "--realtime: ignore | preferred (default: SCHED_FIFO 70 if permitted) | required")
      ->option_text("POLICY")
      ->check(peic::cli::one_of({"ignore", "preferred", "required"}));
  CLI::Option* duration_opt =
      app.add_option("--duration", duration, "plant time to run (default: the config's duration_s)")->option_text("S");
  CLI::Option* watchdog_opt =
      app.add_option("--watchdog-ms", watchdog_ms,
                     "no fresh command for this long -> input zero, flagged (default 20; lockstep 1000)")
          ->option_text("MS");
  app.add_option("--stall-ms", stall_ms, "--realtime: a physics step this late means the host itself stalled (default 10)")
      ->option_text("MS")
      ->check(peic::cli::positive());
  app.add_option("--stall-policy", stall_policy,
                 "--realtime: pause (default: the simulated world stops while its host is frozen) |\n"
                 "catch-up (simulate the frozen time at once, with the input of that moment)")
      ->option_text("P")
      ->check(peic::cli::one_of({"pause", "catch-up"}));
  app.add_option("--exit-after-silence", silence_s, "lockstep: exit 3 when no command came for this long (default 5)")
      ->option_text("S");
  app.add_option("--lcm-url", url, std::string("(default ") + peic::lcm::kDefaultUrl + ")")->option_text("URL");
  app.add_option("--state-channel", state_ch, "(default PEIC_STATE)")->option_text("NAME");
  app.add_option("--command-channel", cmd_ch, "(default PEIC_COMMAND)")->option_text("NAME");
  app.add_option("--sender-id", sender_id, "this plant's id in its states (default 1)")->option_text("N");
  app.add_option("--controller-id", controller_id, "accept commands only from this sender (default: any)")
      ->option_text("N");
  app.add_option("--summary", summary,
                 "JSON: periods run, divergence (non-finite, joint range, balance), round trip, watchdog")
      ->option_text("FILE");
  CLI::Option* balance_opt =
      app.add_option("--balance-limit", balance_limit,
                     "|unactuated angle| beyond this counts as lost balance (default: the config's)")
          ->option_text("RAD");
  CLI::Option* inject_opt =
      app.add_option("--inject-nan-at", inject_nan_s, "fault injection: publish one state with a NaN angle at plant time S")
          ->option_text("S");
  app.add_option("--state-log", state_log,
                 "write every state this plant published, as an LCM log (lcm-logger's format), after the run:\n"
                 "the sender's own complete record (an lcm-logger listening beside may miss datagrams)")
      ->option_text("FILE");
  app.add_option("--truth-csv", truth_csv,
                 "write the true state per period, model coordinates (evaluation only; never sent)")
      ->option_text("FILE");
  app.add_option("--repo", repo_arg, "where the config's relative paths start (default: the source tree)")
      ->option_text("DIR");
  app.add_option("--ready-file", ready_file,
                 "right before the first state is published, write FILE (FILE.tmp renamed):\n"
                 "{\"program\": \"peic_plant\", \"pid\": PID}")
      ->option_text("FILE");
  app.parse_or_exit(argc, argv);
  const std::string repo = peic::cli::data_root(repo_arg);

  try {
    peic::sim::PlantSetup cfg = peic::sim::load_plant_setup(config);
    if (!plant_model.empty()) cfg.mjcf = peic::cli::absolute(plant_model);
    const peic::RobotDescription& rd = cfg.run.description;
    peic::sim::MujocoPlant plant = peic::sim::make_plant(cfg, repo);
    peic::sim::SensorModel sensors(cfg.sensors);
    const int N = plant.dof(), n = plant.num_inputs();
    const double T = 1.0 / cfg.run.rate_hz;
    const int substeps = static_cast<int>(std::lround(T / plant.timestep()));
    if (substeps < 1 || std::abs(substeps * plant.timestep() - T) > 1e-9)
      throw peic::Error("the control period " + std::to_string(T) + " s is not a multiple of the MJCF timestep " +
                        std::to_string(plant.timestep()) + " s");
    if (duration_opt->count() == 0) duration = cfg.run.duration_s;
    const auto periods = static_cast<std::int64_t>(std::llround(duration * cfg.run.rate_hz));
    const auto period_us = static_cast<std::int64_t>(std::llround(T * 1e6));
    // Lockstep: plant time stands still while it waits, so the watchdog can be long.
    const double watchdog_s = (watchdog_opt->count() ? watchdog_ms : realtime ? 20.0 : 1000.0) * 1e-3;
    const auto watchdog_ns = static_cast<std::int64_t>(watchdog_s * 1e9);
    // A host stall (VM descheduled, SMI) freezes this process and the
    // controller alike. A real robot's physics would go on; the simulated
    // world pauses instead, so that a freeze of the simulating host is not
    // charged to the controller. A late controller alone still meets a plant
    // on time (its watchdog zeroes the input). Stalls are counted (--summary).
    const auto stall_ns = static_cast<std::int64_t>(stall_ms * 1e6);
    const bool pause_on_stall = stall_policy == "pause";

    peic::lcm::Node node(url);
    peic::lcm::CommandListener commands(node, cmd_ch, n, controller_id);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);

    Eigen::VectorXd q0 = Eigen::VectorXd::Zero(N);
    if (!cfg.initial_q.empty()) q0 = Eigen::Map<const Eigen::VectorXd>(cfg.initial_q.data(), cfg.initial_q.size());
    plant.reset(q0);
    sensors.reset(plant.q());

    peic::lcmt_robot_state msg{};
    msg.sender_id = sender_id;
    msg.num_joints = static_cast<int8_t>(N);
    msg.position.assign(N, 0.0);
    msg.velocity.assign(N, 0.0);
    msg.applied_input.assign(N, 0.0);

    std::vector<TruthRow> truth;
    const bool want_truth = !truth_csv.empty();
    if (want_truth) truth.reserve(static_cast<std::size_t>(periods) + 1);
    // --state-log: each published state's utime and encoding, written after the run
    std::vector<std::pair<std::int64_t, std::vector<std::uint8_t>>> sent_states;
    if (!state_log.empty()) sent_states.reserve(static_cast<std::size_t>(periods) + 4);
    auto record_state = [&] {
      if (state_log.empty()) return;
      std::vector<std::uint8_t> bytes(static_cast<std::size_t>(msg.getEncodedSize()));
      msg.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
      sent_states.emplace_back(msg.utime, std::move(bytes));
    };

    Eigen::VectorXd qm, qdm, u = Eigen::VectorXd::Zero(n);
    peic::lcm::CommandSample cmd;
    std::uint64_t cmd_version = 0;
    std::int64_t last_cmd_ns = peic::rt::monotonic_ns();  // start of the run counts as "fresh"
    std::int64_t commands_applied = 0, watchdog_periods = 0;
    int status = 0;

    const std::int64_t inject_nan_at =
        inject_opt->count() ? static_cast<std::int64_t>(std::llround(inject_nan_s * cfg.run.rate_hz)) : -1;
    // Round trip: from publishing state k to receiving the command that echoes k.
    constexpr int kSent = 1024;
    std::vector<std::int64_t> sent_ns(kSent, 0);
    peic::rt::LatencyHistogram round_trip;
    std::int64_t last_answered = -1;
    auto publish_state = [&](std::int64_t k) {
      sensors.sample(plant.q(), qm, qdm);
      msg.utime = k * period_us;
      msg.sequence = k;
      msg.status = status;
      for (int i = 0; i < N; ++i) {
        msg.position[i] = qm[i];
        msg.velocity[i] = qdm[i];
        msg.applied_input[i] = i < n ? u[i] : 0.0;
      }
      sent_ns[k % kSent] = peic::rt::monotonic_ns();
      if (k == inject_nan_at) msg.position[0] = std::nan("");  // a broken encoder reading
      node.lcm().publish(state_ch, &msg);
      record_state();
      if (want_truth) {
        const Eigen::VectorXd q = rd.to_model(plant.q()), qd = rd.to_model(plant.qd());  // model coordinates
        truth.push_back({k * T, k, {q.data(), q.data() + N}, {qd.data(), qd.data() + N}, {u.data(), u.data() + n}, status});
      }
    };
    auto take_command = [&](std::int64_t answering) -> bool {
      // newest command; true if it answers state `answering` (or a later one)
      if (commands.read_newer(cmd, &cmd_version)) {
        last_cmd_ns = cmd.receive_ns;
        // the first command echoing a state (a controller re-sends its last answer when no new
        // state came: not a round trip of its own)
        if (cmd.sequence > last_answered && cmd.sequence <= answering && answering - cmd.sequence < kSent)
          if (const std::int64_t t0 = sent_ns[cmd.sequence % kSent]; t0 > 0 && cmd.receive_ns >= t0) {
            round_trip.record((cmd.receive_ns - t0) * 1e-3);
            last_answered = cmd.sequence;
          }
        for (int i = 0; i < n; ++i) u[i] = cmd.mode == peic::lcmt_robot_command::MODE_RUN ? cmd.input[i] : 0.0;
        ++commands_applied;
        status &= ~peic::lcmt_robot_state::STATUS_WATCHDOG_ZERO_INPUT;
        return cmd.sequence >= answering;
      }
      return false;
    };
    // Watchdog trips, on this process's clock: the first and the last one's time after the
    // last command (a trip at the start, before the controller's first command, is the first).
    std::int64_t watchdog_trips = 0;
    // planned_after: the same from the check's planned time (its physics step's place on the
    // wall-clock grid), which this program's schedule fixes and a late wake-up does not move.
    double first_trip_t = -1.0, first_trip_after_ms = -1.0, last_trip_t = -1.0, last_trip_after_ms = -1.0;
    double last_trip_planned_after_ms = -1.0;
    std::int64_t period_now = 0;  // the period being simulated (for the trip's plant time)
    auto watchdog = [&](std::int64_t planned_ns) -> bool {
      const std::int64_t silent_ns = peic::rt::monotonic_ns() - last_cmd_ns;
      if (silent_ns > watchdog_ns) {
        if (!(status & peic::lcmt_robot_state::STATUS_WATCHDOG_ZERO_INPUT)) {
          std::fprintf(stderr, "peic_plant: no command for %.0f ms: input set to zero\n", watchdog_s * 1e3);
          if (watchdog_trips++ == 0) {
            first_trip_t = period_now * T;
            first_trip_after_ms = silent_ns * 1e-6;
          }
          last_trip_t = period_now * T;
          last_trip_after_ms = silent_ns * 1e-6;
          last_trip_planned_after_ms = (planned_ns - last_cmd_ns) * 1e-6;
        }
        u.setZero();
        status |= peic::lcmt_robot_state::STATUS_WATCHDOG_ZERO_INPUT;
        return true;
      }
      return false;
    };

    if (realtime) {  // the simulated hardware keeps its own pace, as a real robot's firmware would
      peic::rt::RealtimeOptions ro;
      ro.policy = peic::rt::parse_realtime_policy(rt_policy);
      ro.fifo_priority = 70;
      const peic::rt::RealtimeStatus rs = peic::rt::configure_realtime(ro);
      std::fprintf(stderr, "peic_plant: %s\n", rs.message.c_str());
      if (!rs.ok) return 1;
    }
    // After configure_realtime: the receive thread inherits its SCHED_FIFO priority, so
    // commands do not wait behind ordinary processes (measured: round trip p99 6.8 ms and
    // the leg falling with two busy loops beside a run while the receive thread was SCHED_OTHER).
    node.start();
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_plant: %s, %s, %d joints, %.0f Hz, %d substeps of %.4g s, %lld periods\n",
                 cfg.run.robot.c_str(), realtime ? "realtime" : "lockstep", N, cfg.run.rate_hz, substeps, plant.timestep(),
                 static_cast<long long>(periods));
    int exit_code = 0;
    bool diverged = false;
    double diverge_time = -1.0;
    std::string diverge_reason;
    std::int64_t periods_run = 0;
    if (balance_opt->count() == 0) balance_limit = cfg.run.balance_loss_limit;
    const auto substep_ns = static_cast<std::int64_t>(std::llround(plant.timestep() * 1e9));
    if (!ready_file.empty()) peic::cli::write_ready_file(ready_file, "peic_plant");
    std::int64_t t_start_ns = peic::rt::monotonic_ns();
    peic::rt::LatencyHistogram lateness;  // realtime: how late each physics step began
    std::int64_t host_stalls = 0, stalled_ns = 0, longest_stall_ns = 0, paused_ns = 0, late_periods = 0;
    bool in_stall = false;
    for (std::int64_t k = 0; k < periods && !g_stop; ++k) {
      periods_run = k + 1;
      period_now = k;
      publish_state(k);
      if (!realtime) {
        // lockstep: wait for the command answering state k; re-send the state
        // now and then in case it was lost; zero the input when silent.
        const std::int64_t sent = peic::rt::monotonic_ns();
        std::int64_t resend = sent + 5'000'000;
        bool answered = false;
        while (!g_stop && !(answered = take_command(k))) {
          const std::int64_t now = peic::rt::monotonic_ns();
          if (now - sent > watchdog_ns) break;
          if (now > resend) {
            node.lcm().publish(state_ch, &msg);
            resend = now + 5'000'000;
          }
          std::this_thread::sleep_for(std::chrono::microseconds(10));
        }
        if (!answered) {
          if (watchdog(peic::rt::monotonic_ns())) ++watchdog_periods;
          if (peic::rt::monotonic_ns() - last_cmd_ns > static_cast<std::int64_t>(silence_s * 1e9)) {
            std::fprintf(stderr, "peic_plant: controller silent for %.1f s at t = %.3f s: stopping\n", silence_s, k * T);
            exit_code = 3;
            break;
          }
        }
        peic::sim::step_period(plant, substeps, [&](int) -> const Eigen::VectorXd& { return u; });
      } else {
        // realtime: one physics step per timestep of wall time; the newest
        // command takes effect at the next physics step after it arrives.
        // A late substep is caught up, not skipped: plant time stays locked to
        // the wall clock and states go out on the same grid every period; only
        // a host stall (above) pauses the grid, by whole periods.
        bool zeroed = false;
        peic::sim::step_period(plant, substeps, [&](int j) -> const Eigen::VectorXd& {
          std::int64_t target = t_start_ns + (k * substeps + j + 1) * substep_ns;
          if (peic::rt::monotonic_ns() < target) peic::rt::sleep_until_ns(target);
          const std::int64_t late_ns = peic::rt::monotonic_ns() - target;
          lateness.record(late_ns * 1e-3);
          if (j == 0 && late_ns > substeps * substep_ns) ++late_periods;  // simulated a period or more late
          const bool stalled = late_ns > stall_ns;
          if (stalled && !in_stall) {  // a stall's onset (catch-up stays late for a while)
            ++host_stalls;
            stalled_ns += late_ns;
            longest_stall_ns = std::max(longest_stall_ns, late_ns);
            if (host_stalls <= 20)
              std::fprintf(stderr, "peic_plant: host stall of %.1f ms at t = %.3f s: %s\n", late_ns * 1e-6, k * T,
                           pause_on_stall ? "the world paused" : "caught up");
            if (pause_on_stall) {
              // Plant time resumes where it stopped, on the same period grid
              // (whole periods: the controller's phase lock stays valid), and
              // so does the amplifier's watchdog.
              const std::int64_t grid_ns = substeps * substep_ns;
              const std::int64_t pause_ns = (late_ns + grid_ns - 1) / grid_ns * grid_ns;
              t_start_ns += pause_ns;
              last_cmd_ns += pause_ns;
              paused_ns += pause_ns;
              target += pause_ns;
              peic::rt::sleep_until_ns(target);
            }
          }
          in_stall = stalled && !pause_on_stall;
          take_command(k);
          zeroed |= watchdog(target);
          return u;
        });
        if (zeroed) ++watchdog_periods;
      }
      if (!diverged) {
        diverge_reason = peic::sim::divergence(plant, rd.model_from_joint, balance_limit);
        if (!diverge_reason.empty()) {
          diverged = true;
          diverge_time = (k + 1) * T;
          std::fprintf(stderr, "peic_plant: diverged at t = %.3f s: %s\n", diverge_time, diverge_reason.c_str());
        }
      }
      if (!plant.q().allFinite() || !plant.qd().allFinite()) {
        status |= peic::lcmt_robot_state::STATUS_PLANT_FAULT;
        publish_state(k + 1);
        std::fprintf(stderr, "peic_plant: the simulation became non-finite at t = %.3f s\n", (k + 1) * T);
        exit_code = 4;
        break;
      }
    }
    if (exit_code == 0) {
      // End of run: the last state again, flagged, so that the controller stops instead of
      // taking the silence for a dead plant; the next sequence numbers (a receiver ignores a
      // repeated one), 3 times in case a datagram is lost. Then the files.
      msg.status = status | peic::lcmt_robot_state::STATUS_END_OF_RUN;
      if (qm.size() == N)
        for (int i = 0; i < N; ++i) msg.position[i] = qm[i];  // the reading, without an injected fault
      for (int i = 0; i < 3; ++i) {
        ++msg.sequence;
        node.lcm().publish(state_ch, &msg);
        record_state();
      }
    }
    node.stop();
    if (!summary.empty()) {
      using peic::cli::Json;
      const auto& c = commands.counters();
      Json j;
      j["robot"] = cfg.run.robot;
      j["config"] = peic::cli::absolute(config);                    // what peic_replay renders the run with
      j["mjcf"] = peic::resolve_data_path(repo, cfg.mjcf);         // the plant's model (--plant-model if given)
      j["mode"] = realtime ? "realtime" : "lockstep";
      j["rate_hz"] = cfg.run.rate_hz;
      j["periods"] = periods_run;
      j["duration_s"] = periods_run * T;
      j["diverged"] = diverged;
      j["diverge_time_s"] = diverge_time;  // -1 when it did not diverge
      j["diverge_reason"] = diverge_reason;
      j["commands_applied"] = commands_applied;
      j["watchdog_periods"] = watchdog_periods;
      j["watchdog"] = {{"timeout_ms", watchdog_s * 1e3}, {"trips", watchdog_trips}};
      if (watchdog_trips > 0)
      {
        j["watchdog"]["first_trip"] = {{"t_s", first_trip_t}, {"after_last_command_ms", first_trip_after_ms}};
        j["watchdog"]["last_trip"] = {{"t_s", last_trip_t},
                                      {"after_last_command_ms", last_trip_after_ms},
                                      {"planned_after_last_command_ms", last_trip_planned_after_ms}};
      }
      j["commands"] = {{"malformed", c.malformed.load()},     {"non_finite", c.non_finite.load()},
                       {"other_sender", c.other_sender.load()}, {"out_of_order", c.out_of_order.load()},
                       {"resyncs", c.resyncs.load()}};
      j["round_trip_us"] = peic::cli::percentiles(round_trip);
      if (realtime) {
        j["step_lateness_us"] = peic::cli::percentiles(lateness);
        j["host_stalls"] = {{"policy", stall_policy},
                            {"threshold_ms", stall_ms},
                            {"count", host_stalls},
                            {"total_ms", stalled_ns * 1e-6},
                            {"longest_ms", longest_stall_ns * 1e-6},
                            {"paused_ms", paused_ns * 1e-6},
                            {"caught_up_periods", late_periods}};
      }
      j["exit_code"] = exit_code;
      peic::cli::write_json_file(summary, j);
    }
    if (!state_log.empty()) {
      const std::string tmp = state_log + ".tmp";
      bool ok = false;
      {
        lcm::LogFile out(tmp, "w");
        ok = out.good();
        for (std::size_t i = 0; ok && i < sent_states.size(); ++i) {
          lcm::LogEvent ev;
          ev.eventnum = static_cast<int64_t>(i);
          ev.timestamp = sent_states[i].first;
          ev.channel = state_ch;
          ev.datalen = static_cast<int32_t>(sent_states[i].second.size());
          ev.data = sent_states[i].second.data();
          ok = out.writeEvent(&ev) == 0;
        }
      }
      if (!ok || std::rename(tmp.c_str(), state_log.c_str()) != 0) {
        std::fprintf(stderr, "peic_plant: could not write %s\n", state_log.c_str());
        if (exit_code == 0) exit_code = 1;
      }
    }
    if (want_truth) {
      const std::string& path = truth_csv;
      const std::string tmp = path + ".tmp";
      std::ofstream f(tmp);
      f << "t,sequence";
      for (int i = 0; i < N; ++i) f << ",q" << i + 1;
      for (int i = 0; i < N; ++i) f << ",qd" << i + 1;
      for (int i = 0; i < n; ++i) f << ",u" << i + 1;
      f << ",status\n";
      f.precision(17);
      for (const TruthRow& r : truth) {
        f << r.t << ',' << r.seq;
        for (double v : r.q) f << ',' << v;
        for (double v : r.qd) f << ',' << v;
        for (double v : r.u) f << ',' << v;
        f << ',' << r.status << '\n';
      }
      f.close();
      if (!f || std::rename(tmp.c_str(), path.c_str()) != 0) throw peic::FileError(path, "could not write");
    }
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_plant: done: %lld commands applied, %lld periods with the watchdog's zero input, "
                 "%llu malformed and %llu non-finite commands dropped\n",
                 static_cast<long long>(commands_applied), static_cast<long long>(watchdog_periods),
                 static_cast<unsigned long long>(commands.counters().malformed.load()),
                 static_cast<unsigned long long>(commands.counters().non_finite.load()));
    return exit_code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_plant: error: %s\n", e.what());
    return 1;
  }
}
