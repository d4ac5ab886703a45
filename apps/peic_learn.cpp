// peic_learn: the learning pipeline of one experiment config (collection with
// sum-of-sines excitation, Savitzky-Golay qdd, H^e targets for the config's
// nominal model, GP training), writing the .gpm the controller loads.
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/cli.hpp"
#include "common/summary_json.hpp"
#include "peic/experiment/learning.hpp"
#include "peic/experiment/recorded_run.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/lcm/recorded_log.hpp"

namespace {

const char* kUsage =
    "usage: peic_learn --config CONFIG.yaml --out FILE.gpm [options]\n"
    "\n"
    "Runs the learning pipeline of an experiment config (its robot, nominal model\n"
    "and `excitation:` section; see configs/README.md): collects data on the MuJoCo\n"
    "plant (sum-of-sines input; closed_loop: on top of the stabilizing controller\n"
    "named by excitation.stabilizer), estimates qdd with a Savitzky-Golay filter of\n"
    "the measured angles, forms H^e = u - Dbar qdd - Hbar, trains the GP on the rows\n"
    "it does not hold out and validates each channel on the held-out rows\n"
    "(excitation.validation: 1 block of block_s seconds in every `every`, default 1 s\n"
    "of every 5 s, never trained on): its RMS error relative to the channel's RMS\n"
    "target there. A channel beyond its bound (validation.max_error; 0.5 when the\n"
    "config gives none, the shipped GP configs give measured ones) is refit with\n"
    "another seed and one more restart, up to validation.attempts fits (default 3);\n"
    "still beyond it, the model is refused: exit status 1, one message naming the\n"
    "channel, its error and the bound, nothing written to --out. So is a model with\n"
    "fewer than 4 held-out blocks (less than 20 s of usable rows with the defaults),\n"
    "before any fit. The model written is the one validated (trained without the\n"
    "held-out rows).\n"
    "\n"
    "--from-log FILE trains on a recorded run instead of collecting one: your robot's\n"
    "CSV (t, q1..qN in joint coordinates, u1..un the input applied from that sample on,\n"
    "optionally qd1..qdN the velocity estimates; else the Savitzky-Golay derivative), or\n"
    "peic's own LCM log (the plant's states on --state-channel, with the input each\n"
    "applied: peic_plant --state-log writes every state it sent; an lcm-logger file works\n"
    "when it caught every one). Every period must be there, at the\n"
    "config's rate_hz. The config gives the robot, the nominal model and the learning\n"
    "settings (its excitation section), as for a collection.";
const char* kFooter = "Exit status: 0 model written, 1 error or model refused (no model file written), 2 usage.";

void write_data_csv(const peic::experiment::LearningData& d, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw peic::FileError(path, "cannot write the training data");
  f << "t";
  for (const auto& n : d.input_names) f << "," << n;
  for (const auto& n : d.output_names) f << "," << n;
  f << "\n";
  f.precision(9);
  for (Eigen::Index r = 0; r < d.X.rows(); ++r) {
    f << d.t[r];
    for (Eigen::Index j = 0; j < d.X.cols(); ++j) f << "," << d.X(r, j);
    for (Eigen::Index j = 0; j < d.Y.cols(); ++j) f << "," << d.Y(r, j);
    f << "\n";
  }
}

using peic::cli::Json;

Json vec_json(const Eigen::VectorXd& v) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(std::isfinite(v[i]) ? Json(v[i]) : Json(nullptr));
  return a;
}

