// peic_controller: the control loop as its own process, against a plant
// (simulated or real) over LCM. Options and wiring: the loop, its timing and
// its reactions are rt::ControlLoop's (rt/control_loop.hpp), the transport
// lcm::LcmControlLink's, the logging apps::ControllerTelemetry's.
//
//  * compute on arrival (--trigger arrival, the default): a step as soon as the
//    plant's state lands, the fixed-rate clock only as the watchdog for a
//    missing state; or fixed rate on CLOCK_MONOTONIC against absolute
//    deadlines (--trigger clock); or one step per new state and a long wait
//    for it (--trigger state, for lockstep runs);
//  * mlockall, stack prefault and SCHED_FIFO when permitted (--realtime);
//  * the loop neither allocates, blocks on I/O nor logs to disk: states come
//    from the receive thread through a lock-free mailbox, telemetry goes to a
//    logger thread through a lock-free ring; only the command is published
//    from the loop, within the period;
//  * safety: a stale state, a non-finite or out-of-range reading, the plant's
//    fault flag, a non-finite command -> safe command (zero input), counted; if
//    it lasts longer than the grace period, a clean exit with status 3;
//  * SIGINT/SIGTERM, or the plant's end of run (a state flagged
//    STATUS_END_OF_RUN): shutdown command, flush, results, exit 0.
// The experiment file's safety: and realtime: sections give the settings; the
// flags override them.
#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "common/cli.hpp"
#include "common/lcm_cli.hpp"
#include "common/summary_json.hpp"
#include "controller/results.hpp"
#include "controller/telemetry.hpp"
#include "peic/control/config.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/core/error.hpp"
#include "peic/lcm/links.hpp"
#include "peic/rt/control_loop.hpp"
#include "peic/rt/realtime.hpp"
#include "peic/rt/supervisor.hpp"

namespace {

const char* kUsage =
    "usage: peic_controller --config EXPERIMENT.yaml [options]\n"
    "Runs the experiment's controller in a fixed-rate loop against a plant over LCM. The file's safety: and\n"
    "realtime: sections give the settings below marked (file); a flag overrides the file.";
const char* kFooter =
    "Exit status: 0 stopped by SIGINT/SIGTERM or the plant ended the run, 1 setup error, 2 usage,\n"
    "3 safety exit (reason on stderr).";

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_controller", kUsage, kFooter);
  std::string config, gp_model, trigger, rt_policy, url = peic::lcm::kDefaultUrl;
  peic::lcm::LinkChannels channels;
  peic::apps::TelemetryOptions telemetry;
  std::string results, repo_arg, ready_file;
  double bem_budget_ms = 0, phase_lock_us = 0, arrival_slack_periods = 0, stale_periods = 0, stale_ms = 0, grace_s = 0;
  double wait_first_s = 0, vel_limit = 0;
  int priority = 0, cpu = -1;
  std::int32_t plant_id = 1;
  app.add_option("--config", config, "experiment config (robot, law, model, GP file, gains, trajectory, rate)")
      ->required()
      ->option_text("FILE");
  app.add_option("--gp-model", gp_model, "GP model file for a GP-based controller (default: the config's)")
      ->option_text("FILE");
  CLI::Option* bem_opt =
      app.add_option("--bem-time-budget-ms", bem_budget_ms,
                     "wall-clock budget of one BEM solve (0: none; default: the config's, none with --trigger state)")
          ->option_text("MS");
  CLI::Option* trigger_opt =
      app.add_option("--trigger", trigger,
                     "arrival: step as soon as a state arrives, the clock as watchdog (file; default);\n"
                     "clock: fixed rate on absolute deadlines; state: one step per new state (lockstep)")
          ->option_text("arrival|clock|state")
          ->check(peic::cli::one_of({"arrival", "clock", "state"}));
  CLI::Option* policy_opt =
      app.add_option("--realtime", rt_policy,
                     "ignore | preferred (file; default: try, warn once) | required (exit 1 without it)")
          ->option_text("POLICY")
          ->check(peic::cli::one_of({"ignore", "preferred", "required"}));
  CLI::Option* priority_opt =
      app.add_option("--priority", priority, "SCHED_FIFO priority (file; default 80)")->option_text("N");
  CLI::Option* cpu_opt = app.add_option("--cpu", cpu, "pin the loop to CPU N (file)")->option_text("N");
  CLI::Option* slack_opt =
      app.add_option("--arrival-slack", arrival_slack_periods,
                     "arrival trigger: a state later than K periods after its due time -> a cycle without it\n"
                     "(re-sends the last command; the state's age decides stale; file; default 0.5)")
          ->option_text("K")
          ->check(CLI::Range(0.0, 0.999));
  CLI::Option* phase_opt =
      app.add_option("--phase-lock-us", phase_lock_us,
                     "clock trigger: wake US after the plant's state arrives (0: free-running; file; default 300)")
          ->option_text("US");
  CLI::Option* stale_periods_opt =
      app.add_option("--stale-periods", stale_periods, "a state older than K periods -> safe command (file; default 2)")
          ->option_text("K");
  CLI::Option* stale_ms_opt =
      app.add_option("--stale-ms", stale_ms, "the same in milliseconds (overrides; default for --trigger state: 200)")
          ->option_text("MS");
  CLI::Option* grace_opt =
      app.add_option("--grace-s", grace_s, "a safety reaction lasting longer than S -> exit 3 (file; default 0.25)")
          ->option_text("S");
  CLI::Option* wait_opt =
      app.add_option("--wait-first-s", wait_first_s, "exit 3 when no state came within S at start (file; default 10)")
          ->option_text("S");
  CLI::Option* vel_opt =
      app.add_option("--velocity-limit", vel_limit, "|qd| beyond V rad/s is an out-of-range reading (file; default 100)")
          ->option_text("V");
  peic::cli::add_lcm_options(app, url, channels, telemetry.sender_id, "this controller's id (default 2)", "--plant-id",
                             plant_id, "accept states only from N (default 1)");
  app.add_option("--status-channel", telemetry.status_channel, "telemetry (default PEIC_STATUS)")->option_text("NAME");
  app.add_option("--status-every", telemetry.status_every, "publish every K-th step (default 4)")->option_text("K");
  app.add_option("--log-csv", telemetry.csv_path, "one row per step (written by the logger thread)")->option_text("FILE");
  app.add_option("--results", results, "JSON summary: latencies, deadline misses, safety reactions, exit reason")
      ->option_text("FILE");
  app.add_option("--progress-s", telemetry.progress_s,
                 "every S seconds a progress line on stderr (cycles, misses, safe stops, max |q_u|)")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  app.add_option("--repo", repo_arg, "where the config's relative paths start (default: the source tree)")
      ->option_text("DIR");
  app.add_option("--ready-file", ready_file,
                 "once subscribed and about to enter the loop, write FILE (FILE.tmp renamed):\n"
                 "{\"program\": \"peic_controller\", \"pid\": PID}")
      ->option_text("FILE");
  app.parse_or_exit(argc, argv);
  const std::string repo = peic::cli::data_root(repo_arg);

