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
    "the measured angles, forms H^e = u - Dbar qdd - Hbar, trains the GP and saves it.\n"
    "\n"
    "options:\n"
    "  --config FILE     experiment config with controller.model gp (or nominal) and an excitation section\n"
    "  --out FILE.gpm    model file to write (default: the config's controller.gp_model, relative to --repo)\n"
    "  --duration S      collection length in seconds (default: excitation.duration_s)\n"
    "  --seed N          GP optimizer restarts / subset seed (default 1)\n"
    "  --repo DIR        repository / data root for the relative paths of the config\n"
    "  --plant-model F   collect on this MJCF (another model of the same robot; absolute or\n"
    "                    relative to the working directory) instead of the config's plant.mjcf\n"
    "  --csv FILE        also write the collection run log (CSV)\n"
    "  --data FILE       also write the usable training rows: t, x (3 dof), H^e (dof) (CSV)\n"
    "  --quiet           no progress output\n"
    "  -h, --help        this text\n";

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
  peic::cli::Args a(argc, argv, kUsage);
  a.allow({"config", "out", "duration", "seed", "repo", "plant-model", "csv", "data", "quiet"});
  if (!a.positional().empty()) a.fail("unexpected argument '" + a.positional()[0] + "'");
  const std::string config = a.required("config");
  const std::string repo = peic::cli::data_root(a);
  const double duration = a.num("duration", -1.0);
  const long seed = a.integer("seed", 1);
  if (a.has("duration") && !(duration > 0)) a.fail("--duration must be positive");
  if (seed < 0) a.fail("--seed must be >= 0");
  const bool quiet = a.has("quiet");
  try {
    using namespace peic;
    const ExperimentConfig cfg = load_experiment_config(config);
    if (cfg.model != ControllerModelKind::kGp && cfg.model != ControllerModelKind::kNominal)
      throw FileError(config, "controller.model: peic_learn needs a gp (or nominal) config, got " +
                                  std::string(to_string(cfg.model)));
    std::string out = a.str("out");
    if (out.empty()) {
      if (cfg.gp_model.empty()) a.fail("--out is required (the config names no controller.gp_model)");
      out = ExperimentConfig::resolve(repo, cfg.gp_model);
    }
    experiment::LearnOptions lo;
    lo.duration_s = duration;
    lo.seed = static_cast<std::uint64_t>(seed);
    if (a.has("plant-model")) {
      const std::string pm = a.required("plant-model");
      if (!std::filesystem::exists(pm)) throw FileError(pm, "--plant-model: no such file");
      lo.plant_model = std::filesystem::absolute(pm).string();
    }
    if (!quiet) lo.log = [](const std::string& s) { std::fprintf(stderr, "peic_learn: %s\n", s.c_str()); };
    const experiment::LearningReport rep = experiment::learn(cfg, repo, lo);
    const std::filesystem::path parent = std::filesystem::path(out).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    gp::save_model(rep.model, out);
    if (a.has("csv")) experiment::write_csv(rep.collection, a.required("csv"));
    if (a.has("data")) write_data_csv(rep.data, a.required("data"));
    std::printf("%s: nominal %s, %d collection samples, N = %ld training rows, M = %d basis points/channel, "
                "collection %.1f s, training %.1f s -> %s\n",
                cfg.name.c_str(), cfg.nominal.c_str(), rep.collection.steps, long(rep.train.X.rows()),
                rep.model.max_basis(), rep.collect_seconds, rep.train_seconds, out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_learn: error: %s\n", e.what());
    return 1;
  }
}
