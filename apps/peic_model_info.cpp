// peic_model_info: prints a JSON summary of a robot model (joints, masses,
// D and H at q) and, with --mjcf, checks that the MuJoCo plant agrees with
// the URDF. Exit codes: 0 ok, 1 file/model error, 2 usage error.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "peic/core/error.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "peic/dynamics/urdf_loader.hpp"
#include "peic/sim/mjcf_model.hpp"

namespace {

constexpr const char* kUsage =
    "usage: peic_model_info --urdf FILE [--mjcf FILE] [--actuated a,b --unactuated c]\n"
    "                       [--motor torque|furuta-catalog] [--q v1,v2,..] [--qd v1,v2,..] [--tolerance REL]\n"
    "Prints a JSON summary of the URDF model: its joints and bodies, and the physical model's D(q) and\n"
    "H(q, qd) (eq. (1), actuated coordinates first) at q (default 0) and qd (default 0).\n"
    "  --urdf FILE          robot description (required)\n"
    "  --mjcf FILE          MuJoCo plant: check it agrees with the URDF (names, axes, masses, lengths)\n"
    "  --actuated LIST      actuated joints, comma separated (default: all but the last chain joint)\n"
    "  --unactuated LIST    unactuated joints (default: the last chain joint)\n"
    "  --motor KIND         torque (default: u is joint torque) or furuta-catalog (u is the SRV02\n"
    "                       motor voltage; D, H in voltage units)\n"
    "  --q, --qd LIST       configuration / velocity in model order\n"
    "  --tolerance REL      relative tolerance of the URDF/MJCF check (default 0.15)\n"
    "Exit status: 0 ok, 1 file or model error, 2 usage error.\n";

struct UsageError {
  std::string what;
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) throw UsageError{"empty name in list '" + s + "'"};
    out.push_back(item);
  }
  if (out.empty()) throw UsageError{"empty list"};
  return out;
}

std::vector<double> parse_numbers(const std::string& option, const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(v)) {
      throw UsageError{option + ": '" + item + "' is not a number"};
    }
    out.push_back(v);
  }
  return out;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

template <class Vec>
std::string json_vector(const Vec& v) {
  std::ostringstream s;
  s.precision(10);
  s << "[";
  for (int i = 0; i < static_cast<int>(v.size()); ++i) s << (i ? ", " : "") << v[i];
  s << "]";
  return s.str();
}

struct Options {
  std::string urdf, mjcf, motor = "torque";
  std::vector<std::string> actuated, unactuated;
  std::vector<double> q, qd;
  double tolerance = 0.15;
  bool help = false;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      o.help = true;
      continue;
    }
    if (arg.rfind("--", 0) != 0) throw UsageError{"unexpected argument '" + arg + "'"};
    if (i + 1 >= argc) throw UsageError{arg + " needs a value"};
    const std::string value = argv[++i];
    if (arg == "--urdf") o.urdf = value;
    else if (arg == "--mjcf") o.mjcf = value;
    else if (arg == "--actuated") o.actuated = split(value);
    else if (arg == "--unactuated") o.unactuated = split(value);
    else if (arg == "--motor") o.motor = value;
    else if (arg == "--q") o.q = parse_numbers("--q", value);
    else if (arg == "--qd") o.qd = parse_numbers("--qd", value);
    else if (arg == "--tolerance") {
      const std::vector<double> t = parse_numbers("--tolerance", value);
      if (t.size() != 1 || !(t[0] > 0)) throw UsageError{"--tolerance must be one positive number"};
      o.tolerance = t[0];
    } else {
      throw UsageError{"unknown option '" + arg + "'"};
    }
  }
  if (o.help) return o;
  if (o.urdf.empty()) throw UsageError{"--urdf FILE is required"};
  if (o.motor != "torque" && o.motor != "furuta-catalog") {
    throw UsageError{"--motor must be 'torque' or 'furuta-catalog', not '" + o.motor + "'"};
  }
  if (o.actuated.empty() != o.unactuated.empty()) throw UsageError{"give both --actuated and --unactuated, or neither"};
  return o;
}

