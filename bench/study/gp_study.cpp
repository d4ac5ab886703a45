// peic_gp_study: accuracy per microsecond of the learned model (bench/README.md, "Accuracy
// per microsecond"). For one GP experiment config:
//  1. learns as `peic_learn --seed S` does (the config's excitation; --duration and
//     --max-points for more data): the validated base GP and its held-out rows;
//  2. builds the models of the study on the same training rows with the base GP's
//     hyperparameters held fixed (experiment::refit, refit_local): one VFE GP per M of
//     --basis, and local experts (gp/local.hpp) per K of --experts and M of --expert-basis,
//     L = --active blended per query; the base GP itself is the row "base";
//  3. per model: its relative RMS error on the held-out rows; the lockstep closed-loop run in
//     process (MuJoCo plant and sensor model, BEM without a wall-clock budget, as
//     peic_closed_loop --bem-time-budget-ms 0), |e| from the end of the reference ramp; the
//     controller step timed call by call on that run's own sensor readings (as
//     BM_ControlStep: --passes passes over the run, p50 and p99), and the GP query (mean and
//     variance of every channel, what a step asks twice) on the held-out rows, per call (p50)
//     and as a batch (every row in a loop, timed as a whole, divided by the rows).
// Writes DIR/<robot>_<model>.gpm (bench/loop and peic_experiment run --gp-model take them),
// DIR/study.json and a markdown table on stdout.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/summary_json.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/control/residual_model.hpp"
#include "peic/experiment/closed_loop.hpp"
#include "peic/experiment/config.hpp"
#include "peic/experiment/learning.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/sim/plant_setup.hpp"
#include "peic/sim/sensors.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using peic::cli::Json;

const char* kUsage =
    "usage: peic_gp_study --config FILE.yaml --out DIR [options]\n"
    "Tracking error against query time: VFE GPs of several sizes and local GP experts, trained on\n"
    "the same rows with the same hyperparameters, each run in closed loop (lockstep) and timed.";
const char* kFooter = "Exit status: 0 done, 1 an error (learning refused, a file), 2 usage.";

double us_since(Clock::time_point t0) { return std::chrono::duration<double, std::micro>(Clock::now() - t0).count(); }

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

struct Variant {
  std::string name, kind;  // kind: base | vfe | local
  int M = 0, K = 1, L = 1;
  std::string file;
};

