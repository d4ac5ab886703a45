// Strict YAML loader of the controller's part of an experiment file (configs/README.md).
#include "peic/control/config.hpp"

#include <algorithm>
#include <cmath>

#include "control/sines_reader.hpp"
#include "core/config_reader.hpp"

namespace peic {
namespace {

using peic::detail::ConfigReader;

control::ScheduledGain read_gain(const ConfigReader& r, const YAML::Node& n, const std::string& where) {
  r.check_keys(n, where, {"k0", "k1", "min", "max"});
  control::ScheduledGain g;
  g.k0 = r.num(r.need(n, where, "k0"), ConfigReader::join(where, "k0"));
  g.k1 = r.num_or(n, where, "k1", 0.0);
  g.min = r.num_or(n, where, "min", g.k0);
  g.max = r.num_or(n, where, "max", 1e12);
  if (!(g.min > 0.0) || g.max < g.min || g.k0 < g.min || g.k0 > g.max) r.fail(where, "needs 0 < min <= k0 <= max");
  return g;
}

/// A list of per-coordinate gains, or one map (or a list of one) used for every coordinate; `size` entries.
std::vector<control::ScheduledGain> read_gains(const ConfigReader& r, const YAML::Node& n, const std::string& key,
                                               int size) {
  std::vector<control::ScheduledGain> v;
  if (n.IsMap()) {
    v.assign(size, read_gain(r, n, key));
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) v.push_back(read_gain(r, n[i], key + "[" + std::to_string(i) + "]"));
    if (v.size() == 1) v.assign(size, v[0]);
    if (int(v.size()) != size) r.fail(key, "expected " + std::to_string(size) + " entries (or one map for all)");
  } else {
    r.fail(key, "expected a gain map {k0, k1, min, max} or a list of them");
  }
  return v;
}

control::ControllerSetup load_checked(const std::string& path) {
  const ConfigReader r(path);
  auto [root, run] = peic::detail::open_experiment_file(r);
  const int n = run.n, m = run.m;
  control::ControllerSetup c;
  c.run = run;

  const YAML::Node ctl = r.need(root, "", "controller");
  r.check_keys(ctl, "controller",
               {"law", "model", "nominal", "gp_model", "gp_qdd_beyond_data", "balance_coords", "bem", "gains", "lqr"});
  const std::string law = r.str(r.need(ctl, "controller", "law"), "controller.law");
  if (law == "eic") c.law = control::ControlLaw::kEic;
  else if (law == "peic") c.law = control::ControlLaw::kPeic;
  else if (law == "lqr") c.law = control::ControlLaw::kLqr;
  else r.fail("controller.law", "expected eic, peic or lqr, got '" + law + "'");
  const std::string model = r.str(r.need(ctl, "controller", "model"), "controller.model");
  if (model == "physical") c.model = ControllerModelKind::kPhysical;
  else if (model == "nominal") c.model = ControllerModelKind::kNominal;
  else if (model == "gp") c.model = ControllerModelKind::kGp;
  else r.fail("controller.model", "expected physical, nominal or gp, got '" + model + "'");
  if (c.model != ControllerModelKind::kPhysical) c.nominal = r.str(r.need(ctl, "controller", "nominal"), "controller.nominal");
  if (c.model == ControllerModelKind::kGp) c.gp_model = r.str(r.need(ctl, "controller", "gp_model"), "controller.gp_model");
  if (ctl["gp_qdd_beyond_data"]) {
    const std::string e = r.str(ctl["gp_qdd_beyond_data"], "controller.gp_qdd_beyond_data");
    if (e == "linear") c.gp_linear_qdd = true;
    else if (e == "decay") c.gp_linear_qdd = false;
    else r.fail("controller.gp_qdd_beyond_data", "expected linear or decay, got '" + e + "'");
  }
  if (c.law == control::ControlLaw::kPeic) {
    const YAML::Node bc = r.need(ctl, "controller", "balance_coords");
    for (double v : r.numbers(bc, "controller.balance_coords")) {
      if (!(v >= 0 && v < n) || v != static_cast<double>(static_cast<int>(v)))  // also NaN / huge: no UB cast
        r.fail("controller.balance_coords", "expected an integer index in [0, n), got " + std::to_string(v));
      c.balance_coords.push_back(static_cast<int>(v));
    }
    if (int(c.balance_coords.size()) != m) r.fail("controller.balance_coords", "expected m = 1 index");
  } else if (n == 1) {
    c.balance_coords = {0};
  }
  if (ctl["bem"]) {
    const YAML::Node b = ctl["bem"];
    r.check_keys(b, "controller.bem", {"max_iterations", "time_budget_s", "limit", "derivative", "derivative_cutoff_hz",
                                        "filter_hz"});
    if (b["max_iterations"]) c.bem.max_iterations = r.int32(b["max_iterations"], "controller.bem.max_iterations");
    c.bem.time_budget_s = r.num_or(b, "controller.bem", "time_budget_s", c.bem.time_budget_s);
    c.bem.limit = r.num_or(b, "controller.bem", "limit", c.bem.limit);
    if (b["derivative"]) {
      const std::string d = r.str(b["derivative"], "controller.bem.derivative");
      if (d == "neglect") c.bem_derivative = control::BemDerivative::kNeglect;
      else if (d == "filtered") c.bem_derivative = control::BemDerivative::kFiltered;
      else if (d == "reference") c.bem_derivative = control::BemDerivative::kReference;
      else if (d == "implicit") c.bem_derivative = control::BemDerivative::kImplicit;
      else r.fail("controller.bem.derivative", "expected neglect, filtered, reference or implicit");
    }
    c.bem_derivative_cutoff_hz = r.num_or(b, "controller.bem", "derivative_cutoff_hz", c.bem_derivative_cutoff_hz);
    c.bem_filter_hz = r.num_or(b, "controller.bem", "filter_hz", c.bem_filter_hz);
  }
  if (!(c.bem_filter_hz >= 0.0) || c.bem_filter_hz >= 0.5 * run.rate_hz)
    r.fail("controller.bem.filter_hz", "expected 0 (off) or a cutoff in (0, rate_hz / 2)");
  if (c.law == control::ControlLaw::kLqr) {
    // the LQR's weights (diagonals of Q: q then qd, 2N entries; R: n entries); no EIC gains
    if (ctl["gains"]) r.fail("controller.gains", "law lqr takes controller.lqr {q, r}, not EIC gains");
    const YAML::Node l = r.need(ctl, "controller", "lqr");
    r.check_keys(l, "controller.lqr", {"q", "r"});
    const std::vector<double> q = r.numbers(r.need(l, "controller.lqr", "q"), "controller.lqr.q");
    const std::vector<double> rr = r.numbers(r.need(l, "controller.lqr", "r"), "controller.lqr.r");
    if (int(q.size()) != 2 * (n + m) || !std::all_of(q.begin(), q.end(), [](double v) { return v >= 0 && std::isfinite(v); }))
      r.fail("controller.lqr.q", "expected 2N = " + std::to_string(2 * (n + m)) + " finite weights >= 0 (q, then qd)");
    if (int(rr.size()) != n || !std::all_of(rr.begin(), rr.end(), [](double v) { return v > 0 && std::isfinite(v); }))
      r.fail("controller.lqr.r", "expected n = " + std::to_string(n) + " finite weights > 0");
    c.lqr_q = Eigen::Map<const Eigen::VectorXd>(q.data(), q.size());
    c.lqr_r = Eigen::Map<const Eigen::VectorXd>(rr.data(), rr.size());
  } else {
    if (ctl["lqr"]) r.fail("controller.lqr", "only for law lqr");
    const YAML::Node g = r.need(ctl, "controller", "gains");
    r.check_keys(g, "controller.gains", {"kp1", "kd1", "kp2", "kd2"});
    c.gains.kp1 = read_gains(r, r.need(g, "controller.gains", "kp1"), "controller.gains.kp1", n);
    c.gains.kd1 = read_gains(r, r.need(g, "controller.gains", "kd1"), "controller.gains.kd1", n);
    c.gains.kp2 = read_gains(r, r.need(g, "controller.gains", "kp2"), "controller.gains.kp2", m);
    c.gains.kd2 = read_gains(r, r.need(g, "controller.gains", "kd2"), "controller.gains.kd2", m);
  }

  // The physical model's URDF; the MJCF beside it is the plant's (sim/plant_setup.hpp).
  // A robot file gives both (its urdf and mjcf); the experiment's `plant` may replace either.
  const RobotDescription& d = run.description;
  const YAML::Node plant = d.source.empty() ? r.need(root, "", "plant") : root["plant"];
  if (plant) r.check_keys(plant, "plant", {"urdf", "mjcf"});
  c.urdf = plant && (plant["urdf"] || d.source.empty()) ? r.str(r.need(plant, "plant", "urdf"), "plant.urdf") : d.urdf;

  c.trajectory = control::Trajectory(peic::detail::read_sines_list(r, r.need(root, "", "trajectory"), "trajectory"));
  if (c.trajectory.size() != n) r.fail("trajectory", "expected n = " + std::to_string(n) + " coordinates");
  if (root["reference_ramp_s"]) {
    const double ramp = r.num(root["reference_ramp_s"], "reference_ramp_s");
    if (!(ramp >= 0)) r.fail("reference_ramp_s", "must be >= 0");
    c.trajectory.set_ramp(ramp);
  }
  return c;
}

}  // namespace

