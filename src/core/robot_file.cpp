// The robot file: a robot described as data (schema: docs/new-robot.md).
#include <yaml-cpp/yaml.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <set>

#include "core/config_reader.hpp"
#include "peic/core/robot.hpp"
#include "peic/dynamics/coordinate_map.hpp"  // header-only: the checks of J

namespace peic {
namespace {

using detail::beside_file;
using detail::ConfigReader;

double positive(const ConfigReader& r, const YAML::Node& n, const std::string& key) {
  const double v = r.num(n, key);
  if (!(v > 0) || !std::isfinite(v)) r.fail(key, "must be a positive number");
  return v;
}

double nonnegative_or(const ConfigReader& r, const YAML::Node& n, const std::string& where, const std::string& key,
                      double def) {
  const double v = r.num_or(n, where, key, def);
  if (!(v >= 0) || !std::isfinite(v)) r.fail(ConfigReader::join(where, key), "must be a number >= 0");
  return v;
}

// drive: {type: torque | force | dc_motor, ...} of one actuated joint.
DriveParameters read_drive(const ConfigReader& r, const YAML::Node& d, const std::string& where) {
  DriveParameters p;
  if (!d) return p;  // torque (force) input
  const std::string type = d.IsMap() && d["type"] ? r.str(d["type"], where + ".type") : std::string();
  if (type == "torque" || type == "force") {
    r.check_keys(d, where, {"type", "armature", "damping"});
  } else if (type == "dc_motor") {
    // Voltage input through a geared DC motor (the Furuta's SRV02, models/README.md):
    // tau = eta_g Kg eta_m kt (V - Kg km qd) / Rm.
    r.check_keys(d, where, {"type", "resistance", "torque_constant", "back_emf_constant", "gear_ratio",
                            "gear_efficiency", "motor_efficiency", "armature", "damping"});
    const double Rm = positive(r, r.need(d, where, "resistance"), where + ".resistance");
    const double kt = positive(r, r.need(d, where, "torque_constant"), where + ".torque_constant");
    const double km = positive(r, r.need(d, where, "back_emf_constant"), where + ".back_emf_constant");
    const double Kg = positive(r, r.need(d, where, "gear_ratio"), where + ".gear_ratio");
    const double eta_g = d["gear_efficiency"] ? positive(r, d["gear_efficiency"], where + ".gear_efficiency") : 1.0;
    const double eta_m = d["motor_efficiency"] ? positive(r, d["motor_efficiency"], where + ".motor_efficiency") : 1.0;
    if (eta_g > 1.0 || eta_m > 1.0) r.fail(where, "efficiencies must be in (0, 1]");
    p.gain = eta_g * Kg * eta_m * kt / Rm;  // the same order as furuta_catalog::kVoltageGain
    p.back_emf = Kg * km;
  } else {
    r.fail(where + ".type", "expected torque, force or dc_motor" + (type.empty() ? std::string() : ", got '" + type + "'"));
  }
  p.armature = nonnegative_or(r, d, where, "armature", 0.0);
  p.damping = nonnegative_or(r, d, where, "damping", 0.0);
  return p;
}

Eigen::MatrixXd read_matrix(const ConfigReader& r, const YAML::Node& n, const std::string& key, int N) {
  if (!n.IsSequence() || int(n.size()) != N) r.fail(key, "expected " + std::to_string(N) + " rows (a list of lists)");
  Eigen::MatrixXd M(N, N);
  for (int i = 0; i < N; ++i) {
    const std::vector<double> row = r.numbers(n[i], key + "[" + std::to_string(i) + "]");
    if (int(row.size()) != N) r.fail(key + "[" + std::to_string(i) + "]", "expected " + std::to_string(N) + " entries");
    for (int j = 0; j < N; ++j) {
      if (!std::isfinite(row[j])) r.fail(key, "entries must be finite");
      M(i, j) = row[j];
    }
  }
  return M;
}

RobotDescription read(const ConfigReader& r) {
  const YAML::Node root = r.load("the robot file");
  r.check_keys(root, "", {"name", "urdf", "mjcf", "joints", "joint_from_model", "velocity_cutoff_hz",
                          "balance_loss_limit", "nominal_models"});
  RobotDescription d;
  d.source = r.path();
  d.robot = r.str(r.need(root, "", "name"), "name");
  if (d.robot.empty()) r.fail("name", "must not be empty");
  d.urdf = beside_file(r.path(), r.str(r.need(root, "", "urdf"), "urdf"));
  d.mjcf = beside_file(r.path(), r.str(r.need(root, "", "mjcf"), "mjcf"));

  const YAML::Node joints = r.need(root, "", "joints");
  if (!joints.IsSequence() || joints.size() < 2)
    r.fail("joints", "expected a list of at least 2 joints (model order: the actuated ones first)");
  if (joints.size() > static_cast<std::size_t>(kMaxDof))
    r.fail("joints", "at most " + std::to_string(kMaxDof) + " joints (kMaxDof)");
  std::set<std::string> names;
  bool unactuated_seen = false;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::string where = "joints[" + std::to_string(i) + "]";
    const YAML::Node j = joints[i];
    r.check_keys(j, where, {"name", "actuated", "drive", "input_limit", "encoder"});
    const std::string name = r.str(r.need(j, where, "name"), where + ".name");
    if (name.empty() || !names.insert(name).second) r.fail(where + ".name", "expected a unique joint name, got '" + name + "'");
    const bool actuated = j["actuated"] ? r.as<bool>(j["actuated"], where + ".actuated", "true or false") : false;
    if (actuated && unactuated_seen)
      r.fail(where + ".actuated", "list the actuated joints first: the model order is actuated, then unactuated "
                                  "(a joint's place in the kinematic chain does not matter)");
    if (!actuated) {
      unactuated_seen = true;
      for (const char* k : {"drive", "input_limit"})
        if (j[k]) r.fail(where + "." + k, "only an actuated joint has one");
    } else {
      d.drives.push_back(read_drive(r, j["drive"], where + ".drive"));
      d.input_limits.push_back(positive(r, r.need(j, where, "input_limit"), where + ".input_limit"));
      ++d.num_actuated;
    }
    d.joints.push_back(name);
    // encoder: {counts_per_rev: C} (revolute) or {counts_per_metre: C} (prismatic); none: not quantized
    double res = 0.0;
    bool linear = false;
    if (const YAML::Node e = j["encoder"]) {
      r.check_keys(e, where + ".encoder", {"counts_per_rev", "counts_per_metre"});
      if (e["counts_per_rev"] && e["counts_per_metre"])
        r.fail(where + ".encoder", "give counts_per_rev (revolute joint) or counts_per_metre (prismatic), not both");
      if (e["counts_per_rev"]) res = 2.0 * M_PI / positive(r, e["counts_per_rev"], where + ".encoder.counts_per_rev");
      else if (e["counts_per_metre"]) {
        res = 1.0 / positive(r, e["counts_per_metre"], where + ".encoder.counts_per_metre");
        linear = true;
      } else {
        r.fail(where + ".encoder", "expected counts_per_rev or counts_per_metre");
      }
    }
    d.encoder_resolution.push_back(res);
    d.prismatic.push_back(linear);
  }
  if (d.num_actuated == 0) r.fail("joints", "no joint is actuated (set actuated: true on the first n joints)");
  if (!unactuated_seen) r.fail("joints", "every joint is actuated: peic controls underactuated robots (m >= 1)");
  const int num_unactuated = static_cast<int>(joints.size()) - d.num_actuated;
  if (num_unactuated > d.num_actuated)
    r.fail("joints", std::to_string(num_unactuated) + " unactuated joints but " + std::to_string(d.num_actuated) +
                         " actuated: the EIC needs n >= m (the inputs reach every unactuated joint through "
                         "D_ua, rank m, eq. (5))");
  // The drives share one gain (the physical model divides its equation by it, physical_model.hpp).
  for (const DriveParameters& p : d.drives)
    if (p.gain != d.drives.front().gain)
      r.fail("joints", "every actuated joint needs the same drive gain (a torque drive has gain 1)");
  bool all_torque = true;
  for (const DriveParameters& p : d.drives)
    all_torque &= p.gain == 1.0 && p.back_emf == 0.0 && p.armature == 0.0 && p.damping == 0.0;
  if (all_torque) d.drives.clear();  // plain torque input, as a built-in robot without drives