/// The closed-loop run, the step timing and the query timing of one model file.
Json evaluate(const peic::ExperimentConfig& base_cfg, const Variant& v, const peic::experiment::LearningReport& rep,
              const std::string& repo, double stats_from, int passes) {
  using namespace peic;
  ExperimentConfig cfg = base_cfg;
  cfg.controller.gp_model = v.file;
  cfg.controller.bem.time_budget_s = 0.0;  // deterministic: no wall-clock budget
  control::ControllerStack stack = control::make_controller(cfg.controller, repo);
  sim::MujocoPlant plant = sim::make_plant(cfg.plant, repo);
  sim::SensorModel sensors(cfg.plant.sensors);
  const experiment::RunOptions opt = experiment::run_options(cfg);
  const experiment::RunLog log = experiment::run_closed_loop(plant, sensors, *stack.controller, opt);
  const experiment::ErrorStats es = experiment::error_stats(log, stats_from);
  Json j;
  j["name"] = v.name;
  j["kind"] = v.kind;
  j["M"] = v.M;
  j["experts"] = v.K;
  j["active"] = v.L;
  j["file"] = v.file;
  j["train_rows"] = rep.train.X.rows();
  j["failed"] = log.failed;
  j["fail_time_s"] = log.failed ? log.fail_time : -1.0;
  j["steps"] = log.steps;
  j["bem_failures"] = log.bem_failures;
  j["mean_abs_ea"] = cli::json_vector(es.mean_abs_ea);
  j["std_abs_ea"] = cli::json_vector(es.std_abs_ea);
  j["max_abs_ea"] = cli::json_vector(es.max_abs_ea);
  j["mean_abs_eu"] = cli::json_vector(es.mean_abs_eu);
  j["std_abs_eu"] = cli::json_vector(es.std_abs_eu);
  j["max_abs_eu"] = cli::json_vector(es.max_abs_eu);
  // held-out error of the model as loaded (what the controller queries)
  const Eigen::VectorXd err = stack.local_gp ? experiment::rms_error(*stack.local_gp, rep.validation)
                                             : experiment::rms_error(*stack.gp, rep.validation);
  Eigen::VectorXd rel(err.size());
  for (Eigen::Index c = 0; c < err.size(); ++c) rel[c] = err[c] / rep.validation_report.target_rms[c];
  j["validation_error"] = cli::json_vector(rel);
  int query_basis = 0, total_basis = 0;
  for (int c = 0; c < stack.model->dof(); ++c) {
    query_basis += stack.local_gp ? stack.local_gp->query_basis(c) : stack.gp->num_basis(c);
    total_basis += stack.local_gp ? stack.local_gp->total_basis(c) : stack.gp->num_basis(c);
  }
  j["query_basis"] = query_basis;  // over the channels
  j["total_basis"] = total_basis;

  // the step on the run's own readings, call by call (BM_ControlStep's way)
  const int N = log.n + log.m;
  std::vector<control::SensorReading> readings(log.steps);
  for (int k = 0; k < log.steps; ++k) {
    readings[k].t = log.t[k];
    readings[k].q.resize(N);
    readings[k].qd.resize(N);
    for (int i = 0; i < N; ++i) {
      readings[k].q[i] = log.q_meas(k, i);
      readings[k].qd[i] = log.qd_meas(k, i);
    }
  }
  control::BalanceController& c = *stack.controller;
  control::Command cmd;
  std::vector<double> t;
  t.reserve(static_cast<std::size_t>(passes) * readings.size());
  for (int p = 0; p < passes; ++p) {
    c.reset();
    for (const control::SensorReading& r : readings) {
      const auto t0 = Clock::now();
      c.step(r, r.t, cmd);
      t.push_back(us_since(t0));
    }
  }
  j["step_us"] = {{"p50", quantile(t, 0.5)}, {"p99", quantile(t, 0.99)}, {"calls", t.size()}};

  // the GP query (means and variances of every channel) on the held-out rows
  const control::ResidualModel& res = *stack.residual;
  auto ws = res.make_workspace();
  const Eigen::MatrixXd& X = rep.validation.X;
  VecNd mean, var;
  std::vector<double> q;
  double sink = 0.0;
  for (int rep_i = 0; rep_i < 3; ++rep_i)
    for (Eigen::Index r = 0; r < X.rows(); ++r) {
      const Eigen::VectorXd x = X.row(r).transpose();
      const auto t0 = Clock::now();
      res.predict(*ws, x.data(), mean, var);
      q.push_back(us_since(t0));
      sink += mean[0] + var[0];
    }
  const Eigen::MatrixXd Xt = X.transpose();  // columns: contiguous queries
  std::vector<double> batch;
  for (int b = 0; b < 5; ++b) {
    const auto t0 = Clock::now();
    for (Eigen::Index r = 0; r < Xt.cols(); ++r) {
      res.predict(*ws, Xt.col(r).data(), mean, var);
      sink += mean[0];
    }
    batch.push_back(us_since(t0) / static_cast<double>(Xt.cols()));
  }
  j["query_us"] = {{"p50", quantile(q, 0.5)}, {"p99", quantile(q, 0.99)}, {"batch", quantile(batch, 0.5)},
                   {"rows", X.rows()}, {"sink", std::isfinite(sink)}};
  return j;
}

