// See alloc_counter.hpp. Defining malloc & co. in the executable interposes them for every
// shared library of the process (ELF symbol interposition); glibc exports the real
// implementations as __libc_malloc etc. free() is not replaced (glibc's free releases
// what __libc_* returned).
#include "alloc_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}

namespace {
std::atomic<std::uint64_t> g_allocs{0};
inline void count() noexcept { g_allocs.fetch_add(1, std::memory_order_relaxed); }
}  // namespace

namespace peic::bench {
std::uint64_t allocation_count() noexcept { return g_allocs.load(std::memory_order_relaxed); }
}  // namespace peic::bench

extern "C" {

void* malloc(std::size_t size) {
  count();
  return __libc_malloc(size);
}

void* calloc(std::size_t n, std::size_t size) {
  count();
  return __libc_calloc(n, size);
}

void* realloc(void* p, std::size_t size) {
  count();
  return __libc_realloc(p, size);
}

void* memalign(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}

void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  count();
  void* p = __libc_memalign(alignment, size);
  if (!p && size) return ENOMEM;
  *out = p;
  return 0;
}

}  // extern "C"
