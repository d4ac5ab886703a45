// Heap-allocation counter for tests and benchmarks. Linking alloc_counter.cpp
// into an executable interposes malloc, calloc, realloc and the aligned
// allocations for the whole process (glibc's __libc_* underneath), so Eigen's,
// libstdc++'s (operator new), Ceres' and liblcm's allocations are all seen.
// Counting is always on: one relaxed atomic increment and one thread-local
// increment per allocation. Not available under AddressSanitizer, which owns
// malloc: then available() is false and the counts stay 0.
#pragma once

#include <cstdint>

namespace peic::alloc_counter {

/// True when the interposed malloc family is in effect (false under ASan).
bool available() noexcept;
/// Allocations by every thread since the process started.
std::uint64_t process_count() noexcept;
/// Allocations by the calling thread since it started.
std::uint64_t thread_count() noexcept;

}  // namespace peic::alloc_counter
