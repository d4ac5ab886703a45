// peic_controller: the control loop as its own process, against a plant
// (simulated or real) over LCM.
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
//  * safety: a stale state, a non-finite or out-of-range reading, or the
//    plant's fault flag -> safe command (zero input), counted; if it lasts
//    longer than --grace-s, a clean exit with status 3 and the reason.
//  * SIGINT/SIGTERM, or the plant's end of run (a state flagged
//    STATUS_END_OF_RUN): shutdown command, flush, results, exit 0.
#include <signal.h>

#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "common/cli.hpp"
#include "common/gains_json.hpp"
#include "common/summary_json.hpp"
#include "peic/control/analysis.hpp"
#include "peic/control/config.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/core/error.hpp"
#include "peic/lcm/transport.hpp"
#include "peic/rt/control_loop.hpp"
#include "peic/rt/histogram.hpp"
#include "peic/rt/mailbox.hpp"
#include "peic/rt/realtime.hpp"
#include "peic/rt/supervisor.hpp"

namespace {

const char* kUsage =
    "usage: peic_controller --config EXPERIMENT.yaml [options]\n"
    "Runs the experiment's controller in a fixed-rate loop against a plant over LCM.";
const char* kFooter =
    "Exit status: 0 stopped by SIGINT/SIGTERM or the plant ended the run, 1 setup error, 2 usage,\n"
    "3 safety exit (reason on stderr).";

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

const char* const kEndOfRun = "the plant ended the run";

// One step as the logger sees it (trivially copyable, fixed size).
struct CycleRecord {
  std::int64_t sequence = 0, utime = 0;
  int N = 0, n = 0, m = 0;
  double q[peic::kMaxDof] = {}, qd[peic::kMaxDof] = {}, ref[peic::kMaxDof] = {}, qe[peic::kMaxDof] = {};
  double u[peic::kMaxDof] = {}, var[peic::kMaxDof] = {};
  double dua[peic::kMaxDof * peic::kMaxDof] = {};  // Dbar_ua (m x n, row-major) at q: p_a = V^T q_a, eq. (8)
  double step_us = 0, wake_us = 0, age_us = 0;
  int safety = 0;
  bool saturated = false, bem_ok = true, stepped = false;
  std::int64_t deadline_misses = 0, safe_stops = 0, bem_failures = 0;
};

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_controller", kUsage, kFooter);
  std::string config, gp_model, trigger = "arrival", rt_policy = "preferred", url = peic::lcm::kDefaultUrl;
  std::string state_ch = "PEIC_STATE", cmd_ch = "PEIC_COMMAND", status_ch = "PEIC_STATUS";
  std::string log_csv, results, repo_arg, ready_file;
  double bem_budget_ms = 0, phase_lock_us = 300.0, arrival_slack_periods = 0.5, stale_periods = 2, stale_ms = 0, grace_s = 0.25;
  double wait_first_s = 10.0, vel_limit = 100.0, progress_s = 0.0;
  int priority = 80, cpu = -1;
  long status_every = 4;
  std::int32_t sender_id = 2, plant_id = 1;
  app.add_option("--config", config, "experiment config (robot, law, model, GP file, gains, trajectory, rate)")
      ->required()
      ->option_text("FILE");
  app.add_option("--gp-model", gp_model, "GP model file for a GP-based controller (default: the config's)")
      ->option_text("FILE");
  CLI::Option* bem_opt =
      app.add_option("--bem-time-budget-ms", bem_budget_ms,
                     "wall-clock budget of one BEM solve (0: none; default: the config's, none with --trigger state)")
          ->option_text("MS");
  app.add_option("--trigger", trigger,
                 "arrival: step as soon as a state arrives, the clock as watchdog (default);\n"
                 "clock: fixed rate on absolute deadlines; state: one step per new state (lockstep)")
      ->option_text("arrival|clock|state")
      ->check(peic::cli::one_of({"arrival", "clock", "state"}));
  app.add_option("--realtime", rt_policy, "ignore | preferred (default: try, warn once) | required (exit 1 without it)")
      ->option_text("POLICY")
      ->check(peic::cli::one_of({"ignore", "preferred", "required"}));
  app.add_option("--priority", priority, "SCHED_FIFO priority (default 80)")->option_text("N");
  app.add_option("--cpu", cpu, "pin the loop to CPU N")->option_text("N");
  app.add_option("--arrival-slack", arrival_slack_periods,
                 "arrival trigger: a state later than K periods after its due time -> a cycle without it\n"
                 "(re-sends the last command; the state's age decides stale; default 0.5)")
      ->option_text("K")
      ->check(CLI::Range(0.0, 0.999));
  app.add_option("--phase-lock-us", phase_lock_us,
                 "clock trigger: wake US after the plant's state arrives (0: free-running; default 300)")
      ->option_text("US");
  app.add_option("--stale-periods", stale_periods, "a state older than K periods -> safe command (default 2)")
      ->option_text("K");
  CLI::Option* stale_ms_opt =
      app.add_option("--stale-ms", stale_ms, "the same in milliseconds (overrides; default for --trigger state: 200)")
          ->option_text("MS");
  app.add_option("--grace-s", grace_s, "a safety reaction lasting longer than S -> exit 3 (default 0.25)")
      ->option_text("S");
  app.add_option("--wait-first-s", wait_first_s, "exit 3 when no state came within S at start (default 10)")
      ->option_text("S");
  app.add_option("--velocity-limit", vel_limit, "|qd| beyond V rad/s is an out-of-range reading (default 100)")
      ->option_text("V");
  app.add_option("--lcm-url", url, std::string("(default ") + peic::lcm::kDefaultUrl + ")")->option_text("URL");
  app.add_option("--state-channel", state_ch, "(default PEIC_STATE)")->option_text("NAME");
  app.add_option("--command-channel", cmd_ch, "(default PEIC_COMMAND)")->option_text("NAME");
  app.add_option("--status-channel", status_ch, "telemetry (default PEIC_STATUS)")->option_text("NAME");
  app.add_option("--status-every", status_every, "publish every K-th step (default 4)")->option_text("K");
  app.add_option("--sender-id", sender_id, "this controller's id (default 2)")->option_text("N");
  app.add_option("--plant-id", plant_id, "accept states only from N (default 1)")->option_text("N");
  app.add_option("--log-csv", log_csv, "one row per step (written by the logger thread)")->option_text("FILE");
  app.add_option("--results", results, "JSON summary: latencies, deadline misses, safety reactions, exit reason")
      ->option_text("FILE");
  app.add_option("--progress-s", progress_s,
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
  const bool lockstep = trigger == "state";
  const std::string repo = peic::cli::data_root(repo_arg);

  peic::rt::RealtimeOptions rt_opt;
  rt_opt.policy = peic::rt::parse_realtime_policy(rt_policy);  // checked by the parser
  rt_opt.fifo_priority = priority;
  rt_opt.cpu = cpu;

  try {
    peic::control::ControllerSetup cfg = peic::control::load_controller_setup(config);
    // Lockstep runs are deterministic: the plant waits, so the BEM's wall-clock
    // budget is off there unless asked for; its iteration budget still bounds it.
    if (bem_opt->count()) cfg.bem.time_budget_s = bem_budget_ms * 1e-3;
    else if (lockstep) cfg.bem.time_budget_s = 0.0;
    if (!gp_model.empty()) cfg.gp_model = peic::cli::absolute(gp_model);
    peic::control::ControllerStack stack = peic::control::make_controller(cfg, repo);
    peic::control::BalanceController& controller = *stack.controller;
    const int N = stack.model->dof(), n = stack.model->num_actuated(), m = N - n;
    const peic::RobotDescription& rd = cfg.run.description;
    const double T = 1.0 / cfg.run.rate_hz;
    const auto period_ns = static_cast<std::int64_t>(std::llround(T * 1e9));
    if (stale_ms_opt->count() == 0) stale_ms = lockstep ? 200.0 : stale_periods * T * 1e3;
    const auto stale_ns = static_cast<std::int64_t>(stale_ms * 1e6);
    const auto phase_lock_ns = static_cast<std::int64_t>(phase_lock_us * 1e3);
    status_every = std::max(1L, status_every);

    peic::lcm::Node node(url);
    peic::lcm::StateListener states(node, state_ch, N, plant_id);

    std::FILE* csv = nullptr;
    std::string csv_path, csv_tmp;
    if (!log_csv.empty()) {
      csv_path = log_csv;
      csv_tmp = csv_path + ".tmp";
      csv = std::fopen(csv_tmp.c_str(), "w");
      if (!csv) throw peic::FileError(csv_path, "cannot open for writing");
      std::fprintf(csv, "t,sequence");
      for (int i = 0; i < N; ++i) std::fprintf(csv, ",q%d", i + 1);
      for (int i = 0; i < N; ++i) std::fprintf(csv, ",qd%d", i + 1);
      for (int i = 0; i < n; ++i) std::fprintf(csv, ",ref%d", i + 1);
      for (int i = 0; i < m; ++i) std::fprintf(csv, ",bem%d", i + 1);
      for (int i = 0; i < n; ++i) std::fprintf(csv, ",pa%d", i + 1);
      for (int i = 0; i < n; ++i) std::fprintf(csv, ",u%d", i + 1);
      for (int i = 0; i < N; ++i) std::fprintf(csv, ",var%d", i + 1);
      std::fprintf(csv, ",saturated,bem_ok,safety,step_us,wake_us,age_us\n");
    }

    const std::int64_t progress_ns = static_cast<std::int64_t>(progress_s * 1e9);
    // Logger thread: CSV rows and telemetry messages, off the real-time path.
    auto ring = std::make_unique<peic::rt::SpscRing<CycleRecord, 8192>>();
    std::atomic<bool> logger_run{true};
    std::thread logger([&] {
      peic::lcmt_controller_status st{};
      st.sender_id = sender_id;
      CycleRecord r;
      long count = 0;
      std::int64_t next_progress = peic::rt::monotonic_ns() + progress_ns;
      double max_qu = 0.0;
      auto drain = [&] {
        while (ring->pop(r)) {
          for (int i = n; i < N; ++i) max_qu = std::max(max_qu, std::abs(r.q[i]));
          if (progress_ns > 0 && peic::rt::monotonic_ns() >= next_progress) {
            next_progress += progress_ns;
            std::fprintf(stderr, "peic_controller: progress: %ld cycles, %lld deadline misses, %lld safe stops, max |q_u| %.4f\n",
                         count, static_cast<long long>(r.deadline_misses), static_cast<long long>(r.safe_stops), max_qu);
            max_qu = 0.0;
          }
          if (csv && r.stepped) {
            std::fprintf(csv, "%.9f,%lld", r.utime * 1e-6, static_cast<long long>(r.sequence));
            for (int i = 0; i < N; ++i) std::fprintf(csv, ",%.17g", r.q[i]);
            for (int i = 0; i < N; ++i) std::fprintf(csv, ",%.17g", r.qd[i]);
            for (int i = 0; i < n; ++i) std::fprintf(csv, ",%.17g", r.ref[i]);
            for (int i = 0; i < m; ++i) std::fprintf(csv, ",%.17g", r.qe[i]);
            const Eigen::VectorXd pa = peic::control::actuated_in_svd_coordinates(
                Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(r.dua, m, n),
                Eigen::Map<const Eigen::VectorXd>(r.q, n));
            for (int i = 0; i < n; ++i) std::fprintf(csv, ",%.17g", pa[i]);
            for (int i = 0; i < n; ++i) std::fprintf(csv, ",%.17g", r.u[i]);
            for (int i = 0; i < N; ++i) std::fprintf(csv, ",%.9g", r.var[i]);
            std::fprintf(csv, ",%d,%d,%d,%.2f,%.2f,%.2f\n", r.saturated, r.bem_ok, r.safety, r.step_us, r.wake_us, r.age_us);
          }
          if (++count % status_every == 0) {
            st.utime = r.utime;
            st.sequence = r.sequence;
            st.num_coords = static_cast<int8_t>(N);
            st.reference.assign(N, 0.0);
            st.error.assign(N, 0.0);
            st.error_rate.assign(N, 0.0);
            for (int i = 0; i < N; ++i) {
              st.reference[i] = i < n ? r.ref[i] : r.qe[i - n];
              st.error[i] = r.q[i] - st.reference[i];
            }
            st.num_unactuated = static_cast<int8_t>(m);
            st.bem.assign(r.qe, r.qe + m);
            st.num_gp_channels = static_cast<int8_t>(N);
            st.gp_variance.assign(r.var, r.var + N);
            st.num_inputs = static_cast<int8_t>(n);
            st.input.assign(r.u, r.u + n);
            st.saturated = r.saturated;
            st.step_us = r.step_us;
            st.wake_latency_us = r.wake_us;
            st.cycles = count;
            st.deadline_misses = r.deadline_misses;
            st.safe_stops = r.safe_stops;
            st.safety_flags = r.safety;
            st.bem_failures = r.bem_failures;
            node.lcm().publish(status_ch, &st);
          }
        }
      };
      while (logger_run.load()) {
        drain();
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
      drain();
    });

    // Preallocated command message: the loop only writes numbers into it.
    peic::lcmt_robot_command cmd_msg{};
    cmd_msg.sender_id = sender_id;
    cmd_msg.num_inputs = static_cast<int8_t>(n);
    cmd_msg.input.assign(n, 0.0);
    std::vector<std::uint8_t> cmd_buf(static_cast<std::size_t>(cmd_msg.getEncodedSize()) + 64);
    auto publish_command = [&](const peic::lcm::StateSample& s, int mode, const peic::VecNd* u) {
      cmd_msg.utime = s.utime;
      cmd_msg.sequence = s.sequence;
      cmd_msg.mode = static_cast<int8_t>(mode);
      cmd_msg.controller_utime = peic::rt::monotonic_ns() / 1000;
      for (int i = 0; i < n; ++i) cmd_msg.input[i] = u ? (*u)[i] : 0.0;
      const int len = cmd_msg.encode(cmd_buf.data(), 0, static_cast<int>(cmd_buf.size()));
      if (len > 0) node.lcm().publish(cmd_ch, cmd_buf.data(), static_cast<unsigned>(len));
    };

    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    const peic::rt::RealtimeStatus rts = peic::rt::configure_realtime(rt_opt);
    std::fprintf(stderr, "peic_controller: %s\n", rts.message.c_str());
    if (!rts.ok) {
      logger_run = false;
      logger.join();
      node.stop();
      return 1;
    }
    // The receive thread starts after configure_realtime and so inherits its SCHED_FIFO
    // priority: states must not wait behind ordinary processes on their way to the loop.
    node.start();
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_controller: %s, law %s, model %s, %.0f Hz, trigger %s\n", cfg.run.name.c_str(),
                 peic::to_string(cfg.law), stack.model->name().c_str(), cfg.run.rate_hz, trigger.c_str());
    if (!ready_file.empty()) {
      try {
        peic::cli::write_ready_file(ready_file, "peic_controller");
      } catch (const std::exception& e) {
        std::fprintf(stderr, "peic_controller: error: %s\n", e.what());
        logger_run = false;
        logger.join();
        node.stop();
        return 1;
      }
    }

    // ---- the real-time loop: timing in rt::ControlLoop, safety in rt::Supervisor ----
    peic::rt::MonotonicClock mono;
    peic::rt::LoopOptions loop_opt;
    loop_opt.period_ns = period_ns;
    loop_opt.trigger = lockstep           ? peic::rt::Trigger::kState
                       : trigger == "clock" ? peic::rt::Trigger::kClock
                                            : peic::rt::Trigger::kArrival;
    loop_opt.arrival_slack_ns = static_cast<std::int64_t>(arrival_slack_periods * period_ns);
    loop_opt.phase_lock_ns = phase_lock_ns;
    loop_opt.state_wait_ns = stale_ns;
    peic::rt::ControlLoop loop(loop_opt, mono);
    peic::rt::SafetyOptions safety_opt;
    safety_opt.stale_s = stale_ns * 1e-9;
    safety_opt.grace_s = grace_s;
    safety_opt.wait_first_s = wait_first_s;
    safety_opt.velocity_limit = vel_limit;
    // balance: |q_u| (model coordinates) within the config's limit; the actuated coordinates unbounded
    safety_opt.position_limits = peic::VecNd::Constant(N, std::numeric_limits<double>::infinity());
    for (int i = n; i < N; ++i) safety_opt.position_limits[i] = cfg.run.balance_loss_limit;
    peic::rt::Supervisor supervisor(safety_opt, mono.now_ns());

    peic::rt::LatencyHistogram age_hist;
    peic::lcm::StateSample s, last;
    std::uint64_t state_version = 0;
    bool have_state = false;
    peic::control::SensorReading reading;
    peic::VecNd joint_q(N), joint_qd(N), model_q(N);
    reading.q.resize(N);
    reading.qd.resize(N);
    peic::control::Command cmd;
    std::int64_t steps = 0;
    int exit_code = 0;
    std::string exit_reason = "stopped by signal";
    peic::rt::ExitCause exit_cause = peic::rt::ExitCause::kNone;
    unsigned exit_reasons = 0;
    bool ended = false;  // the plant ended the run
    // The first safety events, for the results (fixed size: the loop does not allocate).
    struct SafetyEvent {
      double t_s, reaction_ms, wake_late_ms, planned_ms, age_ms;
      unsigned reason;
      std::int64_t cycles;
    };
    constexpr int kEventsKept = 16;
    SafetyEvent events[kEventsKept] = {};
    int end_states = 0;  // consecutive states flagged STATUS_END_OF_RUN
    peic::lcm::StateSample end_state;  // the newest of them
    unsigned safety = peic::rt::kSafetyNone;

    auto poll = [&](std::int64_t& receive_ns, std::int64_t until_ns) {
      if (!states.wait_newer(s, &state_version, until_ns)) return false;
      receive_ns = s.receive_ns;
      return true;
    };
    auto step = [&](const peic::rt::Cycle& c) {
      using peic::rt::Reaction;
      using peic::rt::StepResult;
      bool fresh = c.fresh;
      if (fresh && s.valid && (s.status & peic::lcmt_robot_state::STATUS_END_OF_RUN)) {
        // The plant's end of run (its last state again): no reading to act on. The end when a
        // second one follows or the plant stays silent after it (below), so that one corrupted
        // status bit does not end a run.
        fresh = false;
        end_state = s;
        if (++end_states >= 2) {
          ended = true;
          return StepResult::kStop;
        }
      } else if (fresh) {
        end_states = 0;
      }
      if (fresh) {
        last = s;
        have_state = true;
      }
      if (!have_state) {
        if (supervisor.before_first_state(c.wake_ns).reaction == Reaction::kExit) {
          exit_cause = peic::rt::ExitCause::kNoFirstState;
          return StepResult::kStop;
        }
        return StepResult::kIdle;
      }
      // safety checks on what the sensors gave (positions in model coordinates)
      for (int i = 0; i < N; ++i) {
        joint_q[i] = last.position[i];
        joint_qd[i] = last.velocity[i];
      }
      rd.to_model(joint_q, model_q);
      peic::rt::StateView view;
      view.receive_ns = last.receive_ns;
      view.finite = last.valid;
      view.plant_fault =
          last.status & (peic::lcmt_robot_state::STATUS_PLANT_FAULT | peic::lcmt_robot_state::STATUS_SENSOR_FAULT);
      view.q = &model_q;
      view.qd = &joint_qd;
      const std::int64_t age_ns = c.wake_ns - last.receive_ns;
      const unsigned reasons = supervisor.assess(c.wake_ns, view);
      if ((reasons & peic::rt::kStale) && end_states > 0) {  // silent after its end of run: not a dead plant
        ended = true;
        return StepResult::kStop;
      }
      const peic::rt::Verdict v = supervisor.react(c.wake_ns, reasons);
      safety = v.reasons;
      CycleRecord rec;
      if (v.reaction == Reaction::kSafeStop || v.reaction == Reaction::kExit) {
        publish_command(last, peic::lcmt_robot_command::MODE_SAFE_STOP, nullptr);
        if (supervisor.safe_events() <= kEventsKept) {
          SafetyEvent& e = events[supervisor.safe_events() - 1];
          if (e.cycles++ == 0) {  // the event's first cycle: its reaction, on this process's clock
            e.t_s = last.utime * 1e-6;
            e.reason = v.reasons;
            e.reaction_ms = (mono.now_ns() - last.receive_ns) * 1e-6;
            e.wake_late_ms = c.wake_late_ns() * 1e-6;
            e.planned_ms = (c.planned_wake_ns - last.receive_ns) * 1e-6;  // the loop's plan for this cycle
            e.age_ms = age_ns * 1e-6;                                     // the state's age it saw
          }
        }
        if (v.reaction == Reaction::kExit) {  // one event longer than the grace period
          exit_cause = v.exit_cause;
          exit_reasons = v.reasons;
          return StepResult::kStop;
        }
      } else if (fresh || !lockstep) {  // a cycle without a fresh state re-sends the last command
        // LCM states carry joint (encoder) coordinates; the controller works in model coordinates.
        reading.q = model_q;  // q = J^-1 theta, computed for the supervisor above
        rd.to_model(joint_qd, reading.qd);
        reading.t = last.utime * 1e-6;
        if (fresh) {
          controller.step(reading, reading.t, cmd);
          ++steps;
          rec.stepped = true;
        }
        publish_command(last, peic::lcmt_robot_command::MODE_RUN, &cmd.u);
      }
      age_hist.record(age_ns * 1e-3);
      // telemetry to the logger thread (drops and counts when it lags)
      const peic::control::ControllerData& d = controller.data();
      rec.sequence = last.sequence;
      rec.utime = last.utime;
      rec.N = N;
      rec.n = n;
      rec.m = m;
      for (int i = 0; i < N; ++i) {
        rec.q[i] = model_q[i];
        rec.qd[i] = reading.qd.size() == N ? reading.qd[i] : 0.0;
        rec.var[i] = i < d.var.size() ? d.var[i] : 0.0;
      }
      for (int i = 0; i < n; ++i) {
        rec.ref[i] = i < d.qa_ref.size() ? d.qa_ref[i] : 0.0;
        rec.u[i] = safety == peic::rt::kSafetyNone && cmd.u.size() == n ? cmd.u[i] : 0.0;
      }
      for (int i = 0; i < m; ++i) rec.qe[i] = i < d.qe.size() ? d.qe[i] : 0.0;
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) rec.dua[i * n + j] = d.D.rows() == N ? d.D(n + i, j) : 0.0;
      rec.step_us = (mono.now_ns() - c.wake_ns) * 1e-3;
      rec.wake_us = c.wake_late_ns() * 1e-3;
      rec.age_us = age_ns * 1e-3;
      rec.safety = static_cast<int>(safety);
      rec.saturated = cmd.saturated;
      rec.bem_ok = cmd.bem_ok;
      rec.deadline_misses = loop.deadline_misses();
      rec.safe_stops = supervisor.safe_events();
      rec.bem_failures = d.bem_failures;
      ring->push(rec);
      return StepResult::kDone;
    };
    loop.run(poll, step, g_stop);
    if (ended) {
      exit_reason = kEndOfRun;
    } else if (exit_cause == peic::rt::ExitCause::kNoFirstState) {
      exit_reason = "no state from the plant on " + state_ch + " within " + std::to_string(wait_first_s) + " s";
      exit_code = 3;
    } else if (exit_cause == peic::rt::ExitCause::kGraceExceeded) {
      exit_reason = std::string("safety: ") + peic::rt::reason_text(exit_reasons) + " for longer than the grace period";
      exit_code = 3;
    }
    const std::int64_t cycles = loop.cycles(), misses = loop.deadline_misses();
    const std::int64_t no_new_state = loop.cycles_without_fresh_state();
    const std::int64_t safe_events = supervisor.safe_events(), safe_cycles = supervisor.safe_cycles();
    const unsigned safety_seen = supervisor.reasons_seen();
    const peic::rt::LatencyHistogram& step_hist = loop.step_us();
    const peic::rt::LatencyHistogram& wake_hist = loop.wake_latency_us();
    // leave the robot safe: zero input, repeated so a lost datagram does not matter
    // (answering the plant's end-of-run state when that ended the run)
    if (have_state || ended)
      for (int i = 0; i < 3; ++i)
        publish_command(ended ? end_state : last, peic::lcmt_robot_command::MODE_SHUTDOWN, nullptr);

    logger_run = false;
    logger.join();
    node.stop();
    if (csv) {
      const bool ok = std::fclose(csv) == 0 && std::rename(csv_tmp.c_str(), csv_path.c_str()) == 0;
      if (!ok) std::fprintf(stderr, "peic_controller: could not write %s\n", csv_path.c_str());
    }
    const peic::control::ControllerData& d = controller.data();
    if (!results.empty()) {
      using peic::cli::Json;
      Json j;
      j["config"] = cfg.run.name;
      j["trigger"] = trigger;
      j["rate_hz"] = cfg.run.rate_hz;
      j["robot"] = cfg.run.robot;
      {  // what the figures need to label a run of any robot: joints, units, input limits
        const peic::RobotDescription& rd = cfg.run.description;
        std::vector<std::string> units;
        for (int i = 0; i < rd.dof(); ++i) units.push_back(rd.unit(i));
        j["robot_name"] = rd.robot;
        j["joints"] = rd.joints;
        j["coordinate_units"] = units;
        j["input_limits"] = cfg.run.input_limits;
      }
      j["law"] = peic::to_string(cfg.law);
      j["model"] = peic::to_string(cfg.model);
      j["nominal"] = cfg.nominal;
      j["n"] = n;
      j["m"] = m;
      j["balance_loss_limit"] = cfg.run.balance_loss_limit;
      j["reference_ramp_s"] = cfg.trajectory.ramp();
      j["gains"] = peic::cli::gains_json(cfg.gains);
      j["realtime"] = {{"fifo", rts.fifo}, {"memory_locked", rts.memory_locked}};
      j["cycles"] = cycles;
      j["steps"] = steps;
      j["deadline_misses"] = misses;
      j["no_new_state"] = no_new_state;
      j["safe_stops"] = safe_events;
      j["safe_cycles"] = safe_cycles;
      j["safety_seen"] = safety_seen;
      j["grace_s"] = grace_s;
      j["stale_ms"] = stale_ns * 1e-6;
      if (loop_opt.trigger == peic::rt::Trigger::kArrival) j["arrival_slack_ms"] = loop_opt.arrival_slack_ns * 1e-6;
      j["skipped_periods"] = loop.skipped_periods();
      // Each of the first events: plant time of the last state, the primary reason, the
      // time from that state's arrival to the first zero command, and how late this loop
      // woke for it (the host's share of that time).
      Json ev = Json::array();
      for (int i = 0; i < std::min<std::int64_t>(safe_events, kEventsKept); ++i) {
        const SafetyEvent& e = events[i];
        ev.push_back({{"t_s", e.t_s}, {"reason", peic::rt::reason_name(e.reason)}, {"reaction_ms", e.reaction_ms},
                      {"wake_late_ms", e.wake_late_ms}, {"planned_ms", e.planned_ms}, {"age_ms", e.age_ms}, {"cycles", e.cycles}});
      }
      j["safety_events"] = ev;
      j["bem_failures"] = d.bem_failures;
      j["bem_timeouts"] = d.bem_timeouts;
      j["saturations"] = d.saturations;
      const auto& c = states.counters();
      j["states"] = {{"accepted", c.accepted.load()},         {"malformed", c.malformed.load()},
                     {"non_finite", c.non_finite.load()},     {"other_sender", c.other_sender.load()},
                     {"out_of_order", c.out_of_order.load()}, {"resyncs", c.resyncs.load()}};
      j["telemetry_dropped"] = ring->dropped();
      j["step_us"] = peic::cli::percentiles(step_hist);
      j["wake_latency_us"] = peic::cli::percentiles(wake_hist);
      j["state_age_us"] = peic::cli::percentiles(age_hist);
      j["exit_code"] = exit_code;
      j["exit_reason"] = exit_reason;
      peic::cli::write_json_file(results, j);
    }
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr,
                 "peic_controller: %s; %lld cycles, %lld steps, %lld deadline misses, %lld safety reactions; "
                 "step p50 %.1f us p99 %.1f us max %.1f us; wake p99 %.1f us\n",
                 exit_reason.c_str(), static_cast<long long>(cycles), static_cast<long long>(steps),
                 static_cast<long long>(misses), static_cast<long long>(safe_events), step_hist.percentile(0.5),
                 step_hist.percentile(0.99), step_hist.max(), wake_hist.percentile(0.99));
    return exit_code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_controller: error: %s\n", e.what());
    return 1;
  }
}
