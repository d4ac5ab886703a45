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
    "Runs one experiment in-process (controller + MuJoCo plant + sensor model) and prints mean +- std of |e|.";
const char* kFooter = "Exit status: 0 bounded, 1 the run failed (fell, left the joint range), 2 usage or setup error.";
}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_closed_loop", kUsage, kFooter);
  std::string config, csv, gp_model, plant_model, repo_arg, stall_text, qdd_mode;
  double duration = -1, bem_budget_ms = -1, stats_from = 0;
  long delay = 0;  // checked by the run (RunSetup)
  app.add_option("CONFIG.yaml", config, "the experiment config")->required();
  app.add_option("--csv", csv, "write the run log (one row per control step)")->option_text("FILE");
  app.add_option("--duration", duration, "seconds (default: the config's)")->option_text("S");
  app.add_option("--gp-model", gp_model, "GP model for a GP-based controller (default: the config's)")
      ->option_text("FILE");
  app.add_option("--plant-model", plant_model, "another MJCF of the same robot")->option_text("FILE");
  app.add_option("--stats-from", stats_from, "the |e| statistics from this time on (default 0: the whole run)")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  app.add_option("--bem-time-budget-ms", bem_budget_ms, "BEM time budget (0: none, deterministic; default: the config's)")
      ->option_text("MS");
  app.add_option("--repo", repo_arg, "where the config's relative paths start (default: the source tree)")
      ->option_text("DIR");
  CLI::Option* stall_opt = app.add_option("--stall", stall_text,
                                          "a host stall at T s: the controller silent for HOLD + ZERO periods, the plant\n"
                                          "holding its last input for HOLD periods, then zero (its watchdog)")
                               ->option_text("T,HOLD,ZERO");
  app.add_option("--input-delay-substeps", delay,
                 "physics substeps per period still on the previous input (real-time latency)")
      ->option_text("N");
  app.add_option("--gp-qdd-beyond-data", qdd_mode, "linear | decay (default: the config's controller.gp_qdd_beyond_data)")
      ->option_text("M")
      ->check(peic::cli::one_of({"linear", "decay"}));
  app.parse_or_exit(argc, argv);
  const std::string repo = peic::cli::data_root(repo_arg);
  peic::experiment::ControllerOutage stall;
  if (stall_opt->count() > 0) {
    char tail = 0;
    if (std::sscanf(stall_text.c_str(), "%lf,%d,%d%c", &stall.t_start, &stall.hold_periods, &stall.zero_periods,
                    &tail) != 3 ||
        !(stall.t_start >= 0) || stall.hold_periods < 0 || stall.zero_periods < 0)
      app.fail("--stall expects T,HOLD,ZERO (T >= 0 s, periods >= 0), got '" + stall_text + "'");
  }
  try {
    using namespace peic;
    ExperimentConfig cfg = load_experiment_config(config);
    if (!gp_model.empty()) cfg.controller.gp_model = cli::absolute(gp_model);
    if (!plant_model.empty()) cfg.plant.mjcf = cli::absolute(plant_model);
    if (bem_budget_ms >= 0) cfg.controller.bem.time_budget_s = bem_budget_ms * 1e-3;  // 0: deterministic, no wall-clock budget
    if (!qdd_mode.empty()) cfg.controller.gp_linear_qdd = qdd_mode == "linear";
    auto stack = control::make_controller(cfg.controller, repo);
    sim::MujocoPlant plant = sim::make_plant(cfg.plant, repo);
    sim::SensorModel sensors(cfg.plant.sensors);
    experiment::RunOptions opt = experiment::run_options(cfg);  // incl. the robot's joint_from_model
    if (duration > 0) opt.duration_s = duration;
    opt.input_delay_substeps = static_cast<int>(delay);
    if (stall_opt->count() > 0) opt.outages.push_back(stall);
    const experiment::RunLog log = experiment::run_closed_loop(plant, sensors, *stack.controller, opt);
    const experiment::ErrorStats s = experiment::error_stats(log, stats_from);
    std::printf("%s: %s, %d steps (%.2f s), bem failures %ld (timeouts %ld), saturated steps %ld\n", cfg.run().name.c_str(),
                log.failed ? ("FAILED at t = " + std::to_string(log.fail_time) + " s: " + log.fail_reason).c_str()
                           : "bounded",
                log.steps, log.steps / cfg.run().rate_hz, log.bem_failures, log.bem_timeouts, log.saturations);
    auto unit = [&](int i) { return cfg.run().description.unit(i); };
    if (s.empty()) {  // the run ended before the window: nothing to average (never 0 +- 0)
      const std::string why = log.failed ? "failed at t = " + std::to_string(log.fail_time) + " s" : "the run is shorter";
      for (int i = 0; i < log.n; ++i)
        std::printf("  |e_a%d| = no samples in t >= %g s (%s)\n", i + 1, stats_from, why.c_str());
      for (int i = 0; i < log.m; ++i)
        std::printf("  |e_u%d| = no samples in t >= %g s (%s)\n", i + 1, stats_from, why.c_str());
    } else {
      for (int i = 0; i < log.n; ++i)
        std::printf("  |e_a%d| = %.4f +- %.4f %s (max %.4f)\n", i + 1, s.mean_abs_ea[i], s.std_abs_ea[i], unit(i),
                    s.max_abs_ea[i]);
      for (int i = 0; i < log.m; ++i)
        std::printf("  |e_u%d| = %.4f +- %.4f %s (max %.4f), max |q_u| %.4f\n", i + 1, s.mean_abs_eu[i],
                    s.std_abs_eu[i], unit(log.n + i), s.max_abs_eu[i], s.max_abs_qu);
    }
    if (!csv.empty()) experiment::write_csv(log, csv);
    return log.failed ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