const char* to_string(control::ControlLaw law) {
  switch (law) {
    case control::ControlLaw::kEic: return "eic";
    case control::ControlLaw::kPeic: return "peic";
    case control::ControlLaw::kLqr: return "lqr";
  }
  return "?";
}
const char* to_string(ControllerModelKind k) {
  switch (k) {
    case ControllerModelKind::kPhysical: return "physical";
    case ControllerModelKind::kNominal: return "nominal";
    case ControllerModelKind::kGp: return "gp";
  }
  return "?";
}

namespace control {

ControllerConfig ControllerSetup::controller_config() const {
  ControllerConfig c;
  c.reference = trajectory;
  c.gains = gains;
  c.u_max = Eigen::Map<const Eigen::VectorXd>(run.input_limits.data(), run.input_limits.size());
  c.bem = bem;
  c.bem_derivative = bem_derivative;
  c.bem_derivative_cutoff_hz = bem_derivative_cutoff_hz;
  c.bem_filter_hz = bem_filter_hz;
  c.rate_hz = run.rate_hz;
  c.balance_coords = balance_coords;
  c.lqr_q = lqr_q;
  c.lqr_r = lqr_r;
  return c;
}

ControllerSetup load_controller_setup(const std::string& path) {
  return peic::detail::with_yaml_errors(path, [&] { return load_checked(path); });
}

}  // namespace control
}  // namespace peic
