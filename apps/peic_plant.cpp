// peic_plant: the MuJoCo "robot" as its own process. Publishes the sensed
// state (encoder angles, velocity estimates; never accelerations or
// simulator internals) once per control period and applies the newest
// command with a zero-order hold. Options and wiring: the loop -- pacing,
// the amplifier-style command watchdog, the host-stall pause, the end of run
// -- is rt::PlantLoop's (rt/plant_loop.hpp), the robot sim::MujocoRobot, the
// transport lcm::LcmPlantLink, the records apps::PlantRecords.
#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "common/cli.hpp"
#include "common/lcm_cli.hpp"
#include "common/summary_json.hpp"
#include "peic/core/error.hpp"
#include "peic/lcm/links.hpp"
#include "peic/rt/plant_loop.hpp"
#include "peic/rt/realtime.hpp"
#include "peic/sim/plant.hpp"
#include "peic/sim/plant_setup.hpp"
#include "peic/sim/robot.hpp"
#include "peic/sim/sensors.hpp"
#include "plant/records.hpp"

namespace {

const char* kUsage =
    "usage: peic_plant --config EXPERIMENT.yaml [options]\n"
    "Runs the MuJoCo plant of an experiment and talks to a controller over LCM. At the end of\n"
    "its run (duration done, SIGINT/SIGTERM) it publishes its last state again flagged\n"
    "STATUS_END_OF_RUN (3 times), then writes its files. The file's safety: and realtime:\n"
    "sections give the settings marked (file); a flag overrides the file.";
const char* kFooter =
    "Exit status: 0 done, 1 setup error, 2 usage, 3 controller silent (lockstep), 4 simulation became non-finite.";

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_plant", kUsage, kFooter);
  std::string config, plant_model, rt_policy, stall_policy, url = peic::lcm::kDefaultUrl;
  peic::lcm::LinkChannels channels;
  std::string summary, truth_csv, repo_arg, ready_file, state_log;
  bool lockstep = false, realtime = false;
  double duration = 0, watchdog_ms = 0, stall_ms = 0, silence_s = 0, balance_limit = 0, inject_nan_s = 0;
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
  CLI::Option* policy_opt =
      app.add_option("--rt-policy", rt_policy,
                     "--realtime: ignore | preferred (file; default: SCHED_FIFO 70 if permitted) | required")
          ->option_text("POLICY")
          ->check(peic::cli::one_of({"ignore", "preferred", "required"}));
  CLI::Option* duration_opt =
      app.add_option("--duration", duration, "plant time to run (default: the config's duration_s)")->option_text("S");
  CLI::Option* watchdog_opt =
      app.add_option("--watchdog-ms", watchdog_ms,
                     "no fresh command for this long -> input zero, flagged (file, real time; default 20; lockstep 1000)")
          ->option_text("MS");
  CLI::Option* stall_ms_opt =
      app.add_option("--stall-ms", stall_ms,
                     "--realtime: a physics step this late means the host itself stalled (file; default 10)")
          ->option_text("MS")
          ->check(peic::cli::positive());
  CLI::Option* stall_policy_opt =
      app.add_option("--stall-policy", stall_policy,
                     "--realtime: pause (file; default: the simulated world stops while its host is frozen) |\n"
                     "catch-up (simulate the frozen time at once, with the input of that moment)")
          ->option_text("P")
          ->check(peic::cli::one_of({"pause", "catch-up"}));
  CLI::Option* silence_opt =
      app.add_option("--exit-after-silence", silence_s, "lockstep: exit 3 when no command came for this long (file; default 5)")
          ->option_text("S");
  peic::cli::add_lcm_options(app, url, channels, sender_id, "this plant's id in its states (default 1)",
                             "--controller-id", controller_id, "accept commands only from this sender (default: any)");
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
    // the deployment's settings: the file's safety: and realtime:, the flags over them
    if (!policy_opt->count()) rt_policy = cfg.run.realtime.plant.policy;
    if (!stall_ms_opt->count()) stall_ms = cfg.run.realtime.stall_ms;
    if (!stall_policy_opt->count()) stall_policy = cfg.run.realtime.stall_policy;
    if (!silence_opt->count()) silence_s = cfg.run.safety.controller_silence_s;
    // Lockstep: plant time stands still while it waits, so the watchdog can be long.
    if (!watchdog_opt->count()) watchdog_ms = realtime ? cfg.run.safety.watchdog_ms : 1000.0;
    if (balance_opt->count() == 0) balance_limit = cfg.run.balance_loss_limit;
    peic::sim::MujocoPlant plant = peic::sim::make_plant(cfg, repo);
    peic::sim::SensorModel sensors(cfg.sensors);
    peic::sim::MujocoRobot robot(plant, sensors);
    const int N = plant.dof(), n = plant.num_inputs();
    const double T = 1.0 / cfg.run.rate_hz;
    const int substeps = peic::sim::substeps_per_period(plant, cfg.run.rate_hz, peic::resolve_data_path(repo, cfg.mjcf));
    if (duration_opt->count() == 0) duration = cfg.run.duration_s;
    const auto periods = static_cast<std::int64_t>(std::llround(duration * cfg.run.rate_hz));
    if (!(periods >= 0)) throw peic::Error("--duration must be >= 0 s");

