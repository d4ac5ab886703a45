// Heap-allocation counter for the benchmarks: bench/alloc_counter.cpp interposes
// malloc/calloc/realloc/aligned allocations for the whole peic_bench process (glibc's
// __libc_* underneath), so Eigen's, libstdc++'s (operator new) and Ceres' allocations are
// all seen. Counting is always on (one relaxed atomic increment per allocation).
#pragma once

#include <cstdint>

namespace peic::bench {

/// Allocations (malloc, calloc, realloc, memalign family) since the process started.
std::uint64_t allocation_count() noexcept;

}  // namespace peic::bench