  try {
    peic::control::ControllerSetup cfg = peic::control::load_controller_setup(config);
    // the deployment's settings: the file's safety: and realtime:, the flags over them
    const peic::SafetySettings& fs = cfg.run.safety;
    const peic::RealtimeSettings& fr = cfg.run.realtime;
    if (!trigger_opt->count()) trigger = fr.trigger;
    if (!policy_opt->count()) rt_policy = fr.controller.policy;
    if (!priority_opt->count()) priority = fr.controller.priority;
    if (!cpu_opt->count()) cpu = fr.controller.cpu;
    if (!slack_opt->count()) arrival_slack_periods = fr.arrival_slack_periods;
    if (!phase_opt->count()) phase_lock_us = fr.phase_lock_us;
    if (!stale_periods_opt->count()) stale_periods = fs.stale_periods;
    if (!grace_opt->count()) grace_s = fs.grace_s;
    if (!wait_opt->count()) wait_first_s = fs.wait_first_s;
    if (!vel_opt->count()) vel_limit = fs.velocity_limit;
    const bool lockstep = trigger == "state";
    // Lockstep runs are deterministic: the plant waits, so the BEM's wall-clock
    // budget is off there unless asked for; its iteration budget still bounds it.
    if (bem_opt->count()) cfg.bem.time_budget_s = bem_budget_ms * 1e-3;
    else if (lockstep) cfg.bem.time_budget_s = 0.0;
    if (!gp_model.empty()) cfg.gp_model = peic::cli::absolute(gp_model);
    peic::control::ControllerStack stack = peic::control::make_controller(cfg, repo);
    peic::control::BalanceController& controller = *stack.controller;
    const int N = stack.model->dof();
    const double T = 1.0 / cfg.run.rate_hz;
    const auto period_ns = static_cast<std::int64_t>(std::llround(T * 1e9));
    if (stale_ms_opt->count() == 0) stale_ms = lockstep ? 200.0 : stale_periods * T * 1e3;
    const auto stale_ns = static_cast<std::int64_t>(stale_ms * 1e6);

    peic::rt::RealtimeOptions rt_opt;
    rt_opt.policy = peic::rt::parse_realtime_policy(rt_policy);
    rt_opt.fifo_priority = priority;
    rt_opt.cpu = cpu;
    peic::rt::LoopOptions loop_opt;
    loop_opt.period_ns = period_ns;
    loop_opt.trigger = lockstep             ? peic::rt::Trigger::kState
                       : trigger == "clock" ? peic::rt::Trigger::kClock
                                            : peic::rt::Trigger::kArrival;
    loop_opt.arrival_slack_ns = static_cast<std::int64_t>(arrival_slack_periods * period_ns);
    loop_opt.phase_lock_ns = static_cast<std::int64_t>(phase_lock_us * 1e3);
    loop_opt.state_wait_ns = stale_ns;
    peic::rt::SafetyOptions safety;
    safety.stale_s = stale_ns * 1e-9;
    safety.grace_s = grace_s;
    safety.wait_first_s = wait_first_s;
    safety.velocity_limit = vel_limit;
    // balance: |q_u| (model coordinates) within the config's limit; the actuated coordinates unbounded
    safety.position_limits = peic::VecNd::Constant(N, std::numeric_limits<double>::infinity());
    for (int i = cfg.run.n; i < N; ++i) safety.position_limits[i] = cfg.run.balance_loss_limit;
    peic::rt::MonotonicClock clock;
    peic::rt::ControlLoop loop(loop_opt, safety, clock);

    peic::lcm::Node node(url);
    peic::lcm::LcmControlLink link(node, channels, cfg.run.description, telemetry.sender_id, plant_id);
    const peic::lcm::StopGuard stop_node(node);  // the receive thread ends before the link goes
    peic::control::Command cmd;
    // Logger thread: CSV rows and telemetry messages, off the real-time path (started before
    // configure_realtime: it stays an ordinary thread).
    peic::apps::ControllerTelemetry log(telemetry, node, controller, cmd, clock);

    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    const peic::rt::RealtimeStatus rts = peic::rt::configure_realtime(rt_opt);
    std::fprintf(stderr, "peic_controller: %s\n", rts.message.c_str());
    if (!rts.ok) return 1;
    // The receive thread starts after configure_realtime and so inherits its SCHED_FIFO
    // priority: states must not wait behind ordinary processes on their way to the loop.
    node.start();
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_controller: %s, law %s, model %s, %.0f Hz, trigger %s\n", cfg.run.name.c_str(),
                   peic::to_string(cfg.law), stack.model->name().c_str(), cfg.run.rate_hz, trigger.c_str());
    if (!ready_file.empty()) peic::cli::write_ready_file(ready_file, "peic_controller");

