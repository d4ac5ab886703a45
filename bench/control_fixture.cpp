#include "control_fixture.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "peic/experiment/learning.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/sim/sensors.hpp"

namespace peic::bench {

namespace {

constexpr double kRunSeconds = 30.0;

const std::map<std::string, std::string>& configs() {
  static const std::map<std::string, std::string> c = {
      {"furuta_eic_gp", "configs/furuta_eic_gp_n1.yaml"},
      {"leg_peic_gp", "configs/leg_peic_gp.yaml"},
      {"leg_peic_model", "configs/leg_peic_physical.yaml"},
  };
  return c;
}

experiment::RunLog closed_loop(const ExperimentConfig& cfg, control::BalanceController& c) {
  sim::MujocoPlant plant = sim::make_plant(cfg.plant, repo_root());
  sim::SensorModel sensors(cfg.plant.sensors);
  experiment::RunOptions opt = experiment::run_options(cfg);
  opt.duration_s = kRunSeconds;
  return experiment::run_closed_loop(plant, sensors, c, opt);
}

/// A GP case's model as peic_learn makes it, written where the config's controller loads it
/// from (a file of this process), so the controller is built exactly as peic_controller builds it.
std::string learn_model(const ExperimentConfig& cfg, const std::string& name, double& seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  experiment::LearnOptions lo;
  lo.seed = 1;
  const experiment::LearningReport rep = experiment::learn(cfg, repo_root(), lo);
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "[peic_bench] %s: GP trained as peic_learn --seed 1 does, %zu rows, M =", name.c_str(),
               static_cast<std::size_t>(rep.train.X.rows()));
  for (int c = 0; c < rep.model.num_outputs(); ++c) std::fprintf(stderr, " %d", rep.model.num_basis(c));
  std::fprintf(stderr, ", RMS fit error / RMS target:");
  for (int c = 0; c < rep.model.num_outputs(); ++c)
    std::fprintf(stderr, " %.2g/%.2g", rep.fit_rms_error[c], rep.target_rms[c]);
  std::fprintf(stderr, " (%.1f s)\n", seconds);
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("peic_bench_" + std::to_string(::getpid()) + "_" + name + ".gpm");
  gp::save_model(rep.model, file.string());
  return file.string();
}

std::unique_ptr<ControlFixture> build(const std::string& name) {
  const auto it = configs().find(name);
  if (it == configs().end()) throw std::invalid_argument("unknown control case '" + name + "'");
  const auto t0 = std::chrono::steady_clock::now();
  auto f = std::make_unique<ControlFixture>();
  f->name = name;
  f->cfg = load_experiment_config(resolve_data_path(repo_root(), it->second));
  if (f->cfg.controller.model == ControllerModelKind::kGp) {
    const std::string file = learn_model(f->cfg, name, f->train_seconds);
    f->cfg.controller.gp_model = file;
    try {
      f->stack = control::make_controller(f->cfg.controller, repo_root());
    } catch (...) {
      std::filesystem::remove(file);
      throw;
    }
    std::filesystem::remove(file);
  } else {
    f->stack = control::make_controller(f->cfg.controller, repo_root());
  }
  const experiment::RunLog log = closed_loop(f->cfg, *f->stack.controller);
  if (log.failed)
    throw std::runtime_error("control fixture " + name + ": its own closed-loop run fell at t = " +
                             std::to_string(log.fail_time) + " s (" + log.fail_reason +
                             "); the benchmark replays only a balanced run");
  const int N = log.n + log.m;
  f->readings.resize(log.steps);
  for (int k = 0; k < log.steps; ++k) {
    control::SensorReading& r = f->readings[k];
    r.t = log.t[k];
    r.q.resize(N);
    r.qd.resize(N);
    for (int i = 0; i < N; ++i) {
      r.q[i] = log.q_meas(k, i);
      r.qd[i] = log.qd_meas(k, i);
    }
  }
  // BEM inputs as the loop has them: run the controller over the replay once
  control::BalanceController& c = *f->stack.controller;
  c.reset();
  control::Command cmd;
  for (const control::SensorReading& r : f->readings) {
    f->bem_qe0.push_back(c.data().qe);
    c.step(r, r.t, cmd);
    f->bem_q.push_back(r.q);
    f->bem_qd.push_back(r.qd);
    f->bem_v.push_back(c.data().v_ext);
  }
  c.reset();
  f->setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "[peic_bench] %s: %zu replayed states of its own balanced run, GP M = %s, setup %.1f s\n",
               name.c_str(), f->readings.size(),
               f->stack.gp ? std::to_string(f->stack.gp->max_basis()).c_str() : "-", f->setup_seconds);
  return f;
}

}  // namespace

std::string repo_root() {
  if (const char* e = std::getenv("PEIC_REPO"); e && *e) return e;
  return PEIC_BENCH_REPO;
}

const std::vector<std::string>& control_cases() {
  static const std::vector<std::string> c = {"furuta_eic_gp", "leg_peic_gp", "leg_peic_model"};
  return c;
}

ControlFixture& control_fixture(const std::string& name) {
  static std::map<std::string, std::unique_ptr<ControlFixture>> cache;
  auto& slot = cache[name];
  if (!slot) slot = build(name);
  return *slot;
}

}  // namespace peic::bench
