#include "controller/telemetry.hpp"

#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cmath>

#include "peic/control/analysis.hpp"
#include "peic/core/error.hpp"

namespace peic::apps {

ControllerTelemetry::ControllerTelemetry(const TelemetryOptions& options, lcm::Node& node,
                                         const control::BalanceController& controller, const control::Command& command,
                                         rt::Clock& clock)
    : opt_(options),
      node_(node),
      controller_(controller),
      command_(command),
      clock_(clock),
      N_(controller.robot_model().dof()),
      n_(controller.robot_model().n()),
      m_(N_ - n_),
      ring_(std::make_unique<rt::SpscRing<CycleRecord, 8192>>()) {
  opt_.status_every = std::max(1L, opt_.status_every);
  if (!opt_.csv_path.empty()) {
    const std::string tmp = opt_.csv_path + ".tmp";
    csv_ = std::fopen(tmp.c_str(), "w");
    if (!csv_) throw FileError(opt_.csv_path, "cannot open for writing");
    std::fprintf(csv_, "t,sequence");
    for (int i = 0; i < N_; ++i) std::fprintf(csv_, ",q%d", i + 1);
    for (int i = 0; i < N_; ++i) std::fprintf(csv_, ",qd%d", i + 1);
    for (int i = 0; i < n_; ++i) std::fprintf(csv_, ",ref%d", i + 1);
    for (int i = 0; i < m_; ++i) std::fprintf(csv_, ",bem%d", i + 1);
    for (int i = 0; i < n_; ++i) std::fprintf(csv_, ",pa%d", i + 1);
    for (int i = 0; i < n_; ++i) std::fprintf(csv_, ",u%d", i + 1);
    for (int i = 0; i < N_; ++i) std::fprintf(csv_, ",var%d", i + 1);
    std::fprintf(csv_, ",saturated,bem_ok,safety,step_us,wake_us,age_us\n");
  }
  status_.sender_id = opt_.sender_id;
  next_progress_ns_ = clock_.now_ns() + static_cast<std::int64_t>(opt_.progress_s * 1e9);
  thread_ = std::thread([this] { log_loop(); });
}

ControllerTelemetry::~ControllerTelemetry() {
  close();
}

// On the real-time path: fill a fixed-size record, push it (dropped and counted when the
// logger lags).
void ControllerTelemetry::on_cycle(const rt::CycleReport& r) noexcept {
  CycleRecord rec;
  const rt::RobotState& s = *r.state;
  const control::ControllerData& d = controller_.data();
  rec.sequence = s.sequence;
  rec.utime = s.utime;
  rec.stepped = r.stepped;
  for (int i = 0; i < N_; ++i) {
    rec.q[i] = i < s.q.size() ? s.q[i] : 0.0;
    rec.qd[i] = i < s.qd.size() ? s.qd[i] : 0.0;
    rec.var[i] = i < d.var.size() ? d.var[i] : 0.0;
  }
  const bool run = r.reaction == rt::Reaction::kRun;
  for (int i = 0; i < n_; ++i) {
    rec.ref[i] = i < d.qa_ref.size() ? d.qa_ref[i] : 0.0;
    rec.u[i] = run && r.u->size() == n_ ? (*r.u)[i] : 0.0;
  }
  for (int i = 0; i < m_; ++i) rec.qe[i] = i < d.qe.size() ? d.qe[i] : 0.0;
  for (int i = 0; i < m_; ++i)
    for (int j = 0; j < n_; ++j) rec.dua[i * n_ + j] = d.D.rows() == N_ ? d.D(n_ + i, j) : 0.0;
  rec.step_us = (clock_.now_ns() - r.cycle->wake_ns) * 1e-3;
  rec.wake_us = r.cycle->wake_late_ns() * 1e-3;
  rec.age_us = r.state_age_ns * 1e-3;
  rec.safety = static_cast<int>(r.reasons);
  rec.saturated = command_.saturated;
  rec.bem_ok = command_.bem_ok;
  rec.deadline_misses = r.deadline_misses;
  rec.safe_stops = r.safe_events;
  rec.bem_failures = d.bem_failures;
  ring_->push(rec);
}

void ControllerTelemetry::drain() {
  CycleRecord r;
  const auto progress_ns = static_cast<std::int64_t>(opt_.progress_s * 1e9);
  while (ring_->pop(r)) {
    for (int i = n_; i < N_; ++i) max_qu_ = std::max(max_qu_, std::abs(r.q[i]));
    if (progress_ns > 0 && clock_.now_ns() >= next_progress_ns_) {
      next_progress_ns_ += progress_ns;
      std::fprintf(stderr, "peic_controller: progress: %ld cycles, %lld deadline misses, %lld safe stops, max |q_u| %.4f\n",
                   count_, static_cast<long long>(r.deadline_misses), static_cast<long long>(r.safe_stops), max_qu_);
      max_qu_ = 0.0;
    }
    if (csv_ && r.stepped) {
      std::fprintf(csv_, "%.9f,%lld", r.utime * 1e-6, static_cast<long long>(r.sequence));
      for (int i = 0; i < N_; ++i) std::fprintf(csv_, ",%.17g", r.q[i]);
      for (int i = 0; i < N_; ++i) std::fprintf(csv_, ",%.17g", r.qd[i]);
      for (int i = 0; i < n_; ++i) std::fprintf(csv_, ",%.17g", r.ref[i]);
      for (int i = 0; i < m_; ++i) std::fprintf(csv_, ",%.17g", r.qe[i]);
      const Eigen::VectorXd pa = control::actuated_in_svd_coordinates(
          Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(r.dua, m_, n_),
          Eigen::Map<const Eigen::VectorXd>(r.q, n_));
      for (int i = 0; i < n_; ++i) std::fprintf(csv_, ",%.17g", pa[i]);
      for (int i = 0; i < n_; ++i) std::fprintf(csv_, ",%.17g", r.u[i]);
      for (int i = 0; i < N_; ++i) std::fprintf(csv_, ",%.9g", r.var[i]);
      std::fprintf(csv_, ",%d,%d,%d,%.2f,%.2f,%.2f\n", r.saturated, r.bem_ok, r.safety, r.step_us, r.wake_us, r.age_us);
    }
    if (++count_ % opt_.status_every == 0) {
      lcmt_controller_status& st = status_;
      st.utime = r.utime;
      st.sequence = r.sequence;
      st.num_coords = static_cast<int8_t>(N_);
      st.reference.assign(N_, 0.0);
      st.error.assign(N_, 0.0);
      st.error_rate.assign(N_, 0.0);
      for (int i = 0; i < N_; ++i) {
        st.reference[i] = i < n_ ? r.ref[i] : r.qe[i - n_];
        st.error[i] = r.q[i] - st.reference[i];
      }
      st.num_unactuated = static_cast<int8_t>(m_);
      st.bem.assign(r.qe, r.qe + m_);
      st.num_gp_channels = static_cast<int8_t>(N_);
      st.gp_variance.assign(r.var, r.var + N_);
      st.num_inputs = static_cast<int8_t>(n_);
      st.input.assign(r.u, r.u + n_);
      st.saturated = r.saturated;
      st.step_us = r.step_us;
      st.wake_latency_us = r.wake_us;
      st.cycles = count_;
      st.deadline_misses = r.deadline_misses;
      st.safe_stops = r.safe_stops;
      st.safety_flags = r.safety;
      st.bem_failures = r.bem_failures;
      node_.lcm().publish(opt_.status_channel, &st);
    }
  }
}

void ControllerTelemetry::log_loop() {
  while (running_.load()) {
    drain();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  drain();
}

bool ControllerTelemetry::close() {
  if (thread_.joinable()) {
    running_ = false;
    thread_.join();
  }
  if (!csv_) return true;
  const std::string tmp = opt_.csv_path + ".tmp";
  const bool ok = std::fclose(csv_) == 0 && std::rename(tmp.c_str(), opt_.csv_path.c_str()) == 0;
  csv_ = nullptr;
  return ok;
}

}  // namespace peic::apps
