// peic_closed_loop CONFIG.yaml [--csv out.csv] [--repo DIR] [--duration S]
// Runs one experiment in-process and prints mean +- std of |e| per coordinate.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "peic/experiment/closed_loop.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CONFIG.yaml [--csv out.csv] [--repo DIR] [--duration S]\n", argv[0]);
    return 2;
  }
  std::string csv, repo = PEIC_DEFAULT_DATA_DIR;
  double duration = -1, bem_budget_ms = -1;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--csv")) csv = argv[i + 1];
    else if (!std::strcmp(argv[i], "--repo")) repo = argv[i + 1];
    else if (!std::strcmp(argv[i], "--duration")) duration = std::stod(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--bem-time-budget-ms")) bem_budget_ms = std::stod(argv[i + 1]);
    else { std::fprintf(stderr, "unknown option %s\n", argv[i]); return 2; }
  }
  try {
    using namespace peic;
    ExperimentConfig cfg = load_experiment_config(argv[1]);
    if (bem_budget_ms >= 0) cfg.bem.time_budget_s = bem_budget_ms * 1e-3;  // 0: deterministic, no wall-clock budget
    auto stack = experiment::make_controller(cfg, repo);
    sim::MujocoPlant plant = experiment::make_plant(cfg, repo);
    sim::SensorModel sensors(experiment::sensor_options(cfg));
    experiment::RunOptions opt = experiment::run_options(cfg);  // incl. the robot's joint_from_model
    if (duration > 0) opt.duration_s = duration;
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
