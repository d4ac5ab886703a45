// peic_controller: the control loop as its own process, against a plant
// (simulated or real) over LCM.
//
//  * fixed rate on CLOCK_MONOTONIC against absolute deadlines (--trigger
//    clock), or one step per new state (--trigger state, for lockstep runs);
//  * mlockall, stack prefault and SCHED_FIFO when permitted (--realtime);
//  * the loop neither allocates, blocks on I/O nor logs to disk: states come
//    from the receive thread through a lock-free mailbox, telemetry goes to a
//    logger thread through a lock-free ring; only the command is published
//    from the loop, within the period;
//  * safety: a stale state, a non-finite or out-of-range reading, or the
//    plant's fault flag -> safe command (zero input), counted; if it lasts
//    longer than --grace-s, a clean exit with status 3 and the reason.
//  * SIGINT/SIGTERM: safe command, flush, results, exit 0.
#include <signal.h>

#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "common/cli.hpp"
#include "common/summary_json.hpp"
#include "peic/control/config.hpp"
#include "peic/core/error.hpp"
#include "peic/experiment/closed_loop.hpp"
#include "peic/lcm/transport.hpp"
#include "peic/rt/histogram.hpp"
#include "peic/rt/mailbox.hpp"
#include "peic/rt/periodic_clock.hpp"
#include "peic/rt/realtime.hpp"

namespace {

const char* kUsage =
    "usage: peic_controller --config EXPERIMENT.yaml [options]\n"
    "Runs the experiment's controller in a fixed-rate loop against a plant over LCM.\n"
    "  --config FILE          experiment config (robot, law, model, GP file, gains, trajectory, rate)\n"
    "  --gp-model FILE        GP model file for a GP-based controller (default: the config's)\n"
    "  --bem-time-budget-ms MS  wall-clock budget of one BEM solve (0: none; default: the config's, none with --trigger state)\n"
    "  --trigger clock|state  clock: fixed rate on absolute deadlines (default); state: one step per new state (lockstep)\n"
    "  --realtime POLICY      ignore | preferred (default: try, warn once) | required (exit 1 without it)\n"
    "  --priority N           SCHED_FIFO priority (default 80)   --cpu N  pin the loop to CPU N\n"
    "  --phase-lock-us US     clock trigger: wake US after the plant's state arrives (0: free-running; default 300)\n"
    "  --stale-periods K      a state older than K periods -> safe command (default 2)\n"
    "  --stale-ms MS          the same in milliseconds (overrides; default for --trigger state: 200)\n"
    "  --grace-s S            a safety reaction lasting longer than S -> exit 3 (default 0.25)\n"
    "  --wait-first-s S       exit 3 when no state came within S at start (default 10)\n"
    "  --velocity-limit V     |qd| beyond V rad/s is an out-of-range reading (default 100)\n"
    "  --lcm-url URL          (default udpm://239.255.76.67:7667?ttl=0&recv_buf_size=2097152)\n"
    "  --state-channel NAME   (default PEIC_STATE)  --command-channel NAME (default PEIC_COMMAND)\n"
    "  --status-channel NAME  telemetry (default PEIC_STATUS)  --status-every K  publish every K-th step (default 4)\n"
    "  --sender-id N          this controller's id (default 2)  --plant-id N  accept states only from N (default 1)\n"
    "  --log-csv FILE         one row per step (written by the logger thread)\n"
    "  --results FILE         JSON summary: latencies, deadline misses, safety reactions\n"
    "  --progress-s S         every S seconds a progress line on stderr (cycles, misses, safe stops, max |q_u|)\n"
    "  --repo DIR             where the config's relative paths start (default: the source tree)\n"
    "Exit status: 0 stopped by SIGINT/SIGTERM, 1 setup error, 2 usage, 3 safety exit (reason on stderr).\n";

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

enum SafetyReason : int { kNone = 0, kStale = 1, kNonFinite = 2, kOutOfRange = 4, kPlantFault = 8 };

const char* reason_text(int r) {
  if (r & kNonFinite) return "non-finite reading in the state";
  if (r & kOutOfRange) return "reading out of range (balance lost or velocity beyond the limit)";
  if (r & kPlantFault) return "the plant reports a fault";
  if (r & kStale) return "state is stale (plant silent)";
  return "none";
}

// One step as the logger sees it (trivially copyable, fixed size).
struct CycleRecord {
  std::int64_t sequence = 0, utime = 0;
  int N = 0, n = 0, m = 0;
  double q[peic::kMaxDof] = {}, qd[peic::kMaxDof] = {}, ref[peic::kMaxDof] = {}, qe[peic::kMaxDof] = {};
  double u[peic::kMaxDof] = {}, var[peic::kMaxDof] = {};
  double step_us = 0, wake_us = 0, age_us = 0;
  int safety = 0;
  bool saturated = false, bem_ok = true, stepped = false;
  std::int64_t deadline_misses = 0, safe_stops = 0, bem_failures = 0;
};

}  // namespace

