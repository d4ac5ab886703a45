// Strict YAML loader of the experiment config (see configs/README.md).
#include "peic/control/config.hpp"

#include <yaml-cpp/yaml.h>

#include <set>

#include "peic/core/error.hpp"

namespace peic {
namespace {

class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw FileError(path_, (key.empty() ? std::string() : key + ": ") + what);
  }

  void check_keys(const YAML::Node& n, const std::string& where, const std::set<std::string>& allowed) const {
    if (!n.IsMap()) fail(where, "expected a map");
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) fail(where, "a key is a list or a map (expected plain key: value entries)");
      const std::string k = as<std::string>(kv.first, where, "a plain key");
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(join(where, k), "unknown key (allowed: " + list + ")");
      }
    }
  }

  static std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

  YAML::Node need(const YAML::Node& n, const std::string& where, const std::string& key) const {
    YAML::Node c = n[key];
    if (!c) fail(join(where, key), "missing field");
    return c;
  }

  template <class T>
  T as(const YAML::Node& n, const std::string& key, const char* type) const {
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
      fail(key, std::string("expected ") + type);
    }
  }
  double num(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected a number");
    return as<double>(n, key, "a number");
  }
  std::string str(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected a string");
    return as<std::string>(n, key, "a string");
  }
  long integer(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(key, "expected an integer");
    return as<long>(n, key, "an integer");
  }
  int int32(const YAML::Node& n, const std::string& key) const {
    const long v = integer(n, key);
    if (v < -2147483647L || v > 2147483647L) fail(key, "integer out of range (|value| < 2^31)");
    return static_cast<int>(v);
  }
  std::vector<double> numbers(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence()) fail(key, "expected a list of numbers");
    std::vector<double> v;
    for (std::size_t i = 0; i < n.size(); ++i) v.push_back(num(n[i], key + "[" + std::to_string(i) + "]"));
    return v;
  }
  double num_or(const YAML::Node& n, const std::string& where, const std::string& key, double def) const {
    return n[key] ? num(n[key], join(where, key)) : def;
  }

  control::SumOfSines sines(const YAML::Node& n, const std::string& where) const {
    check_keys(n, where, {"offset", "terms"});
    control::SumOfSines s;
    s.offset = num_or(n, where, "offset", 0.0);
    const YAML::Node t = need(n, where, "terms");
    if (!t.IsSequence()) fail(join(where, "terms"), "expected a list");
    for (std::size_t i = 0; i < t.size(); ++i) {
      const std::string w = join(where, "terms[" + std::to_string(i) + "]");
      check_keys(t[i], w, {"amplitude", "omega", "phase"});
      control::SineTerm term;
      term.amplitude = num(need(t[i], w, "amplitude"), join(w, "amplitude"));
      term.omega = num(need(t[i], w, "omega"), join(w, "omega"));
      term.phase = num_or(t[i], w, "phase", 0.0);
      s.terms.push_back(term);
    }
    return s;
  }

  std::vector<control::SumOfSines> sines_list(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence()) fail(key, "expected a list (one entry per coordinate)");
    std::vector<control::SumOfSines> v;
    for (std::size_t i = 0; i < n.size(); ++i) v.push_back(sines(n[i], key + "[" + std::to_string(i) + "]"));
    return v;
  }

  control::ScheduledGain gain(const YAML::Node& n, const std::string& where) const {
    check_keys(n, where, {"k0", "k1", "min", "max"});
    control::ScheduledGain g;
    g.k0 = num(need(n, where, "k0"), join(where, "k0"));
    g.k1 = num_or(n, where, "k1", 0.0);
    g.min = num_or(n, where, "min", g.k0);
    g.max = num_or(n, where, "max", 1e12);
    if (!(g.min > 0.0) || g.max < g.min || g.k0 < g.min || g.k0 > g.max)
      fail(where, "needs 0 < min <= k0 <= max");
    return g;
  }
  /// A list of per-coordinate gains, or one map used for every coordinate (size -1: any).
  std::vector<control::ScheduledGain> gains(const YAML::Node& n, const std::string& key) const {
    std::vector<control::ScheduledGain> v;
    if (n.IsMap()) {
      v.push_back(gain(n, key));
    } else if (n.IsSequence()) {
      for (std::size_t i = 0; i < n.size(); ++i) v.push_back(gain(n[i], key + "[" + std::to_string(i) + "]"));
    } else {
      fail(key, "expected a gain map {k0, k1, min, max} or a list of them");
    }
    return v;
  }

 private:
  std::string path_;
};

