// peic_controller's logging, behind rt::LoopObserver: each acting cycle of the loop is
// copied into a lock-free ring (on the real-time path: nothing else), and a logger
// thread writes the CSV rows (--log-csv), publishes the telemetry messages
// (lcmt_controller_status, every K-th cycle) and the progress lines.
#pragma once

#include <atomic>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "peic/control/controller.hpp"
#include "peic/lcm/transport.hpp"
#include "peic/rt/control_loop.hpp"
#include "peic/rt/mailbox.hpp"

namespace peic::apps {

struct TelemetryOptions {
  std::string csv_path;             ///< "" : no CSV
  std::string status_channel = "PEIC_STATUS";
  long status_every = 4;            ///< publish every K-th cycle
  std::int32_t sender_id = 2;
  double progress_s = 0;            ///< 0: no progress lines
};

// One cycle as the logger sees it (trivially copyable, fixed size).
struct CycleRecord {
  std::int64_t sequence = 0, utime = 0;
  double q[kMaxDof] = {}, qd[kMaxDof] = {}, ref[kMaxDof] = {}, qe[kMaxDof] = {};
  double u[kMaxDof] = {}, var[kMaxDof] = {};
  double dua[kMaxDof * kMaxDof] = {};  // Dbar_ua (m x n, row-major) at q: p_a = V^T q_a, eq. (8)
  double step_us = 0, wake_us = 0, age_us = 0;
  int safety = 0;
  bool saturated = false, bem_ok = true, stepped = false;
  std::int64_t deadline_misses = 0, safe_stops = 0, bem_failures = 0;
};

class ControllerTelemetry final : public rt::LoopObserver {
 public:
  /// The controller's data and its last command are read in on_cycle. Opens the CSV
  /// (FILE.tmp until close(); throws peic::FileError) and starts the logger thread.
  ControllerTelemetry(const TelemetryOptions& options, lcm::Node& node, const control::BalanceController& controller,
                      const control::Command& command, rt::Clock& clock);
  ~ControllerTelemetry() override;
  void on_cycle(const rt::CycleReport& r) noexcept override;
  /// Drains the ring, stops the logger, closes the CSV (renamed into place). false: the CSV
  /// could not be written.
  bool close();
  std::uint64_t dropped() const noexcept { return ring_->dropped(); }

 private:
  void log_loop();
  void drain();

  TelemetryOptions opt_;
  lcm::Node& node_;
  const control::BalanceController& controller_;
  const control::Command& command_;
  rt::Clock& clock_;
  int N_, n_, m_;
  std::FILE* csv_ = nullptr;
  std::unique_ptr<rt::SpscRing<CycleRecord, 8192>> ring_;
  std::atomic<bool> running_{true};
  std::thread thread_;
  lcmt_controller_status status_{};
  long count_ = 0;
  std::int64_t next_progress_ns_ = 0;
  double max_qu_ = 0.0;
};

}  // namespace peic::apps