  const int N = d.dof();
  d.joint_from_model = root["joint_from_model"] ? read_matrix(r, root["joint_from_model"], "joint_from_model", N)
                                                : Eigen::MatrixXd::Identity(N, N);
  try {
    check_joint_from_model(d.joint_from_model, N, d.num_actuated, "joint_from_model");
  } catch (const Error& e) {
    throw FileError(r.path(), e.what());
  }
  d.model_from_joint = inverse_map(d.joint_from_model);
  d.velocity_cutoff_hz = positive(r, r.need(root, "", "velocity_cutoff_hz"), "velocity_cutoff_hz");
  d.balance_loss_limit = positive(r, r.need(root, "", "balance_loss_limit"), "balance_loss_limit");

  if (const YAML::Node nm = root["nominal_models"]) {
    if (!nm.IsMap()) r.fail("nominal_models", "expected a map of name: {urdf: FILE} or {inertia: [[...]], gravity_urdf: FILE}");
    for (const auto& kv : nm) {
      const std::string name = r.as<std::string>(kv.first, "nominal_models", "a name");
      const std::string where = "nominal_models." + name;
      const YAML::Node m = kv.second;
      r.check_keys(m, where, {"urdf", "inertia", "gravity_urdf"});
      NominalModelSpec spec;
      if (m["urdf"] && m["inertia"]) r.fail(where, "give urdf (a rough rigid-body model) or inertia (constant D), not both");
      if (m["urdf"]) {
        if (m["gravity_urdf"]) r.fail(where + ".gravity_urdf", "only with inertia (a rough URDF has its own gravity)");
        spec.urdf = beside_file(r.path(), r.str(m["urdf"], where + ".urdf"));
      } else if (m["inertia"]) {
        spec.inertia = read_matrix(r, m["inertia"], where + ".inertia", N);
        if (!spec.inertia.isApprox(spec.inertia.transpose(), 1e-12))
          r.fail(where + ".inertia", "must be symmetric");
        Eigen::LLT<Eigen::MatrixXd> llt(spec.inertia);
        if (llt.info() != Eigen::Success) r.fail(where + ".inertia", "must be positive definite");
        if (m["gravity_urdf"]) spec.gravity_urdf = beside_file(r.path(), r.str(m["gravity_urdf"], where + ".gravity_urdf"));
      } else {
        r.fail(where, "expected urdf or inertia");
      }
      d.nominal_models[name] = spec;
    }
  }
  return d;
}

}  // namespace

bool is_robot_file(const std::string& robot) {
  auto ends = [&](const char* s) {
    const std::string e(s);
    return robot.size() >= e.size() && robot.compare(robot.size() - e.size(), e.size(), e) == 0;
  };
  return ends(".yaml") || ends(".yml");
}

RobotDescription load_robot_file(const std::string& path) {
  return detail::with_yaml_errors(path, [&] { return read(ConfigReader(path)); });
}

}  // namespace peic
