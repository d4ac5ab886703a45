#include "peic/core/version.hpp"

namespace peic {
const char* version() noexcept { return PEIC_VERSION; }
}  // namespace peic
