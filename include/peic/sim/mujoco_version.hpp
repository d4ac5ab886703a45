#pragma once

namespace peic::sim {
/// MuJoCo's version string as the linked library reports it.
const char* mujoco_version() noexcept;
}  // namespace peic::sim
