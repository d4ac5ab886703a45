// Paths of the robot models and small helpers shared by the dynamics tests.
#pragma once

#include <random>
#include <string>

#include "peic/core/types.hpp"
#include "peic/dynamics/rigid_body.hpp"

namespace peic::test {

inline std::string model_path(const std::string& relative) { return std::string(PEIC_SOURCE_DIR) + "/models/" + relative; }
inline std::string furuta_urdf() { return model_path("furuta/furuta.urdf"); }
inline std::string furuta_mjcf() { return model_path("furuta/furuta.xml"); }
inline std::string leg_urdf() { return model_path("leg/leg.urdf"); }
inline std::string leg_mjcf() { return model_path("leg/leg.xml"); }
/// Robots that no source file names (test/data/robots/).
inline std::string robot_data(const std::string& relative) {
  return std::string(PEIC_SOURCE_DIR) + "/test/data/robots/" + relative;
}
inline std::string cartpole_urdf() { return robot_data("cartpole/cartpole.urdf"); }
/// Planar two-link arm, actuated shoulder, unactuated elbow, gravity in the plane.
inline std::string pendubot_urdf() { return robot_data("pendubot/pendubot.urdf"); }
/// Revolute and prismatic joints on tilted axes in rotated frames, full inertia tensors.
inline std::string mixed_chain_urdf() { return robot_data("mixed_chain.urdf"); }

/// Random configuration inside the chain's joint ranges (finite part), random velocities in [-vmax, vmax].
inline void random_state(const RigidBodyChain& chain, std::mt19937& rng, VecNd& q, VecNd& qd, double vmax = 5.0) {
  const int n = chain.dof();
  q.resize(n);
  qd.resize(n);
  for (int i = 0; i < n; ++i) {
    const double lo = std::isfinite(chain.body(i).lower) ? chain.body(i).lower : -3.14159;
    const double hi = std::isfinite(chain.body(i).upper) ? chain.body(i).upper : 3.14159;
    q(i) = std::uniform_real_distribution<double>(lo, hi)(rng);
    qd(i) = std::uniform_real_distribution<double>(-vmax, vmax)(rng);
  }
}

/// A random state (random_state) with the chain's D(q) and H(q, qd) there.
struct ChainSample {
  VecNd q, qd;
  MatNd D;
  VecNd H;
};
inline ChainSample sample_dynamics(const RigidBodyChain& chain, std::mt19937& rng) {
  ChainSample s;
  random_state(chain, rng, s.q, s.qd);
  chain.massT(s.q, s.D);
  chain.biasT(s.q, s.qd, s.H);
  return s;
}

}  // namespace peic::test