void broadcast(std::vector<control::ScheduledGain>& g, int size, const Reader& r, const std::string& key) {
  if (int(g.size()) == size) return;
  if (g.size() == 1) {
    g.assign(size, g[0]);
    return;
  }
  r.fail(key, "expected " + std::to_string(size) + " entries (or one map for all)");
}

}  // namespace

const char* to_string(control::ControlLaw law) { return law == control::ControlLaw::kEic ? "eic" : "peic"; }
const char* to_string(ControllerModelKind k) {
  switch (k) {
    case ControllerModelKind::kPhysical: return "physical";
    case ControllerModelKind::kNominal: return "nominal";
    case ControllerModelKind::kGp: return "gp";
  }
  return "?";
}

std::string ExperimentConfig::resolve(const std::string& repo_root, const std::string& rel) {
  if (rel.empty() || rel[0] == '/') return rel;
  return repo_root + "/" + rel;
}

control::ControllerConfig ExperimentConfig::controller_config() const {
  control::ControllerConfig c;
  c.reference = trajectory;
  c.gains = gains;
  c.u_max = Eigen::Map<const Eigen::VectorXd>(input_limits.data(), input_limits.size());
  c.bem = bem;
  c.bem_derivative = bem_derivative;
  c.bem_derivative_cutoff_hz = bem_derivative_cutoff_hz;
  c.bem_filter_hz = bem_filter_hz;
  c.rate_hz = rate_hz;
  c.balance_coords = balance_coords;
  return c;
}

namespace {
ExperimentConfig load_checked(const std::string& path);
}  // namespace

ExperimentConfig load_experiment_config(const std::string& path) {
  // Every yaml-cpp exception not already turned into a message naming the key
  // (a node of an unexpected kind somewhere) still becomes a FileError.
  try {
    return load_checked(path);
  } catch (const YAML::Exception& e) {
    throw FileError(path, std::string("unexpected YAML structure (") + e.what() +
                              "); see configs/README.md for the schema");
  }
}

namespace {
ExperimentConfig load_checked(const std::string& path) {
  Reader r(path);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw FileError(path, "cannot open the experiment config");
  } catch (const YAML::Exception& e) {
    throw FileError(path, std::string("YAML syntax: ") + e.what());
  }
  r.check_keys(root, "", {"name", "robot", "controller", "plant", "rate_hz", "duration_s", "input_limits",
                          "balance_loss_limit", "initial_q", "trajectory", "reference_ramp_s", "sensors",
                          "excitation"});
  ExperimentConfig c;
  c.path = path;
  c.name = r.str(r.need(root, "", "name"), "name");
  c.robot = r.str(r.need(root, "", "robot"), "robot");
  if (c.robot != "furuta" && c.robot != "leg") r.fail("robot", "expected furuta or leg, got '" + c.robot + "'");
  const int n = c.robot == "furuta" ? 1 : 2, m = 1;

