#include "peic/sim/mjcf_model.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "peic/core/error.hpp"

namespace peic::sim {
namespace {

std::string format(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

// MuJoCo value a against the URDF (reference) value b: relative to b, with an
// absolute floor of 1e-6 for near-zero lengths; a 1e-12 slack absorbs rounding.
bool close(double a, double b, double rel_tol) {
  return std::abs(a - b) <= std::max(rel_tol * std::abs(b) * (1.0 + 1e-12), 1e-6);
}

std::string pct(double a, double b) { return b != 0 ? format(100.0 * (a - b) / std::abs(b)) + " %" : "n/a"; }

// mjData's main allocations: the stack (<size nstack=...>, default ~10 MB for peic's
// robots) and the buffer. A file can ask for any size; refuse absurd ones before
// MuJoCo tries (a failed allocation inside mj_makeData ends the process).
constexpr double kMaxDataBytes = 1024.0 * 1024.0 * 1024.0;
double data_bytes(const mjModel& m) {
  return static_cast<double>(m.nstack) * sizeof(mjtNum) + static_cast<double>(m.nbuffer);
}
std::string data_size_problem(const mjModel& m) {
  if (m.nstack >= 0 && m.nbuffer >= 0 && data_bytes(m) <= kMaxDataBytes) return "";
  return "the model asks for " + format(data_bytes(m) / 1048576.0) + " MB of simulation memory (<size nstack=\"" +
         std::to_string(m.nstack) + "\">); peic allows at most 1024 MB: lower or remove <size nstack> / memory";
}

// MuJoCo 2.2 sizes mjData from <size nstack / njmax / nconmax / nuserdata ...>, and
// its compiler already makes an mjData while loading: an absurd value (found by
// fuzzing: nstack="2000000000", 16 GB) fails inside MuJoCo, which ends the process.
// So the <size> attributes are checked in the text first (njmax is quadratic in
// mjData: efc_AR is njmax x njmax). Returns "" or the problem.
std::string size_element_problem(const std::string& xml) {
  for (std::size_t pos = xml.find("<size"); pos != std::string::npos; pos = xml.find("<size", pos + 5)) {
    const std::size_t end = std::min(xml.find('>', pos), xml.size());
    for (std::size_t eq = xml.find('=', pos); eq < end; eq = xml.find('=', eq + 1)) {
      std::size_t b = eq;
      while (b > pos && (std::isalnum(static_cast<unsigned char>(xml[b - 1])) || xml[b - 1] == '_')) --b;
      const std::string name = xml.substr(b, eq - b);
      std::size_t q = eq + 1;
      while (q < end && (xml[q] == '"' || xml[q] == '\'' || std::isspace(static_cast<unsigned char>(xml[q])))) ++q;
      const double v = std::strtod(xml.c_str() + q, nullptr);
      const double limit = name == "nstack" ? kMaxDataBytes / sizeof(mjtNum) : name == "njmax" ? 1e4 : 1e6;
      if (!(std::abs(v) <= limit))
        return "<size " + name + "=...> is " + format(v) + ", more than peic allows (" + format(limit) +
               "): lower it (MuJoCo would allocate gigabytes)";
    }
  }
  return "";
}

}  // namespace

MjModelPtr load_mjcf(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open the MuJoCo model file (missing or unreadable)");
  {
    std::ostringstream text;
    text << in.rdbuf();
    const std::string too_big = size_element_problem(text.str());
    if (!too_big.empty()) throw FileError(path, too_big);
  }
  char error[1024] = "";
  MjModelPtr m(mj_loadXML(path.c_str(), nullptr, error, sizeof(error)));
  if (!m) {
    throw FileError(path, std::string("MuJoCo cannot load the model: ") + (error[0] ? error : "unknown error"));
  }
  const std::string too_big = data_size_problem(*m);
  if (!too_big.empty()) throw FileError(path, too_big);
  return m;
}

MjDataPtr make_data(const mjModel& m) {
  const std::string too_big = data_size_problem(m);
  if (!too_big.empty()) throw Error("MuJoCo: " + too_big);
  MjDataPtr d(mj_makeData(&m));
  if (!d) throw Error("MuJoCo could not allocate mjData");
  return d;
}

int joint_index(const mjModel& m, const std::string& name) {
  const int id = mj_name2id(&m, mjOBJ_JOINT, name.c_str());
  if (id >= 0) return id;
  std::string names;
  for (int j = 0; j < m.njnt; ++j) {
    names += (names.empty() ? "" : ", ") + std::string(mj_id2name(&m, mjOBJ_JOINT, j) ? mj_id2name(&m, mjOBJ_JOINT, j) : "?");
  }
  throw Error("joint '" + name + "' not found in the MuJoCo model (its joints: " + names + ")");
}

std::vector<std::string> compare_with_urdf(const mjModel& m, const RigidBodyChain& chain, double rel_tol) {
  std::vector<std::string> problems;
  const int n = chain.dof();
  if (m.njnt != n) {
    problems.push_back("MuJoCo model has " + std::to_string(m.njnt) + " joints, the URDF chain " + std::to_string(n));
    return problems;
  }
  for (int j = 0; j < n; ++j) {
    const char* name = mj_id2name(&m, mjOBJ_JOINT, j);
    const std::string mj_name = name ? name : "";
    if (mj_name != chain.body(j).joint_name) {
      problems.push_back("joint " + std::to_string(j) + " is '" + mj_name + "' in MuJoCo but '" +
                         chain.body(j).joint_name + "' in the URDF");
    }
    const bool prismatic = chain.body(j).type == JointType::kPrismatic;
    if (m.jnt_type[j] != (prismatic ? mjJNT_SLIDE : mjJNT_HINGE))
      problems.push_back("joint '" + mj_name + "' is not a " + (prismatic ? "slide (the URDF joint is prismatic)"
                                                                          : "hinge (the URDF joint is revolute)"));
    if (j > 0 && m.body_parentid[m.jnt_bodyid[j]] != m.jnt_bodyid[j - 1]) {
      problems.push_back("joint '" + mj_name + "' is not on the body below the previous joint's body");
    }
  }
  if (!problems.empty()) return problems;

  // Kinematics at q = 0 on both sides.
  MjDataPtr d = make_data(m);
  for (int i = 0; i < m.nq; ++i) d->qpos[i] = 0.0;
  mj_kinematics(&m, d.get());
  mj_comPos(&m, d.get());
  VecNd q0 = VecNd::Zero(n);
  ChainPoses<double> X;
  chain.poses(q0, X);

  // Mass and COM of each moving body: MuJoCo bodies without a joint belong to their nearest jointed ancestor.
  std::vector<double> mj_mass(static_cast<size_t>(n), 0.0);
  std::vector<Eigen::Vector3d> mj_moment(static_cast<size_t>(n), Eigen::Vector3d::Zero());
  for (int b = 1; b < m.nbody; ++b) {
    int a = b;
    while (a > 0 && m.body_jntnum[a] == 0) a = m.body_parentid[a];
    if (a == 0) continue;  // static body
    const int j = m.body_jntadr[a];
    mj_mass[static_cast<size_t>(j)] += m.body_mass[b];
    mj_moment[static_cast<size_t>(j)] += m.body_mass[b] * Eigen::Vector3d(d->xipos + 3 * b);
  }

  for (int j = 0; j < n; ++j) {
    const RigidBody& body = chain.body(j);
    const std::string& name = body.joint_name;
    const Eigen::Vector3d mj_axis(d->xaxis + 3 * j);
    const Eigen::Vector3d urdf_axis = X.rotation[j] * body.axis;
    const double angle = std::atan2(mj_axis.cross(urdf_axis).norm(), mj_axis.dot(urdf_axis));
    if (angle > 1e-6) {
      problems.push_back("joint '" + name + "': axis differs by " + format(angle) + " rad (MuJoCo [" +
                         format(mj_axis.x()) + " " + format(mj_axis.y()) + " " + format(mj_axis.z()) + "], URDF [" +
                         format(urdf_axis.x()) + " " + format(urdf_axis.y()) + " " + format(urdf_axis.z()) + "])");
    }
    const double mm = mj_mass[static_cast<size_t>(j)];
    if (!close(mm, body.mass, rel_tol)) {
      problems.push_back("joint '" + name + "': moved mass " + format(mm) + " kg in MuJoCo vs " + format(body.mass) +
                         " kg in the URDF (" + pct(mm, body.mass) + ", tolerance " + format(100 * rel_tol) + " %)");
    }
    const Eigen::Vector3d mj_anchor(d->xanchor + 3 * j);
    if (j > 0) {
      const double mj_len = (mj_anchor - Eigen::Vector3d(d->xanchor + 3 * (j - 1))).norm();
      const double urdf_len = (X.origin[j] - X.origin[j - 1]).norm();
      if (!close(mj_len, urdf_len, rel_tol)) {
        problems.push_back("distance from joint '" + chain.body(j - 1).joint_name + "' to '" + name + "': " +
                           format(mj_len) + " m in MuJoCo vs " + format(urdf_len) + " m in the URDF (" +
                           pct(mj_len, urdf_len) + ")");
      }
    }
    if (mm > 0) {
      const Eigen::Vector3d mj_com = mj_moment[static_cast<size_t>(j)] / mm;
      const double mj_lc = (mj_com - mj_anchor).norm();
      const double urdf_lc = (X.origin[j] + X.rotation[j] * body.com - X.origin[j]).norm();
      if (!close(mj_lc, urdf_lc, rel_tol)) {
        problems.push_back("joint '" + name + "': joint-to-COM distance " + format(mj_lc) + " m in MuJoCo vs " +
                           format(urdf_lc) + " m in the URDF (" + pct(mj_lc, urdf_lc) + ")");
      }
    }
  }
  return problems;
}

void check_matches_urdf(const mjModel& m, const RigidBodyChain& chain, double rel_tol, const std::string& mjcf_path) {
  const std::vector<std::string> problems = compare_with_urdf(m, chain, rel_tol);
  if (problems.empty()) return;
  std::string text = "does not match the URDF '" + chain.source() + "': ";
  for (size_t i = 0; i < problems.size(); ++i) text += (i ? "; " : "") + problems[i];
  throw FileError(mjcf_path, text);
}

}  // namespace peic::sim
