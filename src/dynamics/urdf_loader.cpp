#include "peic/dynamics/urdf_loader.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <sstream>

namespace peic {
namespace {

// Collects urdfdom's console_bridge messages so they go into the exception text.
class CapturingOutput : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages_.empty()) messages_ += "; ";
      messages_ += text;
    }
  }
  const std::string& messages() const { return messages_; }

 private:
  std::string messages_;
};

class ScopedCapture {
 public:
  ScopedCapture() { console_bridge::useOutputHandler(&out_); }
  ~ScopedCapture() { console_bridge::restorePreviousOutputHandler(); }
  const std::string& messages() const { return out_.messages(); }

 private:
  CapturingOutput out_;
};

struct Transform {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Transform then(const Transform& child) const { return {R * child.R, R * child.p + p}; }
};

Transform to_transform(const urdf::Pose& pose) {
  Transform t;
  const urdf::Rotation& r = pose.rotation;
  t.R = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  t.p = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

std::string joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

// Mass properties in some body frame.
struct MassProps {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about com

  void merge(const MassProps& o) {
    const double M = mass + o.mass;
    if (M <= 0.0) return;
    const Eigen::Vector3d c = (mass * com + o.mass * o.com) / M;
    auto shifted = [&c](const MassProps& p) {
      const Eigen::Vector3d d = p.com - c;
      return Eigen::Matrix3d(p.inertia + p.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
    };
    inertia = shifted(*this) + shifted(o);
    com = c;
    mass = M;
  }
};

class ChainBuilder {
 public:
  ChainBuilder(const urdf::ModelInterface& model, const std::string& source) : model_(model), source_(source) {}

  RigidBodyChain build() {
    RigidBodyChain chain;
    chain.set_source(source_);
    chain.set_robot_name(model_.getName());
    urdf::LinkConstSharedPtr link = model_.getRoot();
    if (!link) fail("no root link");
    // The root link is static: fixed descendants are merged into it and ignored.
    MassProps ignored;
    urdf::JointConstSharedPtr next = collect(link, Transform{}, ignored, /*moving=*/false);
    Transform placement_prefix = next_prefix_;
    while (next) {
      check_joint_type(*next);
      RigidBody body;
      body.joint_name = next->name;
      body.type = next->type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
      body.link_name = next->child_link_name;
      check_finite_pose(next->parent_to_joint_origin_transform, "joint '" + next->name + "' <origin>");
      const Transform place = placement_prefix.then(to_transform(next->parent_to_joint_origin_transform));
      body.placement_rotation = place.R;
      body.placement_translation = place.p;
      const Eigen::Vector3d axis(next->axis.x, next->axis.y, next->axis.z);
      if (!axis.allFinite()) fail("joint '" + next->name + "' has a non-finite <axis> (NaN or Inf)");
      if (axis.norm() < 1e-9) fail("joint '" + next->name + "' has a zero axis");
      body.axis = axis.normalized();
      if (next->dynamics) {
        body.damping = next->dynamics->damping;
        body.friction = next->dynamics->friction;
        if (!std::isfinite(body.damping) || !std::isfinite(body.friction))
          fail("joint '" + next->name + "' has a non-finite <dynamics> damping or friction");
      }
      if ((next->type == urdf::Joint::REVOLUTE || next->type == urdf::Joint::PRISMATIC) && next->limits) {
        body.lower = next->limits->lower;
        body.upper = next->limits->upper;
        if (std::isnan(body.lower) || std::isnan(body.upper) || body.lower > body.upper)
          fail("joint '" + next->name + "' has <limit> lower > upper or NaN (expected lower <= upper)");
      }
      urdf::LinkConstSharedPtr child = model_.getLink(next->child_link_name);
      if (!child) fail("joint '" + next->name + "' has no child link '" + next->child_link_name + "'");
      MassProps props;
      urdf::JointConstSharedPtr after = collect(child, Transform{}, props, /*moving=*/true);
      if (props.mass <= 0.0) {
        fail("the body moved by joint '" + next->name + "' has no mass (link '" + child->name + "')");
      }
      body.mass = props.mass;
      body.com = props.com;
      body.inertia_com = props.inertia;
      if (!body.placement_rotation.allFinite() || !body.placement_translation.allFinite() || !body.com.allFinite() ||
          !body.inertia_com.allFinite() || !std::isfinite(body.mass))
        fail("the body moved by joint '" + next->name + "' gets non-finite placement or mass properties "
             "(numbers too large?)");
      chain.add_body(body);
      placement_prefix = next_prefix_;
      next = after;
    }
    if (chain.dof() == 0)
      fail("no movable (revolute/continuous/prismatic) joint below the root link '" + link->name + "'");
    return chain;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw FileError(source_, what); }

  void check_finite_pose(const urdf::Pose& pose, const std::string& what) const {
    const urdf::Vector3& p = pose.position;
    const urdf::Rotation& r = pose.rotation;
    const double v[] = {p.x, p.y, p.z, r.x, r.y, r.z, r.w};
    for (double x : v)
      if (!std::isfinite(x)) fail(what + " has a non-finite xyz or rpy (NaN or Inf)");
  }

  void check_joint_type(const urdf::Joint& j) const {
    if (j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS || j.type == urdf::Joint::PRISMATIC) return;
    fail("joint '" + j.name + "' has type '" + joint_type_name(j.type) +
         "': not supported (peic models revolute, continuous and prismatic joints only)");
  }

  MassProps link_props(const urdf::Link& link) const {
    MassProps p;
    if (!link.inertial) fail("link '" + link.name + "' moves but has no <inertial>");
    const urdf::Inertial& in = *link.inertial;
    check_finite_pose(in.origin, "link '" + link.name + "' <inertial><origin>");
    if (!std::isfinite(in.mass)) fail("link '" + link.name + "' has a non-finite mass");
    if (!(in.mass > 0.0)) {
      fail("link '" + link.name + "' has mass " + std::to_string(in.mass) + ": the mass must be positive");
    }
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    if (!I.allFinite()) fail("link '" + link.name + "' has a non-finite <inertia> entry (NaN or Inf)");
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
    const Eigen::Vector3d ev = eig.eigenvalues();
    if (!(ev.minCoeff() > 0.0)) {
      fail("link '" + link.name + "' has an inertia tensor that is not positive definite (smallest eigenvalue " +
           std::to_string(ev.minCoeff()) + ")");
    }
    if (ev(0) + ev(1) < ev(2) * (1.0 - 1e-9)) {
      fail("link '" + link.name + "' has principal inertias violating the triangle inequality: not a rigid body");
    }
    const Transform t = to_transform(in.origin);
    p.mass = in.mass;
    p.com = t.p;
    p.inertia = t.R * I * t.R.transpose();
    return p;
  }

  // Merges link and its fixed-joint descendants (expressed in link's frame via
  // to_body) into props; returns the single movable child joint (or null) and
  // stores the fixed transform from the body frame to that joint's parent link
  // in next_prefix_.
  urdf::JointConstSharedPtr collect(const urdf::LinkConstSharedPtr& link, const Transform& to_body,
                                    MassProps& props, bool moving) {
    if (moving) {
      MassProps p = link_props(*link);
      p.com = to_body.R * p.com + to_body.p;
      p.inertia = to_body.R * p.inertia * to_body.R.transpose();
      props.merge(p);
    }
    urdf::JointConstSharedPtr movable;
    Transform movable_prefix;
    for (const urdf::JointSharedPtr& j : link->child_joints) {
      if (j->type == urdf::Joint::FIXED) {
        urdf::LinkConstSharedPtr child = model_.getLink(j->child_link_name);
        if (!child) fail("joint '" + j->name + "' has no child link '" + j->child_link_name + "'");
        check_finite_pose(j->parent_to_joint_origin_transform, "joint '" + j->name + "' <origin>");
        const Transform child_to_body = to_body.then(to_transform(j->parent_to_joint_origin_transform));
        urdf::JointConstSharedPtr sub = collect(child, child_to_body, props, moving);
        if (sub) {
          if (movable) non_serial(link->name, movable->name, sub->name);
          movable = sub;
          movable_prefix = next_prefix_;
        }
      } else {
        if (movable) non_serial(link->name, movable->name, j->name);
        movable = j;
        movable_prefix = to_body;
      }
    }
    next_prefix_ = movable_prefix;
    return movable;
  }

  [[noreturn]] void non_serial(const std::string& link, const std::string& a, const std::string& b) const {
    fail("not a serial chain: the body containing link '" + link + "' has two movable child joints, '" + a +
         "' and '" + b + "' (peic supports serial chains only)");
  }

  const urdf::ModelInterface& model_;
  std::string source_;
  Transform next_prefix_;
};

// Text that urdfdom 3.0 / TinyXML 2.6 cannot take safely, found by fuzzing
// (test/fuzz/regressions/urdf/); checked before they see it. Returns "" or the problem.
//  - '%' outside comments: urdfdom quotes attribute text in messages it passes to
//    console_bridge as a printf format ("1.%n" writes through a garbage pointer);
//    '%' has no use in URDF names or numbers.
//  - malformed UTF-8: TinyXML skips a multi-byte sequence by its lead byte's length,
//    past the end of the buffer for a truncated one (heap overflow); a NUL byte ends
//    its input early.
std::string unsafe_text(const std::string& xml) {
  const std::size_t n = xml.size();
  auto at = [&xml](std::size_t i, const std::string& what) {
    const auto line = 1 + std::count(xml.begin(), xml.begin() + static_cast<std::ptrdiff_t>(i), '\n');
    return "line " + std::to_string(line) + ": " + what;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(xml[i]);
    if (c == 0) return at(i, "NUL byte in the text (not a text file?)");
    if (c < 0x80) continue;
    const std::size_t follow = (c >= 0xC2 && c <= 0xDF) ? 1 : (c >= 0xE0 && c <= 0xEF) ? 2 : (c >= 0xF0 && c <= 0xF4) ? 3 : 0;
    bool ok = follow > 0 && follow < n - i;
    for (std::size_t k = 1; ok && k <= follow; ++k) ok = (static_cast<unsigned char>(xml[i + k]) & 0xC0) == 0x80;
    if (!ok) return at(i, "malformed UTF-8 (save the file as UTF-8 text)");
    i += follow;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (xml.compare(i, 4, "<!--") == 0) {  // '%' is fine in comments
      const std::size_t end = xml.find("-->", i + 4);
      if (end == std::string::npos) break;
      i = end + 2;
    } else if (xml[i] == '%') {
      return at(i, "'%' outside a comment (not valid in URDF names or numbers; remove it)");
    }
  }
  return "";
}

}  // namespace

RigidBodyChain parse_urdf_chain(const std::string& urdf_xml, const std::string& source_name) {
  const std::string unsafe = unsafe_text(urdf_xml);
  if (!unsafe.empty()) throw FileError(source_name, unsafe);
  urdf::ModelInterfaceSharedPtr model;
  std::string messages;
  {
    ScopedCapture capture;
    model = urdf::parseURDF(urdf_xml);
    messages = capture.messages();
  }
  if (!model) {
    throw FileError(source_name, "malformed URDF (not valid XML or not a valid <robot>)" +
                                     (messages.empty() ? std::string() : ": " + messages));
  }
  return ChainBuilder(*model, source_name).build();
}

RigidBodyChain load_urdf_chain(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open the URDF file (missing or unreadable)");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_urdf_chain(text.str(), path);
}

}  // namespace peic
