// Loading MuJoCo models (MJCF, or URDF through MuJoCo's importer) with RAII
// handles, joint look-up by name, and the check that an MJCF plant and the
// URDF chain of the same robot agree (names, axes, masses, lengths).
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

#include "peic/dynamics/rigid_body.hpp"

namespace peic::sim {

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

/// Loads an MJCF (or URDF) file. Throws peic::FileError with MuJoCo's error text.
MjModelPtr load_mjcf(const std::string& path);

/// Allocates an mjData for m. Throws peic::Error if MuJoCo cannot.
MjDataPtr make_data(const mjModel& m);

/// Index of the joint called name. Throws peic::Error naming the joint and listing the model's joints.
int joint_index(const mjModel& m, const std::string& name);

/// Problems found comparing the MuJoCo model with the URDF chain (empty = they agree):
/// the joints must be the chain's joints with the same names, in the same order, of the same type
/// (hinge: revolute, slide: prismatic) and with the same
/// world axes at q = 0 (within 1e-6 rad); the masses of the bodies each joint moves, the distances
/// between consecutive joint anchors and from each joint to its body's COM must agree within the
/// tolerance rel_tol relative to the URDF value (with a 1e-6 absolute floor for near-zero lengths).
std::vector<std::string> compare_with_urdf(const mjModel& m, const RigidBodyChain& chain, double rel_tol = 0.15);

/// Throws peic::FileError(mjcf_path, "does not match <urdf>: ...") listing every problem.
void check_matches_urdf(const mjModel& m, const RigidBodyChain& chain, double rel_tol, const std::string& mjcf_path);

}  // namespace peic::sim
