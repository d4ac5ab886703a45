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

  const RobotDescription& d = run.description;
  const bool robot_file = !d.source.empty();
  // A robot file gives the MJCF; the experiment's `plant` may replace it.
  const YAML::Node plant = robot_file ? root["plant"] : r.need(root, "", "plant");
  if (plant) r.check_keys(plant, "plant", {"urdf", "mjcf"});
  p.mjcf = plant && (plant["mjcf"] || !robot_file) ? r.str(r.need(plant, "plant", "mjcf"), "plant.mjcf") : d.mjcf;
  if (root["initial_q"]) {
    p.initial_q = r.numbers(root["initial_q"], "initial_q");
    if (int(p.initial_q.size()) != N) r.fail("initial_q", "expected n + m entries");
  }

  // Sensors: a robot file gives the encoders and the velocity filter; the experiment's
  // `sensors` may override the filter and add noise (a built-in robot needs them all here).
  const YAML::Node s = robot_file ? root["sensors"] : r.need(root, "", "sensors");
  if (s) r.check_keys(s, "sensors", {"counts_per_rev", "velocity_cutoff_hz", "noise_std", "seed"});
  if (s && s["counts_per_rev"]) {
    if (robot_file) r.fail("sensors.counts_per_rev", "the robot file gives the encoders (" + d.source + ")");
    const std::vector<double> counts = r.numbers(s["counts_per_rev"], "sensors.counts_per_rev");
    if (int(counts.size()) != N) r.fail("sensors.counts_per_rev", "expected n + m entries");
    for (double c : counts) {
      if (!(c >= 0) || !std::isfinite(c)) r.fail("sensors.counts_per_rev", "entries must be >= 0 (0: not quantized)");
      p.sensors.resolution.push_back(c > 0 ? 2.0 * M_PI / c : 0.0);
    }
  } else if (robot_file) {
    p.sensors.resolution = d.encoder_resolution;
  } else {
    r.need(s, "sensors", "counts_per_rev");
  }
  p.sensors.velocity_cutoff_hz = s && s["velocity_cutoff_hz"]
                                     ? r.num(s["velocity_cutoff_hz"], "sensors.velocity_cutoff_hz")
                                     : (robot_file ? d.velocity_cutoff_hz
                                                   : r.num(r.need(s, "sensors", "velocity_cutoff_hz"),
                                                           "sensors.velocity_cutoff_hz"));
  if (!(p.sensors.velocity_cutoff_hz > 0)) r.fail("sensors.velocity_cutoff_hz", "must be positive");
  if (s) {
    p.sensors.noise_std = r.num_or(s, "sensors", "noise_std", 0.0);
    if (s["seed"]) p.sensors.seed = std::uint64_t(r.integer(s["seed"], "sensors.seed"));
  }
  p.sensors.dt = 1.0 / run.rate_hz;
  return p;
}

}  // namespace

PlantSetup load_plant_setup(const std::string& path) {
  return peic::detail::with_yaml_errors(path, [&] { return load_checked(path); });
}

MujocoPlant make_plant(const PlantSetup& setup, const std::string& repo_root) {
  const RobotDescription& rd = setup.run.description;
  const std::string mjcf = resolve_data_path(repo_root, setup.mjcf);
  MujocoPlant plant(mjcf, rd.joints, rd.num_actuated);
  for (int i = 0; i < plant.dof() && i < static_cast<int>(rd.encoder_resolution.size()); ++i)
    if (rd.encoder_resolution[i] > 0 && rd.prismatic[i] != plant.prismatic(i))
      throw FileError(rd.source, "joint '" + rd.joints[i] + "': the encoder counts per " +
                                     (rd.prismatic[i] ? "metre, but " : "revolution, but ") + mjcf + " makes it a " +
                                     (plant.prismatic(i) ? "slide (counts_per_metre)" : "hinge (counts_per_rev)"));
  return plant;
}

}  // namespace peic::sim