int main(int argc, char** argv) {
  peic::cli::Args args(argc, argv, kUsage);
  args.allow({"config", "trigger", "realtime", "priority", "cpu", "stale-periods", "stale-ms", "grace-s", "wait-first-s",
              "velocity-limit", "lcm-url", "state-channel", "command-channel", "status-channel", "status-every",
              "sender-id", "plant-id", "log-csv", "results", "repo", "phase-lock-us", "gp-model", "bem-time-budget-ms",
              "progress-s"});
  const std::string trigger = args.str("trigger", "clock");
  if (trigger != "clock" && trigger != "state") args.fail("--trigger must be clock or state");
  const bool clock_trigger = trigger == "clock";
  const std::string repo = peic::cli::data_root(args);

  peic::rt::RealtimeOptions rt_opt;
  try {
    rt_opt.policy = peic::rt::parse_realtime_policy(args.str("realtime", "preferred"));
  } catch (const std::exception& e) {
    args.fail(e.what());
  }
  rt_opt.fifo_priority = static_cast<int>(args.integer("priority", 80));
  rt_opt.cpu = static_cast<int>(args.integer("cpu", -1));

  try {
    peic::ExperimentConfig cfg = peic::load_experiment_config(args.required("config"));
    // Lockstep runs are deterministic: the plant waits, so the BEM's wall-clock
    // budget is off there unless asked for; its iteration budget still bounds it.
    cfg.bem.time_budget_s = args.num("bem-time-budget-ms", clock_trigger ? cfg.bem.time_budget_s * 1e3 : 0.0) * 1e-3;
    if (args.has("gp-model")) cfg.gp_model = peic::cli::absolute(args.str("gp-model"));
    peic::experiment::ControllerStack stack = peic::experiment::make_controller(cfg, repo);
    peic::control::BalanceController& controller = *stack.controller;
    const int N = stack.model->dof(), n = stack.model->num_actuated(), m = N - n;
    const peic::experiment::RobotDescription rd = peic::experiment::robot_description(cfg.robot);
    const double T = 1.0 / cfg.rate_hz;
    const auto period_ns = static_cast<std::int64_t>(std::llround(T * 1e9));
    const double stale_ms = args.num("stale-ms", clock_trigger ? args.num("stale-periods", 2) * T * 1e3 : 200.0);
    const auto stale_ns = static_cast<std::int64_t>(stale_ms * 1e6);
    const auto grace_ns = static_cast<std::int64_t>(args.num("grace-s", 0.25) * 1e9);
    const auto wait_first_ns = static_cast<std::int64_t>(args.num("wait-first-s", 10.0) * 1e9);
    const auto phase_lock_ns = static_cast<std::int64_t>(args.num("phase-lock-us", 300.0) * 1e3);
    const double vel_limit = args.num("velocity-limit", 100.0);
    const int status_every = std::max(1L, args.integer("status-every", 4));
    const std::string cmd_ch = args.str("command-channel", "PEIC_COMMAND");
    const std::string status_ch = args.str("status-channel", "PEIC_STATUS");
    const std::string state_ch = args.str("state-channel", "PEIC_STATE");

    peic::lcm::Node node(args.str("lcm-url", peic::lcm::kDefaultUrl));
    peic::lcm::StateListener states(node, state_ch, N, static_cast<std::int32_t>(args.integer("plant-id", 1)));
    node.start();

    std::FILE* csv = nullptr;
    std::string csv_path, csv_tmp;
    if (args.has("log-csv")) {
      csv_path = args.str("log-csv");
      csv_tmp = csv_path + ".tmp";
      csv = std::fopen(csv_tmp.c_str(), "w");
      if (!csv) throw peic::FileError(csv_path, "cannot open for writing");
      std::fprintf(csv, "t,sequence");
      for (int i = 0; i < N; ++i) std::fprintf(csv, ",q%d", i + 1);
      for (int i = 0; i < N; ++i) std::fprintf(csv, ",qd%d", i + 1);
      for (int i = 0; i < n; ++i) std::fprintf(csv, ",ref%d", i + 1);
      for (int i = 0; i < m; ++i) std::fprintf(csv, ",bem%d", i + 1);
      for (int i = 0; i < n; ++i) std::fprintf(csv, ",u%d", i + 1);
      for (int i = 0; i < N; ++i) std::fprintf(csv, ",var%d", i + 1);
      std::fprintf(csv, ",saturated,bem_ok,safety,step_us,wake_us,age_us\n");
    }

    const std::int64_t progress_ns = static_cast<std::int64_t>(args.num("progress-s", 0.0) * 1e9);
    if (progress_ns < 0) args.fail("--progress-s must be >= 0");
    // Logger thread: CSV rows and telemetry messages, off the real-time path.
    auto ring = std::make_unique<peic::rt::SpscRing<CycleRecord, 8192>>();
    std::atomic<bool> logger_run{true};
    std::thread logger([&] {
      peic::lcmt_controller_status st{};
      st.sender_id = static_cast<std::int32_t>(args.integer("sender-id", 2));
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
    cmd_msg.sender_id = static_cast<std::int32_t>(args.integer("sender-id", 2));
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
    std::fprintf(stderr, "peic_controller: %s, law %s, model %s, %.0f Hz, trigger %s\n", cfg.name.c_str(),
                 peic::to_string(cfg.law), stack.model->name().c_str(), cfg.rate_hz, trigger.c_str());

    // ---- the real-time loop ----
    peic::rt::LatencyHistogram step_hist, wake_hist, age_hist;
    peic::rt::PeriodicClock clock(period_ns);
    peic::lcm::StateSample s, last;
    std::uint64_t state_version = 0;
    bool have_state = false;
    peic::control::SensorReading reading;
    peic::VecNd joint_q(N), joint_qd(N), model_q(N);
    reading.q.resize(N);
    reading.qd.resize(N);
    peic::control::Command cmd;
    std::int64_t cycles = 0, steps = 0, misses = 0, safe_cycles = 0, safe_events = 0, no_new_state = 0;
    int safety = kNone, safety_seen = kNone, exit_code = 0;
    std::int64_t safety_since = 0;
    const std::int64_t start_ns = peic::rt::monotonic_ns();
    std::string exit_reason = "stopped by signal";
    constexpr int kPhaseSamples = 40;
    int phase_samples = 0;
    std::int64_t phase_ref_ns = 0, phase_min_ns = 0;
    clock.start();
    while (!g_stop) {
      std::int64_t wake_ns, deadline_ns;
      bool fresh = false;
      if (clock_trigger) {
        wake_hist.record(clock.wait_next() * 1e-3);
        wake_ns = peic::rt::monotonic_ns();
        deadline_ns = clock.deadline_ns();
        fresh = states.read_newer(s, &state_version);
      } else {
        const std::int64_t wait_from = peic::rt::monotonic_ns();
        while (!g_stop && !(fresh = states.read_newer(s, &state_version))) {
          const std::int64_t now = peic::rt::monotonic_ns();
          if (now - wait_from > stale_ns) break;
          const timespec ts = peic::rt::to_timespec(now + 20'000);
          clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
        }
        wake_ns = peic::rt::monotonic_ns();
        deadline_ns = (fresh ? s.receive_ns : wake_ns) + period_ns;
        if (fresh) wake_hist.record((wake_ns - s.receive_ns) * 1e-3);
      }
      if (g_stop) break;
      ++cycles;
      if (fresh) {
        // Phase lock: the plant and this loop run at the same rate on the same
        // clock. Anchor our grid just after the plant's publications: on the
        // first state, and again whenever one of the first kPhaseSamples
        // states arrives earlier in the period (start-up delays make the first
        // states late; the earliest arrival is the plant's own phase).
        if (clock_trigger && phase_lock_ns > 0 && phase_samples <= kPhaseSamples) {
          if (!have_state) phase_ref_ns = s.receive_ns;
          std::int64_t d = (s.receive_ns - phase_ref_ns) % period_ns;
          if (d > period_ns / 2) d -= period_ns;
          if (d < -period_ns / 2) d += period_ns;
          const bool earlier = d < phase_min_ns;
          phase_min_ns = std::min(phase_min_ns, d);
          if (!have_state || earlier) {
            const std::int64_t anchor = phase_ref_ns + phase_min_ns + phase_lock_ns;
            clock.start_at(anchor + ((wake_ns - anchor) / period_ns + 1) * period_ns);
          }
          ++phase_samples;
        }
        last = s;
        have_state = true;
      } else {
        ++no_new_state;
      }
      if (!have_state) {
        if (wake_ns - start_ns > wait_first_ns) {
          exit_reason = "no state from the plant on " + state_ch + " within " + std::to_string(wait_first_ns / 1e9) + " s";
          exit_code = 3;
          break;
        }
        continue;
      }
      // safety checks on what the sensors gave
      int reason = kNone;
      const std::int64_t age_ns = wake_ns - last.receive_ns;
      if (age_ns > stale_ns) reason |= kStale;
      if (!last.valid) reason |= kNonFinite;
      if (last.status & (peic::lcmt_robot_state::STATUS_PLANT_FAULT | peic::lcmt_robot_state::STATUS_SENSOR_FAULT))
        reason |= kPlantFault;
      if (last.valid) {
        for (int i = 0; i < N; ++i) joint_q[i] = last.position[i];
        rd.to_model(joint_q, model_q);
        for (int i = n; i < N; ++i)
          if (std::abs(model_q[i]) > cfg.balance_loss_limit) reason |= kOutOfRange;
        for (int i = 0; i < N; ++i)
          if (std::abs(last.velocity[i]) > vel_limit) reason |= kOutOfRange;
      }
      CycleRecord rec;
      if (reason != kNone) {
        if (safety == kNone) {
          safety_since = wake_ns;
          ++safe_events;
        }
        safety = reason;
        safety_seen |= reason;
        ++safe_cycles;
        publish_command(last, peic::lcmt_robot_command::MODE_SAFE_STOP, nullptr);
        if (wake_ns - safety_since > grace_ns) {
          exit_reason = std::string("safety: ") + reason_text(reason) + " for longer than the grace period";
          exit_code = 3;
          break;
        }
      } else {
        safety = kNone;
        if (fresh || clock_trigger) {
          // LCM states carry joint (encoder) coordinates; the controller works in model coordinates.
          for (int i = 0; i < N; ++i) {
            joint_q[i] = last.position[i];
            joint_qd[i] = last.velocity[i];
          }
          rd.to_model(joint_q, reading.q);
          rd.to_model(joint_qd, reading.qd);
          reading.t = last.utime * 1e-6;
          if (fresh) {
            controller.step(reading, reading.t, cmd);
            ++steps;
            rec.stepped = true;
          }
          publish_command(last, peic::lcmt_robot_command::MODE_RUN, &cmd.u);
        }
      }
      const std::int64_t done_ns = peic::rt::monotonic_ns();
      const double step_us = (done_ns - wake_ns) * 1e-3;
      if (done_ns > deadline_ns) ++misses;
      step_hist.record(step_us);
      age_hist.record(age_ns * 1e-3);
      // telemetry to the logger thread (drops and counts when it lags)
      const peic::control::ControllerData& d = controller.data();
      rec.sequence = last.sequence;
      rec.utime = last.utime;
      rec.N = N;
      rec.n = n;
      rec.m = m;
      for (int i = 0; i < N; ++i) joint_q[i] = last.position[i];
      rd.to_model(joint_q, model_q);
      for (int i = 0; i < N; ++i) {
        rec.q[i] = model_q[i];
        rec.qd[i] = reading.qd.size() == N ? reading.qd[i] : 0.0;
        rec.var[i] = i < d.var.size() ? d.var[i] : 0.0;
      }
      for (int i = 0; i < n; ++i) {
        rec.ref[i] = i < d.qa_ref.size() ? d.qa_ref[i] : 0.0;
        rec.u[i] = safety == kNone && cmd.u.size() == n ? cmd.u[i] : 0.0;
      }
      for (int i = 0; i < m; ++i) rec.qe[i] = i < d.qe.size() ? d.qe[i] : 0.0;
      rec.step_us = step_us;
      rec.wake_us = clock_trigger ? (wake_ns - clock.planned_wake_ns()) * 1e-3 : (fresh ? (wake_ns - s.receive_ns) * 1e-3 : 0);
      rec.age_us = age_ns * 1e-3;
      rec.safety = safety;
      rec.saturated = cmd.saturated;
      rec.bem_ok = cmd.bem_ok;
      rec.deadline_misses = misses;
      rec.safe_stops = safe_events;
      rec.bem_failures = d.bem_failures;
      ring->push(rec);
    }
    // leave the robot safe: zero input, repeated so a lost datagram does not matter
    if (have_state)
      for (int i = 0; i < 3; ++i) publish_command(last, peic::lcmt_robot_command::MODE_SHUTDOWN, nullptr);

    logger_run = false;
    logger.join();
    node.stop();
    if (csv) {
      const bool ok = std::fclose(csv) == 0 && std::rename(csv_tmp.c_str(), csv_path.c_str()) == 0;
      if (!ok) std::fprintf(stderr, "peic_controller: could not write %s\n", csv_path.c_str());
    }
    const peic::control::ControllerData& d = controller.data();
    if (args.has("results")) {
      const std::string path = args.str("results"), tmp = path + ".tmp";
      std::FILE* f = std::fopen(tmp.c_str(), "w");
      if (!f) throw peic::FileError(path, "cannot open for writing");
      std::fprintf(f, "{\n  \"config\": \"%s\",\n  \"trigger\": \"%s\",\n  \"rate_hz\": %.6g,\n", cfg.name.c_str(),
                   trigger.c_str(), cfg.rate_hz);
      std::fprintf(f, "  \"robot\": \"%s\",\n  \"law\": \"%s\",\n  \"model\": \"%s\",\n  \"nominal\": \"%s\",\n",
                   cfg.robot.c_str(), peic::to_string(cfg.law), peic::to_string(cfg.model), cfg.nominal.c_str());
      std::fprintf(f, "  \"n\": %d,\n  \"m\": %d,\n  \"balance_loss_limit\": %.6g,\n", n, m, cfg.balance_loss_limit);
      {
        const auto& g = cfg.gains;
        std::fprintf(f, "  \"gains\": {");
        const std::pair<const char*, const std::vector<peic::control::ScheduledGain>*> all[] = {
            {"kp1", &g.kp1}, {"kd1", &g.kd1}, {"kp2", &g.kp2}, {"kd2", &g.kd2}};
        for (int j = 0; j < 4; ++j) {
          std::fprintf(f, "%s\"%s\": [", j ? ", " : "", all[j].first);
          for (std::size_t i = 0; i < all[j].second->size(); ++i) {
            const auto& k = (*all[j].second)[i];
            std::fprintf(f, "%s{\"k0\": %.6g, \"k1\": %.6g, \"min\": %.6g, \"max\": %.6g}", i ? ", " : "", k.k0, k.k1,
                         k.min, k.max);
          }
          std::fprintf(f, "]");
        }
        std::fprintf(f, "},\n");
      }
      std::fprintf(f, "  \"realtime\": {\"fifo\": %s, \"memory_locked\": %s},\n", rts.fifo ? "true" : "false",
                   rts.memory_locked ? "true" : "false");
      std::fprintf(f, "  \"cycles\": %lld,\n  \"steps\": %lld,\n  \"deadline_misses\": %lld,\n  \"no_new_state\": %lld,\n",
                   static_cast<long long>(cycles), static_cast<long long>(steps), static_cast<long long>(misses),
                   static_cast<long long>(no_new_state));
      std::fprintf(f, "  \"safe_stops\": %lld,\n  \"safe_cycles\": %lld,\n  \"safety_seen\": %d,\n",
                   static_cast<long long>(safe_events), static_cast<long long>(safe_cycles), safety_seen);
      std::fprintf(f, "  \"bem_failures\": %ld,\n  \"bem_timeouts\": %ld,\n  \"saturations\": %ld,\n", d.bem_failures,
                   d.bem_timeouts, d.saturations);
      const auto& c = states.counters();
      std::fprintf(f, "  \"states\": {\"accepted\": %llu, \"malformed\": %llu, \"non_finite\": %llu, \"other_sender\": %llu, \"out_of_order\": %llu, \"resyncs\": %llu},\n",
                   static_cast<unsigned long long>(c.accepted.load()), static_cast<unsigned long long>(c.malformed.load()),
                   static_cast<unsigned long long>(c.non_finite.load()), static_cast<unsigned long long>(c.other_sender.load()),
                   static_cast<unsigned long long>(c.out_of_order.load()),
                   static_cast<unsigned long long>(c.resyncs.load()));
      std::fprintf(f, "  \"telemetry_dropped\": %llu,\n", static_cast<unsigned long long>(ring->dropped()));
      peic::cli::json_percentiles(f, "step_us", step_hist, true);
      peic::cli::json_percentiles(f, "wake_latency_us", wake_hist, true);
      peic::cli::json_percentiles(f, "state_age_us", age_hist, true);
      std::fprintf(f, "  \"exit_code\": %d,\n  \"exit_reason\": \"%s\"\n}\n", exit_code, exit_reason.c_str());
      const bool ok = std::fclose(f) == 0 && std::rename(tmp.c_str(), path.c_str()) == 0;
      if (!ok) throw peic::FileError(path, "could not write");
    }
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
