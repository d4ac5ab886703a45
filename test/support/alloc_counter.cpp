// See alloc_counter.hpp. Defining malloc & co. in the executable interposes them for every
// shared library of the process (ELF symbol interposition); glibc exports the real
// implementations as __libc_malloc etc. free() is not replaced (glibc's free releases
// what __libc_* returned).
#include "alloc_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define PEIC_ALLOC_COUNTER 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define PEIC_ALLOC_COUNTER 0
#endif
#endif
#ifndef PEIC_ALLOC_COUNTER
#define PEIC_ALLOC_COUNTER 1
#endif

namespace {
std::atomic<std::uint64_t> g_allocs{0};
thread_local std::uint64_t t_allocs = 0;  // initial-exec TLS in the executable: no allocation on access
[[maybe_unused]] inline void count() noexcept {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  ++t_allocs;
}
}  // namespace

namespace peic::alloc_counter {
bool available() noexcept { return PEIC_ALLOC_COUNTER != 0; }
std::uint64_t process_count() noexcept { return g_allocs.load(std::memory_order_relaxed); }
std::uint64_t thread_count() noexcept { return t_allocs; }
}  // namespace peic::alloc_counter

#if PEIC_ALLOC_COUNTER
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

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
#endif
