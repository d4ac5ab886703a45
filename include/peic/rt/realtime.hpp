// Real-time configuration of the calling process/thread, libfranka style:
// the caller says whether real time is required, preferred, or ignored.
//   kRequired  — fail (return ok = false) unless mlockall and SCHED_FIFO succeed
//   kPreferred — try; on failure warn once and run as a normal thread
//   kIgnore    — do nothing (tests, valgrind, CI)
#pragma once

#include <string>

namespace peic::rt {

enum class RealtimePolicy { kIgnore, kPreferred, kRequired };

struct RealtimeOptions {
  RealtimePolicy policy = RealtimePolicy::kPreferred;
  int fifo_priority = 80;                  // SCHED_FIFO priority, 1..99
  std::size_t stack_prefault_bytes = 256 * 1024;  // touched once so the loop never page-faults on stack
  int cpu = -1;                            // pin to this CPU when >= 0
};

struct RealtimeStatus {
  bool ok = true;            // false only when policy is kRequired and something failed
  bool memory_locked = false;
  bool fifo = false;
  bool pinned = false;
  std::string message;       // one line: what was had and what not, and why
};

/// Parses "ignore", "preferred" or "required"; throws peic::Error otherwise.
RealtimePolicy parse_realtime_policy(const std::string& s);

/// Applies the options to the calling thread (and mlockall to the process).
RealtimeStatus configure_realtime(const RealtimeOptions& options) noexcept;

}  // namespace peic::rt
