// peic_learn: the learning pipeline of one experiment config (collection with
// sum-of-sines excitation, Savitzky-Golay qdd, H^e targets for the config's
// nominal model, GP training), writing the .gpm the controller loads.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/cli.hpp"
#include "peic/experiment/learning.hpp"
#include "peic/gp/model_file.hpp"

namespace {

const char* kUsage =
    "usage: peic_learn --config CONFIG.yaml --out FILE.gpm [options]\n"
    "\n"
    "Runs the learning pipeline of an experiment config (its robot, nominal model\n"
    "and `excitation:` section; see configs/README.md): collects data on the MuJoCo\n"
    "plant (sum-of-sines input; closed_loop: on top of the stabilizing controller\n"
    "named by excitation.stabilizer), estimates qdd with a Savitzky-Golay filter of\n"
    "the measured angles, forms H^e = u - Dbar qdd - Hbar, trains the GP and saves it.";
const char* kFooter = "Exit status: 0 done, 1 error, 2 usage.";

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

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_learn", kUsage, kFooter);
  std::string config, out, repo_arg, plant_model, csv, data;
  double duration = -1.0;
  long seed = 1;
  bool quiet = false;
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
  app.add_option("--repo", repo_arg, "repository / data root for the relative paths of the config")->option_text("DIR");
  app.add_option("--plant-model", plant_model,
                 "collect on this MJCF (another model of the same robot; absolute or\n"
                 "relative to the working directory) instead of the config's plant.mjcf")
      ->option_text("F");
  app.add_option("--csv", csv, "also write the collection run log (CSV)")->option_text("FILE");
  app.add_option("--data", data, "also write the usable training rows: t, x (3 dof), H^e (dof) (CSV)")
      ->option_text("FILE");
  app.add_flag("--quiet", quiet, "no progress output");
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
    if (!plant_model.empty()) {
      if (!std::filesystem::exists(plant_model)) throw FileError(plant_model, "--plant-model: no such file");
      lo.plant_model = std::filesystem::absolute(plant_model).string();
    }
    if (!quiet) lo.log = [](const std::string& s) { std::fprintf(stderr, "peic_learn: %s\n", s.c_str()); };
    const experiment::LearningReport rep = experiment::learn(cfg, repo, lo);
    const std::filesystem::path parent = std::filesystem::path(out).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    gp::save_model(rep.model, out);
    if (!csv.empty()) experiment::write_csv(rep.collection, csv);
    if (!data.empty()) write_data_csv(rep.data, data);
    std::printf("%s: nominal %s, %d collection samples, N = %ld training rows, M = %d basis points/channel, "
                "collection %.1f s, training %.1f s -> %s\n",
                cfg.run().name.c_str(), cfg.controller.nominal.c_str(), rep.collection.steps, long(rep.train.X.rows()),
                rep.model.max_basis(), rep.collect_seconds, rep.train_seconds, out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_learn: error: %s\n", e.what());
    return 1;
  }
}
