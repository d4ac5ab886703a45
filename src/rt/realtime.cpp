#include "peic/rt/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

#include "peic/core/error.hpp"

namespace peic::rt {
namespace {

// Touches stack pages once so the real-time loop never faults on them.
__attribute__((noinline)) void prefault_stack(std::size_t bytes) noexcept {
  if (bytes == 0) return;
  volatile unsigned char* buf = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) buf[i] = 0;
}

}  // namespace

RealtimePolicy parse_realtime_policy(const std::string& s) {
  if (s == "ignore") return RealtimePolicy::kIgnore;
  if (s == "preferred") return RealtimePolicy::kPreferred;
  if (s == "required") return RealtimePolicy::kRequired;
  throw Error("real-time policy '" + s + "' is not one of: ignore, preferred, required");
}

RealtimeStatus configure_realtime(const RealtimeOptions& o) noexcept {
  RealtimeStatus st;
  if (o.policy == RealtimePolicy::kIgnore) {
    st.message = "real time: ignored (normal scheduling)";
    return st;
  }
  std::string missing;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    st.memory_locked = true;
  } else {
    missing += std::string(" mlockall: ") + std::strerror(errno) + ";";
  }
  prefault_stack(o.stack_prefault_bytes);
  sched_param sp{};
  sp.sched_priority = o.fifo_priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (rc == 0) {
    st.fifo = true;
  } else {
    missing += std::string(" SCHED_FIFO priority ") + std::to_string(o.fifo_priority) + ": " + std::strerror(rc) + ";";
  }
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(o.cpu, &set);
    if (pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0) {
      st.pinned = true;
    } else {
      missing += " pinning to CPU " + std::to_string(o.cpu) + " failed;";
    }
  }
  if (missing.empty()) {
    st.message = "real time: SCHED_FIFO priority " + std::to_string(o.fifo_priority) + ", memory locked";
    return st;
  }
  if (o.policy == RealtimePolicy::kRequired) {
    st.ok = false;
    st.message = "real time required but not available:" + missing +
                 " run as root or grant CAP_SYS_NICE and an rtprio/memlock limit (see README)";
  } else {
    st.message = "warning: running without full real time:" + missing +
                 " continuing with normal scheduling (use --realtime required to insist)";
  }
  return st;
}

}  // namespace peic::rt