int run(const Options& o) {
  const peic::RigidBodyChain chain = peic::load_urdf_chain(o.urdf);
  std::vector<std::string> actuated = o.actuated, unactuated = o.unactuated;
  if (actuated.empty()) {
    for (int i = 0; i + 1 < chain.dof(); ++i) actuated.push_back(chain.body(i).joint_name);
    unactuated.push_back(chain.body(chain.dof() - 1).joint_name);
  }
  std::vector<peic::DriveParameters> drives;
  if (o.motor == "furuta-catalog") drives.assign(actuated.size(), peic::furuta_catalog_drive());
  const peic::PhysicalModel model(chain, actuated, unactuated, drives,
                                  chain.robot_name() + (o.motor == "torque" ? "-physical" : "-physical-voltage"));
  const int n = model.dof();
  peic::VecNd q = peic::VecNd::Zero(n), qd = peic::VecNd::Zero(n);
  if (!o.q.empty()) {
    if (static_cast<int>(o.q.size()) != n) {
      throw UsageError{"--q has " + std::to_string(o.q.size()) + " values, the model has " + std::to_string(n) +
                       " joints"};
    }
    for (int i = 0; i < n; ++i) q(i) = o.q[static_cast<size_t>(i)];
  }
  if (!o.qd.empty()) {
    if (static_cast<int>(o.qd.size()) != n) {
      throw UsageError{"--qd has " + std::to_string(o.qd.size()) + " values, the model has " + std::to_string(n) +
                       " joints"};
    }
    for (int i = 0; i < n; ++i) qd(i) = o.qd[static_cast<size_t>(i)];
  }
  bool mjcf_checked = false;
  if (!o.mjcf.empty()) {
    peic::sim::MjModelPtr m = peic::sim::load_mjcf(o.mjcf);
    peic::sim::check_matches_urdf(*m, chain, o.tolerance, o.mjcf);
    mjcf_checked = true;
  }
  peic::MatNd D;
  peic::VecNd H;
  model.mass(q, D);
  model.bias(q, qd, H);

  std::ostringstream out;
  out << "{\n  \"urdf\": " << json_string(o.urdf) << ",\n  \"robot\": " << json_string(chain.robot_name())
      << ",\n  \"chain\": [\n";
  for (int i = 0; i < chain.dof(); ++i) {
    const peic::RigidBody& b = chain.body(i);
    out << "    {\"joint\": " << json_string(b.joint_name) << ", \"link\": " << json_string(b.link_name)
        << ", \"axis\": " << json_vector(b.axis) << ", \"origin\": " << json_vector(b.placement_translation)
        << ", \"mass\": " << b.mass << ", \"com\": " << json_vector(b.com) << ", \"damping\": " << b.damping
        << ", \"range\": [" << (std::isfinite(b.lower) ? std::to_string(b.lower) : "null") << ", "
        << (std::isfinite(b.upper) ? std::to_string(b.upper) : "null") << "]}" << (i + 1 < chain.dof() ? "," : "")
        << "\n";
  }
  std::vector<std::string> quoted_act, quoted_unact;
  for (const auto& s : actuated) quoted_act.push_back(json_string(s));
  for (const auto& s : unactuated) quoted_unact.push_back(json_string(s));
  auto list = [](const std::vector<std::string>& v) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
    return s + "]";
  };
  out << "  ],\n  \"model\": {\"name\": " << json_string(model.name()) << ", \"actuated\": " << list(quoted_act)
      << ", \"unactuated\": " << list(quoted_unact) << ", \"input\": "
      << json_string(o.motor == "torque" ? "torque [N m]" : "motor voltage [V]") << "},\n";
  out << "  \"q\": " << json_vector(q) << ",\n  \"qd\": " << json_vector(qd) << ",\n  \"D\": [";
  for (int i = 0; i < n; ++i) out << (i ? ", " : "") << json_vector(peic::VecNd(D.row(i).transpose()));
  out << "],\n  \"H\": " << json_vector(H);
  if (!o.mjcf.empty()) {
    out << ",\n  \"mjcf\": {\"path\": " << json_string(o.mjcf) << ", \"matches_urdf\": " << (mjcf_checked ? "true" : "false")
        << ", \"tolerance\": " << o.tolerance << "}";
  }
  out << "\n}\n";
  std::cout << out.str();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    if (o.help) {
      std::cout << kUsage;
      return 0;
    }
    return run(o);
  } catch (const UsageError& e) {
    std::cerr << "peic_model_info: " << e.what << " (see --help)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "peic_model_info: " << e.what() << "\n";
    return 1;
  }
}
