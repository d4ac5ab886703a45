// peic_model_info: prints a JSON summary of a robot model (joints, masses,
// D and H at q) and, with --mjcf, checks that the MuJoCo plant agrees with
// the URDF. Exit codes: 0 ok, 1 file/model error, 2 usage error.
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/summary_json.hpp"
#include "peic/core/error.hpp"
#include "peic/dynamics/nominal_models.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "peic/dynamics/urdf_loader.hpp"
#include "peic/sim/mjcf_model.hpp"

namespace {

using peic::cli::json_vector;

constexpr const char* kUsage =
    "usage: peic_model_info --urdf FILE [--mjcf FILE] [--actuated a,b --unactuated c]\n"
    "                       [--motor torque|furuta-catalog] [--q v1,v2,..] [--qd v1,v2,..] [--tolerance REL]\n"
    "       peic_model_info --robot ROBOT.yaml [--q ..] [--qd ..] [--tolerance REL]\n"
    "Prints a JSON summary of the URDF model: its joints and bodies, and the physical model's D(q) and\n"
    "H(q, qd) (eq. (1), actuated coordinates first) at q (default 0) and qd (default 0). With a robot\n"
    "file: its joints, drives and coordinate map (q in model coordinates), its MJCF checked against\n"
    "the URDF, and D, H of each of its nominal models at the same state.";
constexpr const char* kFooter = "Exit status: 0 ok, 1 file or model error, 2 usage error.";

struct UsageError {
  std::string what;
};

struct Options {
  std::string urdf, mjcf, robot, motor = "torque", actuated, unactuated, q, qd;
  double tolerance = 0.15;
};


int run(Options o) {
  peic::RobotDescription robot;
  if (!o.robot.empty()) {  // a robot file: its URDF, MJCF, joints, drives and map
    robot = peic::load_robot_file(o.robot);
    o.urdf = robot.urdf;
    if (o.mjcf.empty()) o.mjcf = robot.mjcf;
  }
  const peic::RigidBodyChain chain = peic::load_urdf_chain(o.urdf);
  std::vector<std::string> actuated, unactuated;
  if (!o.robot.empty()) {
    actuated.assign(robot.joints.begin(), robot.joints.begin() + robot.num_actuated);
    unactuated.assign(robot.joints.begin() + robot.num_actuated, robot.joints.end());
  } else if (!o.actuated.empty()) {
    actuated = peic::cli::split_names(o.actuated);
    unactuated = peic::cli::split_names(o.unactuated);
  }
  if (actuated.empty()) {
    for (int i = 0; i + 1 < chain.dof(); ++i) actuated.push_back(chain.body(i).joint_name);
    unactuated.push_back(chain.body(chain.dof() - 1).joint_name);
  }
  std::vector<peic::DriveParameters> drives = robot.drives;
  if (o.motor == "furuta-catalog") drives.assign(actuated.size(), peic::furuta_catalog_drive());
  const bool voltage = !drives.empty() && drives.front().gain != 1.0;
  const peic::PhysicalModel model(chain, actuated, unactuated, drives,
                                  chain.robot_name() + (voltage ? "-physical-voltage" : "-physical"),
                                  robot.joint_from_model);
  const int n = model.dof();
  peic::VecNd q = peic::VecNd::Zero(n), qd = peic::VecNd::Zero(n);
  auto values = [n](const std::string& option, const std::string& list, peic::VecNd& out) {
    if (list.empty()) return;
    const std::vector<double> v = peic::cli::split_numbers(list);
    if (static_cast<int>(v.size()) != n)
      throw UsageError{option + " has " + std::to_string(v.size()) + " values, the model has " + std::to_string(n) +
                       " joints"};
    for (int i = 0; i < n; ++i) out(i) = v[static_cast<size_t>(i)];
  };
  values("--q", o.q, q);
  values("--qd", o.qd, qd);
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

  using peic::cli::Json;
  Json out;
  out["urdf"] = o.urdf;
  out["robot"] = chain.robot_name();
  Json bodies = Json::array();
  for (int i = 0; i < chain.dof(); ++i) {
    const peic::RigidBody& b = chain.body(i);
    bodies.push_back({{"joint", b.joint_name},
                      {"type", b.type == peic::JointType::kPrismatic ? "prismatic" : "revolute"},
                      {"link", b.link_name},
                      {"axis", json_vector(b.axis)},
                      {"origin", json_vector(b.placement_translation)},
                      {"mass", b.mass},
                      {"com", json_vector(b.com)},
                      {"damping", b.damping},
                      {"range", {b.lower, b.upper}}});  // an unlimited end (infinite) is null
  }
  out["chain"] = bodies;
  out["model"] = {{"name", model.name()},
                  {"actuated", actuated},
                  {"unactuated", unactuated},
                  {"input", voltage ? "motor voltage [V]" : "torque [N m] (force [N] on a prismatic joint)"}};
  if (!o.robot.empty()) {
    out["robot_file"] = o.robot;
    Json J = Json::array();
    for (int i = 0; i < n; ++i) J.push_back(json_vector(peic::VecNd(robot.joint_from_model.row(i).transpose())));
    out["model"]["joint_from_model"] = J;
    out["model"]["input_limits"] = robot.input_limits;
    Json nominal = Json::object();
    for (const auto& kv : robot.nominal_models) {
      const auto nm = peic::make_nominal_model(kv.first, robot);
      peic::MatNd Dn;
      peic::VecNd Hn;
      nm->mass(q, Dn);
      nm->bias(q, qd, Hn);
      Json rows = Json::array();
      for (int i = 0; i < n; ++i) rows.push_back(json_vector(peic::VecNd(Dn.row(i).transpose())));
      nominal[kv.first] = {{"name", nm->name()}, {"D", rows}, {"H", json_vector(Hn)}};
    }
    out["nominal_models"] = nominal;
  }
  out["q"] = json_vector(q);
  out["qd"] = json_vector(qd);
  Json d = Json::array();
  for (int i = 0; i < n; ++i) d.push_back(json_vector(peic::VecNd(D.row(i).transpose())));
  out["D"] = d;
  out["H"] = json_vector(H);
  if (!o.mjcf.empty()) out["mjcf"] = {{"path", o.mjcf}, {"matches_urdf", mjcf_checked}, {"tolerance", o.tolerance}};
  std::cout << out.dump(2, ' ', false, Json::error_handler_t::replace) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_model_info", kUsage, kFooter);
  Options o;
  CLI::Option* urdf = app.add_option("--urdf", o.urdf, "robot description (or --robot)")->option_text("FILE");
  CLI::Option* robot = app.add_option("--robot", o.robot, "a robot file (docs/new-robot.md) instead of --urdf")
                           ->option_text("FILE");
  urdf->excludes(robot);
  app.add_option("--mjcf", o.mjcf, "MuJoCo plant: check it agrees with the URDF (names, axes, masses, lengths)")
      ->option_text("FILE");
  CLI::Option* act = app.add_option("--actuated", o.actuated,
                                    "actuated joints, comma separated (default: all but the last chain joint)")
                         ->option_text("LIST")
                         ->check(peic::cli::name_list());
  CLI::Option* unact = app.add_option("--unactuated", o.unactuated, "unactuated joints (default: the last chain joint)")
                           ->option_text("LIST")
                           ->check(peic::cli::name_list());
  act->needs(unact);
  unact->needs(act);
  act->excludes(robot);
  CLI::Option* motor = app.add_option("--motor", o.motor,
                 "torque (default: u is joint torque) or furuta-catalog (u is the SRV02\n"
                 "motor voltage; D, H in voltage units)")
      ->option_text("KIND")
      ->check(peic::cli::one_of({"torque", "furuta-catalog"}));
  motor->excludes(robot);
  app.add_option("--q", o.q, "configuration in model order")->option_text("LIST")->check(peic::cli::number_list());
  app.add_option("--qd", o.qd, "velocity in model order")->option_text("LIST")->check(peic::cli::number_list());
  app.add_option("--tolerance", o.tolerance, "relative tolerance of the URDF/MJCF check (default 0.15)")
      ->option_text("REL")
      ->check(peic::cli::positive());
  app.parse_or_exit(argc, argv);
  try {
    if (o.urdf.empty() && o.robot.empty()) throw UsageError{"give --urdf FILE or --robot FILE"};
    return run(o);
  } catch (const UsageError& e) {
    app.fail(e.what);
  } catch (const std::exception& e) {
    std::cerr << "peic_model_info: " << e.what() << "\n";
    return 1;
  }
}
