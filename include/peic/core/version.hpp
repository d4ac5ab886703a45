#pragma once

namespace peic {
/// The library's version, "MAJOR.MINOR.PATCH".
const char* version() noexcept;
}  // namespace peic