/// The --report file: the validation's measurements and decision (also for a refused model).
Json report_json(const std::string& config, const std::string& out, std::uint64_t seed,
                 const std::vector<std::string>& channels, const peic::experiment::ValidationReport& v,
                 const peic::experiment::LearningReport* rep) {
  Json j;
  j["config"] = config;
  j["seed"] = seed;
  j["accepted"] = v.accepted;
  j["model"] = v.accepted ? Json(out) : Json(nullptr);
  j["channels"] = channels;
  Json val;
  val["block_s"] = v.block_s;
  val["every"] = v.every;
  val["train_rows"] = v.train_rows;
  val["validation_rows"] = v.validation_rows;
  val["guard_rows"] = v.guard_rows;
  val["blocks"] = v.blocks;
  val["min_blocks"] = v.min_blocks;
  val["bound"] = vec_json(v.bound);
  val["target_rms"] = vec_json(v.target_rms);
  val["error"] = vec_json(v.error);
  Json att = Json::array();
  for (const Eigen::VectorXd& e : v.attempt_errors) att.push_back(vec_json(e));
  val["attempt_errors"] = att;
  Json fits = Json::array();
  for (Eigen::Index i = 0; i < v.attempts.size(); ++i) fits.push_back(v.attempts[i]);
  val["fits"] = fits;
  val["seeds"] = v.seed;
  j["validation"] = val;
  if (rep != nullptr) {
    j["train_rms_error"] = vec_json(rep->fit_rms_error);
    j["target_rms"] = vec_json(rep->target_rms);
    j["collection_samples"] = rep->collection.steps;
    j["training_rows"] = rep->train.X.rows();
    j["collect_seconds"] = rep->collect_seconds;
    j["train_seconds"] = rep->train_seconds;
    Json rounds = Json::array();
    for (const auto& r : rep->rounds)
      rounds.push_back({{"round", r.round}, {"controller", r.controller}, {"episodes", r.episodes},
                        {"failed_episodes", r.failed_episodes}, {"seconds", r.seconds}, {"completed", r.completed},
                        {"mean_excitation_scale", r.mean_excitation_scale}, {"validation_error", vec_json(r.validation_error)},
                        {"accepted", r.accepted}});
    j["rounds"] = rounds;
  }
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_learn", kUsage, kFooter);
  std::string config, out, repo_arg, plant_model, csv, data, report, max_error;
  double duration = -1.0;
  long seed = 1, attempts = 0, rounds = 1, episodes = 40;
  std::string from_log, state_channel = "PEIC_STATE";
  app.add_option("--config", config,
                 "experiment config with controller.model gp (or nominal) and an excitation section")
      ->required()
      ->option_text("FILE");
  app.add_option("--out", out, "model file to write (default: the config's controller.gp_model, relative to --repo)")
      ->option_text("FILE.gpm");
  app.add_option("--duration", duration, "collection length in seconds (default: excitation.duration_s)")
      ->option_text("S")
      ->check(peic::cli::positive());
  app.add_option("--seed", seed, "GP optimizer restarts / subset seed (default 1)")
      ->option_text("N")
      ->check(peic::cli::non_negative());
  app.add_option("--max-validation-error", max_error,
                 "bound on each channel's relative validation error: one value or one per\n"
                 "channel, comma-separated (default: the config's excitation.validation.max_error)")
      ->option_text("E[,E...]")
      ->check(peic::cli::number_list());
  app.add_option("--fit-attempts", attempts,
                 "fits per channel before the model is refused (default: excitation.validation.attempts)")
      ->option_text("N")
      ->check(peic::cli::positive());
  app.add_option("--report", report,
                 "also write the validation (errors per channel and fit, bound, decision) as JSON,\n"
                 "for a refused model too")
      ->option_text("FILE.json");
  app.add_option("--repo", repo_arg, "repository / data root for the relative paths of the config")->option_text("DIR");
  app.add_option("--plant-model", plant_model,
                 "collect on this MJCF (another model of the same robot; absolute or\n"
                 "relative to the working directory) instead of the config's plant.mjcf")
      ->option_text("F");
  app.add_option("--csv", csv, "also write the collection run log (CSV)")->option_text("FILE");
  app.add_option("--data", data, "also write the usable training rows: t, x (3 dof), H^e (dof) (CSV)")
      ->option_text("FILE");
  app.add_option("--from-log", from_log, "train on a recorded run (CSV or peic's LCM log) instead of collecting one")
      ->option_text("FILE");
  app.add_option("--state-channel", state_channel, "--from-log with an LCM log: the plant's state channel (default PEIC_STATE)")
      ->option_text("NAME");
  app.add_option("--rounds", rounds,
                 "learn in rounds (default 1: one collection): round 1 under the stabilizer, each later round\n"
                 "under this config's own controller with the last round's GP; many short episodes from rest\n"
                 "where nothing holds the plant long, the excitation backing off near a limit; every round\n"
                 "relearns on all episodes so far and is validated (configs/README.md, \"Rounds\")")
      ->option_text("K")
      ->check(peic::cli::in_range(1, 20));
  app.add_option("--episodes", episodes, "with --rounds: at most this many episodes per round (default 40)")
      ->option_text("N")
      ->check(peic::cli::in_range(1, 1000));
  app.parse_or_exit(argc, argv);
  const std::string repo = peic::cli::data_root(repo_arg);
  try {
    using namespace peic;
    const ExperimentConfig cfg = load_experiment_config(config);
    if (cfg.controller.model != ControllerModelKind::kGp && cfg.controller.model != ControllerModelKind::kNominal)
      throw FileError(config, "controller.model: peic_learn needs a gp (or nominal) config, got " +
                                  std::string(to_string(cfg.controller.model)));
    if (out.empty()) {
      if (cfg.controller.gp_model.empty()) app.fail("--out is required (the config names no controller.gp_model)");
      out = resolve_data_path(repo, cfg.controller.gp_model);
    }
    experiment::LearnOptions lo;
    lo.duration_s = duration;
    lo.seed = static_cast<std::uint64_t>(seed);
    if (!max_error.empty()) {
      lo.max_validation_error = cli::split_numbers(max_error);
      try {
        experiment::validation_bounds(cfg, lo.max_validation_error);
      } catch (const Error& e) {
        const std::string what = e.what();
        app.fail("--max-validation-error: " + what.substr(what.find(": ") + 2));
      }
    }
    lo.attempts = static_cast<int>(attempts);
    lo.rounds = static_cast<int>(rounds);
    lo.max_episodes = static_cast<int>(episodes);
    if (!plant_model.empty()) {
      if (!std::filesystem::exists(plant_model)) throw FileError(plant_model, "--plant-model: no such file");
      lo.plant_model = std::filesystem::absolute(plant_model).string();
    }
    if (peic::cli::verbosity() >= 1) lo.log = [](const std::string& s) { std::fprintf(stderr, "peic_learn: %s\n", s.c_str()); };
    if (!from_log.empty()) {
      if (!plant_model.empty() || duration > 0 || rounds > 1)
        app.fail("--from-log trains on the record: no --plant-model, --duration or --rounds");
      if (!cfg.excitation.present)
        throw FileError(config, "excitation: missing section (it holds the learning settings --from-log uses)");
      const RobotDescription& rd = cfg.run().description;
      experiment::RecordedRun rec;
      if (lcm::is_lcm_log(from_log)) {
        const lcm::RecordedStates st = lcm::read_state_log(from_log, state_channel);
        if (st.position.cols() != rd.dof())
          throw FileError(from_log, "states of " + std::to_string(st.position.cols()) + " joints, robot " + rd.robot +
                                        " has " + std::to_string(rd.dof()));
        const Eigen::Index K = st.position.rows() - 1;  // a state carries the input applied before it
        for (Eigen::Index k = 1; k <= K; ++k)
          if (st.sequence[k] != st.sequence[k - 1] + 1)
            throw FileError(from_log, "state sequence jumps from " + std::to_string(st.sequence[k - 1]) + " to " +
                                          std::to_string(st.sequence[k]) +
                                          ": the targets need every period (an lcm-logger beside a run may miss "
                                          "datagrams: use the plant's own record, peic_plant --state-log)");
        rec.source = from_log;
        rec.t.resize(K);
        for (Eigen::Index k = 0; k < K; ++k) rec.t[k] = 1e-6 * double(st.utime[k]);
        rec.q = st.position.topRows(K);
        rec.qd = st.velocity.topRows(K);
        rec.u = st.applied_input.bottomRows(K).leftCols(rd.num_actuated);  // applied from sample k on
        if (peic::cli::verbosity() >= 1)
          std::fprintf(stderr, "peic_learn: %s: %ld states on %s (%ld malformed skipped)\n", from_log.c_str(),
                       static_cast<long>(st.position.rows()), state_channel.c_str(), st.skipped);
      } else {
        rec = experiment::read_recorded_csv(from_log, rd.dof(), rd.num_actuated);
      }
      const int h = experiment::savgol_half_window(cfg.excitation.savgol_window_s, cfg.run().rate_hz,
                                                   cfg.excitation.savgol_order);
      lo.recorded = experiment::recorded_run_log(rec, rd, cfg.run().rate_hz, h, cfg.excitation.savgol_order);
    }
    experiment::LearningReport rep;
    try {
      rep = experiment::learn(cfg, repo, lo);
    } catch (const experiment::FitRefused& e) {
      if (!report.empty()) {
        std::vector<std::string> names;
        for (int c = 0; c < cfg.run().n + cfg.run().m; ++c)
          names.push_back(c < cfg.run().n ? "He_a" + std::to_string(c) : "He_u" + std::to_string(c - cfg.run().n));
        cli::write_json_file(report, report_json(config, out, lo.seed, names, e.report(), nullptr));
      }
      std::fprintf(stderr, "peic_learn: model refused: %s No model file was written (%s).\n", e.what(), out.c_str());
      return 1;
    }
    const std::filesystem::path parent = std::filesystem::path(out).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    if (rep.local)  // excitation.experts > 1: the local GP experts (gp/local.hpp)
      gp::save_model(*rep.local, out);
    else
      gp::save_model(rep.model, out);
    if (!csv.empty()) experiment::write_csv(rep.collection, csv);
    if (!data.empty()) write_data_csv(rep.data, data);
    if (!report.empty())
      cli::write_json_file(report, report_json(config, out, lo.seed, rep.model.output_names(), rep.validation_report, &rep));
    std::string val;
    for (int c = 0; c < rep.model.num_outputs(); ++c) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "%s%s %.3f", c ? ", " : "", rep.model.output_names()[c].c_str(),
                    rep.local ? rep.local_validation_error[c] : rep.validation_report.error[c]);
      val += buf;
    }
    if (rep.local) val += " (" + std::to_string(rep.local->num_experts()) + " local experts)";
    std::printf("%s: nominal %s, %d collection samples, N = %ld training rows, M = %d basis points/channel, "
                "validation error %s (relative, %d held-out rows), collection %.1f s, training %.1f s -> %s\n",
                cfg.run().name.c_str(), cfg.controller.nominal.c_str(), rep.collection.steps, long(rep.train.X.rows()),
                rep.model.max_basis(), val.c_str(), rep.validation_report.validation_rows, rep.collect_seconds,
                rep.train_seconds, out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_learn: error: %s\n", e.what());
    return 1;
  }
}