    peic::rt::PlantLoopOptions loop_opt;
    loop_opt.period_ns = static_cast<std::int64_t>(std::llround(plant.timestep() * 1e9)) * substeps;
    loop_opt.substeps = substeps;
    loop_opt.pacing = realtime ? peic::rt::Pacing::kRealtime : peic::rt::Pacing::kLockstep;
    loop_opt.periods = periods;
    loop_opt.watchdog_ns = static_cast<std::int64_t>(watchdog_ms * 1e6);
    // A host stall (VM descheduled, SMI) freezes this process and the controller alike. A
    // real robot's physics would go on; the simulated world pauses instead, so that a freeze
    // of the simulating host is not charged to the controller. A late controller alone
    // still meets a plant on time (its watchdog zeroes the input).
    loop_opt.stall_ns = static_cast<std::int64_t>(stall_ms * 1e6);
    loop_opt.stall_policy = stall_policy == "pause" ? peic::rt::StallPolicy::kPause : peic::rt::StallPolicy::kCatchUp;
    loop_opt.silence_exit_ns = static_cast<std::int64_t>(silence_s * 1e9);
    loop_opt.read_timeout_ns = 0;  // the simulated sensors answer at once
    peic::rt::MonotonicClock clock;
    peic::rt::PlantLoop loop(loop_opt, clock);

    peic::lcm::Node node(url);
    std::unique_ptr<peic::lcm::StateRecord> record;
    if (!state_log.empty()) record = std::make_unique<peic::lcm::StateRecord>(periods + 8, 64 + 24 * N);
    peic::lcm::LcmPlantLink link(node, channels, N, n, sender_id, controller_id, record.get());
    const peic::lcm::StopGuard stop_node(node);  // the receive thread ends before the link goes
    const std::int64_t inject_at =
        inject_opt->count() ? static_cast<std::int64_t>(std::llround(inject_nan_s * cfg.run.rate_hz)) : -1;
    peic::apps::PlantRecords records(plant, cfg.run.description, balance_limit, T, periods, !truth_csv.empty(), inject_at);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);

    Eigen::VectorXd q0 = Eigen::VectorXd::Zero(N);
    if (!cfg.initial_q.empty()) q0 = Eigen::Map<const Eigen::VectorXd>(cfg.initial_q.data(), cfg.initial_q.size());
    robot.reset(q0);

    if (realtime) {  // the simulated hardware keeps its own pace, as a real robot's firmware would
      peic::rt::RealtimeOptions ro;
      ro.policy = peic::rt::parse_realtime_policy(rt_policy);
      ro.fifo_priority = cfg.run.realtime.plant.priority;
      ro.cpu = cfg.run.realtime.plant.cpu;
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
                 cfg.run.robot.c_str(), realtime ? "realtime" : "lockstep", N, cfg.run.rate_hz, substeps,
                 plant.timestep(), static_cast<long long>(periods));
    if (!ready_file.empty()) peic::cli::write_ready_file(ready_file, "peic_plant");

    const peic::rt::PlantReport& report = loop.run(robot, link, g_stop, &records);
    const int exit_code = report.exit == peic::rt::PlantExit::kControllerSilent ? 3
                          : report.exit == peic::rt::PlantExit::kPlantFault     ? 4
                                                                                : 0;
    node.stop();
    if (!summary.empty())
      peic::cli::write_json_file(
          summary, peic::apps::plant_summary({cfg.run.robot, peic::cli::absolute(config),
                                              peic::resolve_data_path(repo, cfg.mjcf), realtime ? "realtime" : "lockstep",
                                              cfg.run.rate_hz, loop_opt, stall_policy, report, records, link.counters(),
                                              exit_code}));
    int status = exit_code;
    if (record) {
      try {
        record->write(state_log, channels.state);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "peic_plant: could not write %s\n", state_log.c_str());
        if (status == 0) status = 1;
      }
    }
    if (!truth_csv.empty()) records.write_truth_csv(truth_csv);
    const auto& c = link.counters();
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_plant: done: %lld commands applied, %lld periods with the watchdog's zero input, "
                 "%llu malformed and %llu non-finite commands dropped\n",
                 static_cast<long long>(report.commands_applied), static_cast<long long>(report.watchdog_periods),
                 static_cast<unsigned long long>(c.malformed.load()), static_cast<unsigned long long>(c.non_finite.load()));
    return status;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_plant: error: %s\n", e.what());
    return 1;
  }
}
