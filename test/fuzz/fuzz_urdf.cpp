// libFuzzer target: the URDF loading wrapper (peic::parse_urdf_chain, urdfdom underneath).
// A chain that loads must hold finite numbers only (joint limits may be infinite).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "peic/core/error.hpp"
#include "peic/dynamics/urdf_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const peic::RigidBodyChain chain =
        peic::parse_urdf_chain(std::string(reinterpret_cast<const char*>(data), size), "fuzz.urdf");
    for (int i = 0; i < chain.dof(); ++i) {
      const peic::RigidBody& b = chain.body(i);
      const bool finite = b.placement_rotation.allFinite() && b.placement_translation.allFinite() &&
                          b.axis.allFinite() && b.com.allFinite() && b.inertia_com.allFinite() &&
                          std::isfinite(b.mass) && b.mass > 0 && std::isfinite(b.damping) &&
                          std::isfinite(b.friction) && !std::isnan(b.lower) && !std::isnan(b.upper);
      if (!finite) __builtin_trap();
    }
  } catch (const peic::Error&) {
  }
  return 0;
}