std::string cell(const Json& a, int i, const Json& s) {
  char b[64];
  std::snprintf(b, sizeof b, "%.4f ± %.4f", a[i].get<double>(), s[i].get<double>());
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_gp_study", kUsage, kFooter);
  std::string config, out, basis = "64,128,256,512,1024,2048", experts, expert_basis = "128,256", repo_arg;
  double duration = -1.0, stats_from = -1.0;
  int max_points = 0, active = 2, passes = 3;
  long seed = 1;
  app.add_option("--config", config, "a GP experiment config with an excitation section")->required()->option_text("FILE");
  app.add_option("--out", out, "folder for the model files and study.json")->required()->option_text("DIR");
  app.add_option("--basis", basis, "M of the VFE GPs (comma-separated; default 64,...,2048; M > rows: skipped)")
      ->option_text("LIST")
      ->check(peic::cli::number_list());
  app.add_option("--experts", experts, "K of the local-experts models (comma-separated; default none)")
      ->option_text("LIST")
      ->check(peic::cli::number_list());
  app.add_option("--expert-basis", expert_basis, "M per expert (comma-separated; default 128,256)")
      ->option_text("LIST")
      ->check(peic::cli::number_list());
  app.add_option("--active", active, "experts blended per query (default 2)")->option_text("L")->check(peic::cli::in_range(1, 8));
  app.add_option("--duration", duration, "collection seconds (default: excitation.duration_s)")
      ->option_text("S")
      ->check(peic::cli::positive());
  app.add_option("--max-points", max_points, "training rows (default: excitation.max_points)")
      ->option_text("N")
      ->check(peic::cli::in_range(10, 1e7));
  app.add_option("--seed", seed, "peic_learn --seed (default 1)")->option_text("S")->check(peic::cli::in_range(0, 1e9));
  app.add_option("--stats-from", stats_from, "|e| from this time (default: the reference ramp's end)")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  app.add_option("--passes", passes, "timed passes over the run (default 3)")->option_text("N")->check(peic::cli::in_range(1, 100));
  app.add_option("--repo", repo_arg, "where the config's relative paths start (default: the source tree)")->option_text("DIR");
  app.parse_or_exit(argc, argv);
  const std::string repo = peic::cli::data_root(repo_arg);
  try {
    using namespace peic;
    ExperimentConfig cfg = load_experiment_config(cli::absolute(config));
    if (cfg.controller.model != ControllerModelKind::kGp) throw Error(config + ": not a GP controller config");
    if (max_points > 0) cfg.excitation.max_points = max_points;
    cfg.excitation.experts = 1;
    if (stats_from < 0) stats_from = cfg.controller.trajectory.ramp();
    std::filesystem::create_directories(out);
    experiment::LearnOptions lo;
    lo.duration_s = duration;
    lo.seed = static_cast<std::uint64_t>(seed);
    lo.log = [](const std::string& s) { std::fprintf(stderr, "peic_gp_study: %s\n", s.c_str()); };
    const auto t0 = Clock::now();
    const experiment::LearningReport rep = experiment::learn(cfg, repo, lo);
    std::fprintf(stderr, "peic_gp_study: learned in %.1f s, %ld training rows\n", us_since(t0) * 1e-6,
                 static_cast<long>(rep.train.X.rows()));
    const std::string robot = cfg.run().robot;
    std::vector<Variant> variants;
    Variant b{"base", "base", rep.model.max_basis(), 1, 1, out + "/" + robot + "_base.gpm"};
    gp::save_model(rep.model, b.file);
    variants.push_back(b);
    for (double m : cli::split_numbers(basis)) {
      const int M = static_cast<int>(m);
      if (M > rep.train.X.rows()) {
        std::fprintf(stderr, "peic_gp_study: M = %d > %ld training rows: skipped\n", M, long(rep.train.X.rows()));
        continue;
      }
      Variant v{"vfe_M" + std::to_string(M), "vfe", M, 1, 1, out + "/" + robot + "_vfe_M" + std::to_string(M) + ".gpm"};
      const auto tf = Clock::now();
      gp::save_model(experiment::refit(rep, cfg, M, lo.seed), v.file);
      std::fprintf(stderr, "peic_gp_study: %s fitted in %.1f s\n", v.name.c_str(), us_since(tf) * 1e-6);
      variants.push_back(v);
    }
    if (!experts.empty())
      for (double k : cli::split_numbers(experts))
        for (double m : cli::split_numbers(expert_basis)) {
          const int K = static_cast<int>(k), M = static_cast<int>(m), L = std::min(active, K);
          const std::string name = "local_K" + std::to_string(K) + "_M" + std::to_string(M);
          Variant v{name, "local", M, K, L, out + "/" + robot + "_" + name + ".gpm"};
          const auto tf = Clock::now();
          gp::save_model(experiment::refit_local(rep, cfg, M, K, L, lo.seed), v.file);
          std::fprintf(stderr, "peic_gp_study: %s fitted in %.1f s\n", v.name.c_str(), us_since(tf) * 1e-6);
          variants.push_back(v);
        }
    Json all = Json::array();
    std::printf("| model | M (query) | basis stored | val. error | |e_a| | |e_u| | step p50 / p99 us | query p50 / batch us |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    for (const Variant& v : variants) {
      Json j = evaluate(cfg, v, rep, repo, stats_from, passes);
      std::string val;
      for (const auto& e : j["validation_error"]) {
        char bb[32];
        std::snprintf(bb, sizeof bb, "%s%.3f", val.empty() ? "" : "/", e.get<double>());
        val += bb;
      }
      std::string ea, eu;
      for (std::size_t i = 0; i < j["mean_abs_ea"].size(); ++i)
        ea += (i ? "; " : "") + cell(j["mean_abs_ea"], int(i), j["std_abs_ea"]);
      for (std::size_t i = 0; i < j["mean_abs_eu"].size(); ++i)
        eu += (i ? "; " : "") + cell(j["mean_abs_eu"], int(i), j["std_abs_eu"]);
      if (j["failed"].get<bool>()) ea = "fell at " + std::to_string(j["fail_time_s"].get<double>()) + " s";
      std::printf("| %s | %d | %d | %s | %s | %s | %.1f / %.1f | %.2f / %.2f |\n", v.name.c_str(),
                  j["query_basis"].get<int>(), j["total_basis"].get<int>(), val.c_str(), ea.c_str(), eu.c_str(),
                  j["step_us"]["p50"].get<double>(), j["step_us"]["p99"].get<double>(),
                  j["query_us"]["p50"].get<double>(), j["query_us"]["batch"].get<double>());
      std::fflush(stdout);
      all.push_back(j);
    }
    Json doc;
    doc["config"] = cli::absolute(config);
    doc["seed"] = seed;
    doc["train_rows"] = rep.train.X.rows();
    doc["validation_rows"] = rep.validation.X.rows();
    doc["stats_from_s"] = stats_from;
    doc["models"] = all;
    cli::write_json_file(out + "/study.json", doc);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_gp_study: error: %s\n", e.what());
    return 1;
  }
}