    // ---- the real-time loop: the law is all that is the program's ----
    peic::control::SensorReading reading;
    const peic::rt::ExitReport& report = loop.run(
        link,
        [&](const peic::rt::RobotState& s, peic::VecNd& u) {
          reading.t = s.utime * 1e-6;
          reading.q = s.q;
          reading.qd = s.qd;
          controller.step(reading, reading.t, cmd);
          u = cmd.u;
        },
        g_stop, &log);

    const peic::apps::ControllerExit exit = peic::apps::controller_exit(report, channels.state, wait_first_s);
    if (!log.close()) std::fprintf(stderr, "peic_controller: could not write %s\n", telemetry.csv_path.c_str());
    node.stop();
    if (!results.empty())
      peic::cli::write_json_file(results, peic::apps::controller_results({cfg, trigger, loop_opt, safety, rt_opt, rts, report,
                                                                        controller.data(), link.counters(),
                                                                        log.dropped(), exit}));
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr,
                 "peic_controller: %s; %lld cycles, %lld steps, %lld deadline misses, %lld safety reactions; "
                 "step p50 %.1f us p99 %.1f us max %.1f us; wake p99 %.1f us\n",
                 exit.reason.c_str(), static_cast<long long>(report.cycles), static_cast<long long>(report.steps),
                 static_cast<long long>(report.deadline_misses), static_cast<long long>(report.safe_events),
                 report.step_us.percentile(0.5), report.step_us.percentile(0.99), report.step_us.max(),
                 report.wake_latency_us.percentile(0.99));
    return exit.code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_controller: error: %s\n", e.what());
    return 1;
  }
}
