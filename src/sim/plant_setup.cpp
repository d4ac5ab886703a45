// Strict YAML loader of the plant's part of an experiment file (configs/README.md).
#include "peic/sim/plant_setup.hpp"

#include "core/config_reader.hpp"

namespace peic::sim {
namespace {

using peic::detail::ConfigReader;

PlantSetup load_checked(const std::string& path) {
  const ConfigReader r(path);
  auto [root, run] = peic::detail::open_experiment_file(r);
  const int N = run.n + run.m;
  PlantSetup p;
  p.run = run;

  const YAML::Node plant = r.need(root, "", "plant");
  r.check_keys(plant, "plant", {"urdf", "mjcf"});
  p.mjcf = r.str(r.need(plant, "plant", "mjcf"), "plant.mjcf");
  if (root["initial_q"]) {
    p.initial_q = r.numbers(root["initial_q"], "initial_q");
    if (int(p.initial_q.size()) != N) r.fail("initial_q", "expected n + m entries");
  }

  const YAML::Node s = r.need(root, "", "sensors");
  r.check_keys(s, "sensors", {"counts_per_rev", "velocity_cutoff_hz", "noise_std", "seed"});
  p.sensors.counts_per_rev = r.numbers(r.need(s, "sensors", "counts_per_rev"), "sensors.counts_per_rev");
  if (int(p.sensors.counts_per_rev.size()) != N) r.fail("sensors.counts_per_rev", "expected n + m entries");
  p.sensors.velocity_cutoff_hz = r.num(r.need(s, "sensors", "velocity_cutoff_hz"), "sensors.velocity_cutoff_hz");
  p.sensors.noise_std = r.num_or(s, "sensors", "noise_std", 0.0);
  if (s["seed"]) p.sensors.seed = std::uint64_t(r.integer(s["seed"], "sensors.seed"));
  p.sensors.dt = 1.0 / run.rate_hz;
  return p;
}

}  // namespace

PlantSetup load_plant_setup(const std::string& path) {
  return peic::detail::with_yaml_errors(path, [&] { return load_checked(path); });
}

MujocoPlant make_plant(const PlantSetup& setup, const std::string& repo_root) {
  const RobotDescription& rd = setup.run.description;
  return MujocoPlant(resolve_data_path(repo_root, setup.mjcf), rd.joints, rd.num_actuated);
}

}  // namespace peic::sim
