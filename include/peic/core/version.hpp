// Which peic this is: the library's version and the source revision it was built from.
// Functions, not macros, so that nothing of the build's own definitions leaks into a
// consumer's compilation.
#pragma once

namespace peic {
/// The library's version, "MAJOR.MINOR.PATCH".
const char* version() noexcept;
/// `git describe --always --dirty` of the source tree at build time ("unknown" outside a
/// git checkout), e.g. "dde5221eae50" or "dde5221eae50-dirty".
const char* source_revision() noexcept;
}  // namespace peic
