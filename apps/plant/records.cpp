#include "plant/records.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>

#include "common/cli.hpp"
#include "common/lcm_cli.hpp"
#include "peic/core/error.hpp"

namespace peic::apps {

PlantRecords::PlantRecords(const sim::MujocoPlant& plant, const RobotDescription& robot, double balance_limit,
                           double period_s, std::int64_t periods, bool want_truth, std::int64_t inject_nan_at)
    : plant_(plant),
      robot_(robot),
      balance_limit_(balance_limit),
      T_(period_s),
      want_truth_(want_truth),
      inject_nan_at_(inject_nan_at),
      N_(plant.dof()),
      n_(plant.num_inputs()),
      row_(3 + 2 * plant.dof() + plant.num_inputs()) {
  if (want_truth_) truth_.reserve(static_cast<std::size_t>(periods + 2) * row_);
  theta_.setZero(N_);
  q_.setZero(N_);
}

void PlantRecords::before_publish(std::int64_t k, rt::RobotState& s) noexcept {
  if (k == inject_nan_at_) {
    s.q[0] = std::nan("");  // a broken encoder reading
    s.finite = false;
  }
}

void PlantRecords::published(std::int64_t k, const rt::RobotState& s) noexcept {
  if (!want_truth_ || truth_.size() + row_ > truth_.capacity()) return;
  truth_.push_back(k * T_);
  truth_.push_back(static_cast<double>(k));
  plant_.q(theta_);
  q_.noalias() = robot_.model_from_joint * theta_;  // model coordinates
  truth_.insert(truth_.end(), q_.data(), q_.data() + N_);
  plant_.qd(theta_);
  q_.noalias() = robot_.model_from_joint * theta_;
  truth_.insert(truth_.end(), q_.data(), q_.data() + N_);
  for (int i = 0; i < n_; ++i) truth_.push_back(i < s.u.size() ? s.u[i] : 0.0);
  truth_.push_back(s.status);
}

void PlantRecords::period_done(std::int64_t k) noexcept {
  if (diverged_) return;
  std::string why = sim::divergence(plant_, robot_.model_from_joint, balance_limit_);
  if (why.empty()) return;
  diverged_ = true;
  diverge_time_ = (k + 1) * T_;
  diverge_reason_ = std::move(why);
  std::fprintf(stderr, "peic_plant: diverged at t = %.3f s: %s\n", diverge_time_, diverge_reason_.c_str());
}

void PlantRecords::event(rt::PlantEvent e, std::int64_t k, std::int64_t ns) noexcept {
  if (cli::verbosity() < 1) return;  // -q: errors only
  switch (e) {
    case rt::PlantEvent::kWatchdogTrip:
      std::fprintf(stderr, "peic_plant: no command for %.0f ms: input set to zero\n", ns * 1e-6);
      break;
    case rt::PlantEvent::kHostStall:
      if (++stalls_printed_ <= 20) std::fprintf(stderr, "peic_plant: host stall of %.1f ms at t = %.3f s\n", ns * 1e-6, k * T_);
      break;
    case rt::PlantEvent::kControllerSilent:
      std::fprintf(stderr, "peic_plant: controller silent for %.1f s at t = %.3f s: stopping\n", ns * 1e-9, k * T_);
      break;
    case rt::PlantEvent::kDeviceFault:
      std::fprintf(stderr, "peic_plant: the simulation became non-finite at t = %.3f s\n", (k + 1) * T_);
      break;
    default:
      break;
  }
}

void PlantRecords::write_truth_csv(const std::string& path) const {
  const std::string tmp = path + ".tmp";
  std::ofstream f(tmp);
  f << "t,sequence";
  for (int i = 0; i < N_; ++i) f << ",q" << i + 1;
  for (int i = 0; i < N_; ++i) f << ",qd" << i + 1;
  for (int i = 0; i < n_; ++i) f << ",u" << i + 1;
  f << ",status\n";
  f.precision(17);
  for (std::size_t r = 0; r + row_ <= truth_.size(); r += row_) {
    const double* v = truth_.data() + r;
    f << v[0] << ',' << static_cast<long long>(v[1]);
    for (int i = 2; i < row_ - 1; ++i) f << ',' << v[i];
    f << ',' << static_cast<int>(v[row_ - 1]) << '\n';
  }
  f.close();
  if (!f || std::rename(tmp.c_str(), path.c_str()) != 0) throw FileError(path, "could not write");
}

cli::Json plant_summary(const PlantRun& run) {
  using cli::Json;
  Json j;
  j["robot"] = run.robot;
  j["config"] = run.config;  // what peic_replay renders the run with
  j["mjcf"] = run.mjcf;      // the plant's model (--plant-model if given)
  j["mode"] = run.mode;
  j["rate_hz"] = run.rate_hz;
  j["diverged"] = run.records.diverged();
  j["diverge_time_s"] = run.records.diverge_time_s();  // -1 when it did not diverge
  j["diverge_reason"] = run.records.diverge_reason();
  j.update(cli::plant_report_json(run.report, run.loop, run.stall_policy));
  j["commands"] = cli::counters_json(run.commands);
  j["exit_code"] = run.exit_code;
  return j;
}

}  // namespace peic::apps
