// peic_closed_loop: runs one experiment in-process (controller + MuJoCo plant +
// sensor model) and prints mean +- std of |e| per coordinate.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "common/cli.hpp"
#include "peic/experiment/closed_loop.hpp"

namespace {
const char* kUsage =
    "usage: peic_closed_loop CONFIG.yaml [options]\n"
    "Runs one experiment in-process (controller + MuJoCo plant + sensor model) and prints mean +- std of |e|.\n"
    "  --csv FILE               write the run log (one row per control step)\n"
    "  --duration S             seconds (default: the config's)\n"
    "  --gp-model FILE          GP model for a GP-based controller (default: the config's)\n"
    "  --plant-model FILE       another MJCF of the same robot\n"
    "  --bem-time-budget-ms MS  BEM time budget (0: none, deterministic; default: the config's)\n"
    "  --repo DIR               where the config's relative paths start (default: the source tree)\n"
    "  --stall T,HOLD,ZERO      a host stall at T s: the controller silent for HOLD + ZERO periods, the plant\n"
    "                           holding its last input for HOLD periods, then zero (its watchdog)\n"
    "  --input-delay-substeps N physics substeps per period still on the previous input (real-time latency)\n"
    "  --gp-qdd-beyond-data M   linear | decay (default: the config's controller.gp_qdd_beyond_data)\n"
    "Exit status: 0 bounded, 1 the run failed (fell, left the joint range), 2 usage or setup error.\n";
}  // namespace

int main(int argc, char** argv) {
  peic::cli::Args args(argc, argv, kUsage);
  args.allow({"csv", "duration", "gp-model", "plant-model", "bem-time-budget-ms", "repo", "stall",
              "input-delay-substeps", "gp-qdd-beyond-data"});
  if (args.positional().size() != 1) args.fail("one CONFIG.yaml is needed");
  const std::string csv = args.str("csv"), repo = peic::cli::data_root(args);
  const double duration = args.num("duration", -1), bem_budget_ms = args.num("bem-time-budget-ms", -1);
  const long delay = args.integer("input-delay-substeps", 0);  // checked by the run (RunSetup)
  peic::experiment::ControllerOutage stall;
  if (args.has("stall")) {
    char tail = 0;
    if (std::sscanf(args.str("stall").c_str(), "%lf,%d,%d%c", &stall.t_start, &stall.hold_periods, &stall.zero_periods,
                    &tail) != 3 ||
        !(stall.t_start >= 0) || stall.hold_periods < 0 || stall.zero_periods < 0)
      args.fail("--stall expects T,HOLD,ZERO (T >= 0 s, periods >= 0), got '" + args.str("stall") + "'");
  }
  const std::string qdd_mode = args.str("gp-qdd-beyond-data");
  if (!qdd_mode.empty() && qdd_mode != "linear" && qdd_mode != "decay")
    args.fail("--gp-qdd-beyond-data expects linear or decay, got '" + qdd_mode + "'");
  try {
    using namespace peic;
    ExperimentConfig cfg = load_experiment_config(args.positional()[0]);
    if (args.has("gp-model")) cfg.gp_model = cli::absolute(args.str("gp-model"));
    if (args.has("plant-model")) cfg.mjcf = cli::absolute(args.str("plant-model"));
    if (bem_budget_ms >= 0) cfg.bem.time_budget_s = bem_budget_ms * 1e-3;  // 0: deterministic, no wall-clock budget
    if (!qdd_mode.empty()) cfg.gp_linear_qdd = qdd_mode == "linear";
    auto stack = experiment::make_controller(cfg, repo);
    sim::MujocoPlant plant = experiment::make_plant(cfg, repo);
    sim::SensorModel sensors(experiment::sensor_options(cfg));
    experiment::RunOptions opt = experiment::run_options(cfg);  // incl. the robot's joint_from_model
    if (duration > 0) opt.duration_s = duration;
    opt.input_delay_substeps = static_cast<int>(delay);
    if (args.has("stall")) opt.outages.push_back(stall);
    const experiment::RunLog log = experiment::run_closed_loop(plant, sensors, *stack.controller, opt);
    const experiment::ErrorStats s = experiment::error_stats(log);
    std::printf("%s: %s, %d steps (%.2f s), bem failures %ld (timeouts %ld), saturated steps %ld\n", cfg.name.c_str(),
                log.failed ? ("FAILED at t = " + std::to_string(log.fail_time) + " s: " + log.fail_reason).c_str()
                           : "bounded",
                log.steps, log.steps / cfg.rate_hz, log.bem_failures, log.bem_timeouts, log.saturations);
    for (int i = 0; i < log.n; ++i)
      std::printf("  |e_a%d| = %.4f +- %.4f rad (max %.4f)\n", i + 1, s.mean_abs_ea[i], s.std_abs_ea[i], s.max_abs_ea[i]);
    for (int i = 0; i < log.m; ++i)
      std::printf("  |e_u%d| = %.4f +- %.4f rad (max %.4f), max |q_u| %.4f\n", i + 1, s.mean_abs_eu[i], s.std_abs_eu[i],
                  s.max_abs_eu[i], s.max_abs_qu);
    if (!csv.empty()) experiment::write_csv(log, csv);
    return log.failed ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
