// peic_plant's records around its rt::PlantLoop, behind rt::PlantObserver: the true
// state beside each published state (--truth-csv, evaluation only: never sent), the
// divergence check on it, fault injection (--inject-nan-at) and the operator's
// messages; then the summary JSON (--summary).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "common/summary_json.hpp"
#include "peic/core/robot.hpp"
#include "peic/lcm/transport.hpp"
#include "peic/rt/plant_loop.hpp"
#include "peic/sim/plant.hpp"

namespace peic::apps {

class PlantRecords final : public rt::PlantObserver {
 public:
  /// periods: room for the truth rows (want_truth); inject_nan_at: the period whose state gets a
  /// NaN angle (-1: none).
  PlantRecords(const sim::MujocoPlant& plant, const RobotDescription& robot, double balance_limit,
               double period_s, std::int64_t periods, bool want_truth, std::int64_t inject_nan_at);

  void before_publish(std::int64_t k, rt::RobotState& state) noexcept override;
  void published(std::int64_t k, const rt::RobotState& state) noexcept override;
  void period_done(std::int64_t k) noexcept override;
  void event(rt::PlantEvent e, std::int64_t k, std::int64_t ns) noexcept override;

  bool diverged() const noexcept { return diverged_; }
  double diverge_time_s() const noexcept { return diverge_time_; }
  const std::string& diverge_reason() const noexcept { return diverge_reason_; }
  /// The truth rows as CSV (t, sequence, q, qd in model coordinates, u, status); throws peic::FileError.
  void write_truth_csv(const std::string& path) const;

 private:
  const sim::MujocoPlant& plant_;
  const RobotDescription& robot_;
  double balance_limit_, T_;
  bool want_truth_;
  std::int64_t inject_nan_at_;
  int N_, n_, row_;
  std::vector<double> truth_;  // row-major, row_ values a row, reserved up front
  Eigen::VectorXd theta_, q_;
  bool diverged_ = false;
  double diverge_time_ = -1.0;
  std::string diverge_reason_;
  int stalls_printed_ = 0;
};

/// The plant summary (--summary): the run, the divergence, the loop's report, the listener's counters.
struct PlantRun {
  const std::string& robot;
  const std::string& config;
  const std::string& mjcf;
  const std::string& mode;
  double rate_hz;
  const rt::PlantLoopOptions& loop;
  const std::string& stall_policy;
  const rt::PlantReport& report;
  const PlantRecords& records;
  const lcm::ListenerCounters& commands;
  int exit_code;
};
cli::Json plant_summary(const PlantRun& run);

}  // namespace peic::apps