  // controller
  const YAML::Node ctl = r.need(root, "", "controller");
  r.check_keys(ctl, "controller",
               {"law", "model", "nominal", "gp_model", "gp_qdd_beyond_data", "balance_coords", "bem", "gains"});
  const std::string law = r.str(r.need(ctl, "controller", "law"), "controller.law");
  if (law == "eic") c.law = control::ControlLaw::kEic;
  else if (law == "peic") c.law = control::ControlLaw::kPeic;
  else r.fail("controller.law", "expected eic or peic, got '" + law + "'");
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
    for (int i : c.balance_coords)
      if (i < 0 || i >= n) r.fail("controller.balance_coords", "index out of [0, n)");
  } else if (c.robot == "furuta") {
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
      else r.fail("controller.bem.derivative", "expected neglect, filtered or reference");
    }
    c.bem_derivative_cutoff_hz = r.num_or(b, "controller.bem", "derivative_cutoff_hz", c.bem_derivative_cutoff_hz);
    c.bem_filter_hz = r.num_or(b, "controller.bem", "filter_hz", c.bem_filter_hz);
  }
  const YAML::Node g = r.need(ctl, "controller", "gains");
  r.check_keys(g, "controller.gains", {"kp1", "kd1", "kp2", "kd2"});
  c.gains.kp1 = r.gains(r.need(g, "controller.gains", "kp1"), "controller.gains.kp1");
  c.gains.kd1 = r.gains(r.need(g, "controller.gains", "kd1"), "controller.gains.kd1");
  c.gains.kp2 = r.gains(r.need(g, "controller.gains", "kp2"), "controller.gains.kp2");
  c.gains.kd2 = r.gains(r.need(g, "controller.gains", "kd2"), "controller.gains.kd2");
  broadcast(c.gains.kp1, n, r, "controller.gains.kp1");
  broadcast(c.gains.kd1, n, r, "controller.gains.kd1");
  broadcast(c.gains.kp2, m, r, "controller.gains.kp2");
  broadcast(c.gains.kd2, m, r, "controller.gains.kd2");

  // plant
  const YAML::Node plant = r.need(root, "", "plant");
  r.check_keys(plant, "plant", {"urdf", "mjcf"});
  c.urdf = r.str(r.need(plant, "plant", "urdf"), "plant.urdf");
  c.mjcf = r.str(r.need(plant, "plant", "mjcf"), "plant.mjcf");

  c.rate_hz = r.num(r.need(root, "", "rate_hz"), "rate_hz");
  if (!(c.rate_hz > 0)) r.fail("rate_hz", "must be positive");
  if (!(c.bem_filter_hz >= 0.0) || c.bem_filter_hz >= 0.5 * c.rate_hz)
    r.fail("controller.bem.filter_hz", "expected 0 (off) or a cutoff in (0, rate_hz / 2)");
  c.duration_s = r.num(r.need(root, "", "duration_s"), "duration_s");
  c.balance_loss_limit = r.num(r.need(root, "", "balance_loss_limit"), "balance_loss_limit");
  c.input_limits = r.numbers(r.need(root, "", "input_limits"), "input_limits");
  if (int(c.input_limits.size()) != n) r.fail("input_limits", "expected n = " + std::to_string(n) + " entries");
  for (double v : c.input_limits)
    if (!(v > 0)) r.fail("input_limits", "entries must be positive");
  if (root["initial_q"]) {
    c.initial_q = r.numbers(root["initial_q"], "initial_q");
    if (int(c.initial_q.size()) != n + m) r.fail("initial_q", "expected n + m entries");
  }
  c.trajectory = control::Trajectory(r.sines_list(r.need(root, "", "trajectory"), "trajectory"));
  if (c.trajectory.size() != n) r.fail("trajectory", "expected n = " + std::to_string(n) + " coordinates");
  if (root["reference_ramp_s"]) {
    const double ramp = r.num(root["reference_ramp_s"], "reference_ramp_s");
    if (!(ramp >= 0)) r.fail("reference_ramp_s", "must be >= 0");
    c.trajectory.set_ramp(ramp);
  }

  // sensors
  const YAML::Node s = r.need(root, "", "sensors");
  r.check_keys(s, "sensors", {"counts_per_rev", "velocity_cutoff_hz", "noise_std", "seed"});
  c.sensors.counts_per_rev = r.numbers(r.need(s, "sensors", "counts_per_rev"), "sensors.counts_per_rev");
  if (int(c.sensors.counts_per_rev.size()) != n + m) r.fail("sensors.counts_per_rev", "expected n + m entries");
  c.sensors.velocity_cutoff_hz = r.num(r.need(s, "sensors", "velocity_cutoff_hz"), "sensors.velocity_cutoff_hz");
  c.sensors.noise_std = r.num_or(s, "sensors", "noise_std", 0.0);
  if (s["seed"]) c.sensors.seed = std::uint64_t(r.integer(s["seed"], "sensors.seed"));

  // excitation (learning pipeline)
  if (root["excitation"]) {
    const YAML::Node e = root["excitation"];
    r.check_keys(e, "excitation", {"mode", "input", "duration_s", "reference_scale", "savgol_window_s",
                                   "savgol_order", "max_points", "stabilizer", "reference", "settle_s", "sparse",
                                   "num_basis", "restarts", "max_iterations", "normalize", "qdd_inputs"});
    ExcitationConfig& x = c.excitation;
    x.present = true;
    x.mode = r.str(r.need(e, "excitation", "mode"), "excitation.mode");
    if (x.mode != "open_loop" && x.mode != "closed_loop") r.fail("excitation.mode", "expected open_loop or closed_loop");
    x.input = r.sines_list(r.need(e, "excitation", "input"), "excitation.input");
    if (int(x.input.size()) != n) r.fail("excitation.input", "expected n entries");
    x.duration_s = r.num(r.need(e, "excitation", "duration_s"), "excitation.duration_s");
    x.reference_scale = r.num_or(e, "excitation", "reference_scale", 1.0);
    x.savgol_window_s = r.num_or(e, "excitation", "savgol_window_s", x.savgol_window_s);
    if (e["savgol_order"]) x.savgol_order = r.int32(e["savgol_order"], "excitation.savgol_order");
    if (e["max_points"]) x.max_points = r.int32(e["max_points"], "excitation.max_points");
    // learning pipeline (peic/experiment/learning.hpp)
    if (e["stabilizer"]) x.stabilizer = r.str(e["stabilizer"], "excitation.stabilizer");
    if (x.mode == "closed_loop" && x.stabilizer.empty())
      r.fail("excitation.stabilizer", "closed_loop excitation needs the stabilizing controller's config");
    if (e["reference"]) {
      x.reference = r.sines_list(e["reference"], "excitation.reference");
      if (int(x.reference.size()) != n) r.fail("excitation.reference", "expected n entries");
    }
    x.settle_s = r.num_or(e, "excitation", "settle_s", x.settle_s);
    if (e["sparse"]) {
      x.sparse = r.str(e["sparse"], "excitation.sparse");
      if (x.sparse != "none" && x.sparse != "sod" && x.sparse != "vfe")
        r.fail("excitation.sparse", "expected none, sod or vfe");
    }
    if (e["num_basis"]) x.num_basis = r.int32(e["num_basis"], "excitation.num_basis");
    if (e["restarts"]) x.restarts = r.int32(e["restarts"], "excitation.restarts");
    if (e["max_iterations"]) x.max_iterations = r.int32(e["max_iterations"], "excitation.max_iterations");
    if (e["normalize"]) x.normalize = r.as<bool>(e["normalize"], "excitation.normalize", "a boolean");
    if (e["qdd_inputs"]) {
      x.qdd_inputs = r.str(e["qdd_inputs"], "excitation.qdd_inputs");
      if (x.qdd_inputs != "auto" && x.qdd_inputs != "own" && x.qdd_inputs != "all")
        r.fail("excitation.qdd_inputs", "expected auto, own or all");
    }
    if (!(x.duration_s > 0)) r.fail("excitation.duration_s", "must be positive");
    if (!(x.savgol_window_s > 0) || x.savgol_order < 2)
      r.fail("excitation.savgol_order", "qdd needs savgol_order >= 2 and a positive window");
    if (x.max_points < 2 || x.num_basis < 1 || x.restarts < 1 || x.max_iterations < 1)
      r.fail("excitation", "max_points >= 2, num_basis >= 1, restarts >= 1, max_iterations >= 1");
  }
  return c;
}
}  // namespace

}  // namespace peic
