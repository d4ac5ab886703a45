#include "peic/sim/mujoco_version.hpp"

#include <mujoco/mujoco.h>

namespace peic::sim {
const char* mujoco_version() noexcept { return mj_versionString(); }
}  // namespace peic::sim
