#include "peic/experiment/closed_loop.hpp"

#include <cmath>
#include <fstream>
#include <limits>

#include "peic/core/error.hpp"
#include "peic/dynamics/coordinate_map.hpp"

namespace peic::experiment {

RunOptions run_options(const ExperimentConfig& cfg) {
  RunOptions opt;
  // The plant side runs the loop: its duration, rate and balance limit.
  opt.duration_s = cfg.plant.run.duration_s;
  opt.rate_hz = cfg.plant.run.rate_hz;
  opt.balance_loss_limit = cfg.plant.run.balance_loss_limit;
  const std::vector<double>& q0 = cfg.plant.initial_q;
  if (!q0.empty()) opt.q0 = Eigen::Map<const Eigen::VectorXd>(q0.data(), q0.size());
  opt.joint_from_model = cfg.plant.run.description.joint_from_model;
  return opt;
}

int substeps_per_period(const sim::MujocoPlant& plant, double rate_hz, const std::string& who) {
  const double T = 1.0 / rate_hz;
  const int substeps = static_cast<int>(std::lround(T / plant.timestep()));
  if (substeps < 1 || std::abs(substeps * plant.timestep() - T) > 1e-9)
    throw Error(who + ": the control period " + std::to_string(T) + " s is not a multiple of the MJCF timestep " +
                std::to_string(plant.timestep()) + " s");
  return substeps;
}

RunLog make_run_log(int n, int m, int K) {
  const int N = n + m;
  RunLog log;
  log.n = n;
  log.m = m;
  log.t.resize(K);
  for (Eigen::MatrixXd* M : {&log.q_true, &log.qd_true, &log.qdd_true, &log.q_meas, &log.qd_meas, &log.var, &log.qdd_cmd})
    M->setZero(K, N);
  log.qa_ref.setZero(K, n);
  log.u.setZero(K, n);
  log.excitation.setZero(K, n);
  log.qe.setZero(K, m);
  log.bem_ok.setZero(K);
  log.saturated.setZero(K);
  return log;
}

RunSetup::RunSetup(const sim::MujocoPlant& plant, const sim::SensorModel& sensors, const RunOptions& opt,
                   const std::string& who)
    : N(plant.dof()), n(plant.num_inputs()), m(N - n) {
  check_joint_from_model(opt.joint_from_model, N, n, who);
  // theta = J q: the plant and the sensors live on the joints, the rest on q
  mapped = !is_identity_map(opt.joint_from_model);
  if (mapped) model_from_joint = inverse_map(opt.joint_from_model);
  T = 1.0 / opt.rate_hz;
  substeps = substeps_per_period(plant, opt.rate_hz, who);
  if (sensors.size() != N) throw Error(who + ": sensor model size does not match the plant");
  K = static_cast<int>(std::lround(opt.duration_s * opt.rate_hz));
  if (opt.input_delay_substeps < 0 || opt.input_delay_substeps > substeps)
    throw Error(who + ": input_delay_substeps " + std::to_string(opt.input_delay_substeps) + " is not in [0, " +
                std::to_string(substeps) + "] (the physics substeps of a period)");
  for (const ControllerOutage& o : opt.outages) {
    if (!(o.t_start >= 0.0) || !std::isfinite(o.t_start) || o.hold_periods < 0 || o.zero_periods < 0)
      throw Error(who + ": an outage needs t_start >= 0 and hold_periods, zero_periods >= 0");
    const int k0 = static_cast<int>(std::lround(o.t_start / T));
    outage_windows.push_back({k0, k0 + o.hold_periods, k0 + o.hold_periods + o.zero_periods});
  }
}

int RunSetup::outage_at(int k) const {
  int what = 0;
  for (const OutageWindow& w : outage_windows)
    if (k >= w.begin && k < w.end) what = k < w.zero_from ? 1 : 2;
  return what;
}

void RunSetup::start(sim::MujocoPlant& plant, sim::SensorModel& sensors, const RunOptions& opt) const {
  const Eigen::VectorXd q0 = opt.q0.size() == N ? opt.q0 : Eigen::VectorXd::Zero(N);
  plant.reset(mapped ? Eigen::VectorXd(opt.joint_from_model * q0) : q0);
  sensors.reset(plant.q());
}

RunLog run_closed_loop(sim::MujocoPlant& plant, sim::SensorModel& sensors, control::BalanceController& controller,
                       const RunOptions& opt) {
  const RunSetup rs(plant, sensors, opt, "run_closed_loop");
  const int n = rs.n, K = rs.K, substeps = rs.substeps;
  const double T = rs.T;
  auto to_model = [&rs](const Eigen::VectorXd& th) { return rs.to_model(th); };
  RunLog log = rs.make_log();
  rs.start(plant, sensors, opt);
  controller.reset();

  Eigen::VectorXd thm, thdm, qm, qdm, u = Eigen::VectorXd::Zero(n), u_prev = u;
  control::SensorReading reading;
  control::Command cmd;
  const VecNd& u_max = controller.config().u_max;
  for (int k = 0; k < K; ++k) {
    // Time stamps as the plant process sends them (integer microseconds,
    // lcmt_robot_state.utime), so an LCM lockstep run is bit-identical.
    const double t = static_cast<double>(k * std::llround(T * 1e6)) * 1e-6;
    const Eigen::VectorXd th_true = plant.q();
    const Eigen::VectorXd q_true = to_model(th_true);
    sensors.sample(th_true, thm, thdm);  // encoders on the joints
    qm = to_model(thm);
    qdm = to_model(thdm);
    reading.t = t;
    reading.q = qm;
    reading.qd = qdm;
    const int outage = rs.outage_at(k);  // 0: none; 1: the plant holds; 2: its watchdog zeroes
    if (outage == 0) {
      controller.step(reading, t, cmd);
      u = cmd.u;
    } else if (outage == 2) {
      u.setZero();  // the plant's watchdog
    }  // else: the plant holds the last input
    if (outage == 0 && !opt.excitation.empty()) {
      const double scale = opt.excitation_scale ? opt.excitation_scale(th_true, controller.data()) : 1.0;
      for (int i = 0; i < n; ++i) {
        double x, xd, xdd;
        opt.excitation[i].eval(t, x, xd, xdd);
        log.excitation(k, i) = scale * x;
        u[i] = std::clamp(u[i] + scale * x, -u_max[i], u_max[i]);
      }
    }
    // log the sample the controller saw and the input it produced
    log.t[k] = t;
    log.q_true.row(k) = q_true.transpose();
    log.qd_true.row(k) = to_model(plant.qd()).transpose();
    log.q_meas.row(k) = qm.transpose();
    log.qd_meas.row(k) = qdm.transpose();
    const control::ControllerData& d = controller.data();
    log.qa_ref.row(k) = Eigen::VectorXd(d.qa_ref).transpose();
    log.qe.row(k) = Eigen::VectorXd(d.qe).transpose();
    if (outage == 0) log.qdd_cmd.row(k) = Eigen::VectorXd(d.qdd_cmd).transpose();
    log.var.row(k) = Eigen::VectorXd(d.var).transpose();
    log.u.row(k) = u.transpose();
    log.bem_ok[k] = cmd.bem_ok;
    log.saturated[k] = cmd.saturated;
    log.steps = k + 1;

    // zero-order hold over the control period, after the latency
    const int delay = opt.input_delay_substeps;  // in [0, substeps] (RunSetup)
    sim::step_period(plant, substeps, [&](int j) -> const Eigen::VectorXd& { return j < delay ? u_prev : u; });
    u_prev = u;
    log.qdd_true.row(k) = to_model(plant.qdd()).transpose();

    // failure checks on the true state (evaluation): balance on q_u, range on the joints
    const std::string why = sim::divergence(plant, rs.model_from_joint, opt.balance_loss_limit);
    if (!why.empty()) {
      log.failed = true;
      log.fail_time = (k + 1) * T;
      log.fail_reason = why;
      if (opt.stop_on_failure) break;
    }
  }
  log.bem_failures = controller.data().bem_failures;
  log.bem_timeouts = controller.data().bem_timeouts;
  log.saturations = controller.data().saturations;
  return log;
}

AbsErrorStats abs_error_stats(const Eigen::VectorXd& t, const Eigen::MatrixXd& e, double t_from, double t_end) {
  if (t.size() != e.rows())
    throw Error("abs_error_stats: " + std::to_string(t.size()) + " times for " + std::to_string(e.rows()) + " rows");
  AbsErrorStats s;
  const Eigen::Index c = e.cols();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.mean.setZero(c);
  s.std.setZero(c);
  s.max.setConstant(c, nan);
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    if (!(t[k] >= t_from && t[k] < t_end)) continue;
    ++s.samples;
    for (Eigen::Index j = 0; j < c; ++j) {
      const double a = std::abs(e(k, j));
      s.mean[j] += a;
      s.max[j] = s.samples == 1 || a > s.max[j] || std::isnan(a) ? a : s.max[j];
    }
  }
  if (s.samples == 0) {
    s.mean.setConstant(c, nan);
    s.std.setConstant(c, nan);
    return s;
  }
  s.mean /= s.samples;
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    if (!(t[k] >= t_from && t[k] < t_end)) continue;
    for (Eigen::Index j = 0; j < c; ++j) s.std[j] += (std::abs(e(k, j)) - s.mean[j]) * (std::abs(e(k, j)) - s.mean[j]);
  }
  s.std = (s.std / s.samples).cwiseSqrt();
  return s;
}

ErrorStats error_stats(const RunLog& log, double t_from) {
  ErrorStats s;
  const int n = log.n, m = log.m, K = log.steps;
  const Eigen::VectorXd t = log.t.head(K);
  const AbsErrorStats a = abs_error_stats(t, log.q_true.topRows(K).leftCols(n) - log.qa_ref.topRows(K), t_from);
  const AbsErrorStats u = abs_error_stats(t, log.q_true.topRows(K).rightCols(m) - log.qe.topRows(K), t_from);
  s.mean_abs_ea = a.mean;
  s.std_abs_ea = a.std;
  s.max_abs_ea = a.max;
  s.mean_abs_eu = u.mean;
  s.std_abs_eu = u.std;
  s.max_abs_eu = u.max;
  s.samples = a.samples;
  s.max_abs_qu = s.empty() ? std::numeric_limits<double>::quiet_NaN()
                           : abs_error_stats(t, log.q_true.topRows(K).rightCols(m), t_from).max.maxCoeff();
  return s;
}

void write_csv(const RunLog& log, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw FileError(path, "cannot write the run log");
  const int N = log.n + log.m;
  f << "t";
  for (int i = 0; i < N; ++i) f << ",q" << i;
  for (int i = 0; i < N; ++i) f << ",qd" << i;
  for (int i = 0; i < N; ++i) f << ",q_meas" << i;
  for (int i = 0; i < N; ++i) f << ",qd_meas" << i;
  for (int i = 0; i < log.n; ++i) f << ",qa_ref" << i;
  for (int i = 0; i < log.m; ++i) f << ",qe" << i;
  for (int i = 0; i < log.n; ++i) f << ",u" << i;
  for (int i = 0; i < N; ++i) f << ",var" << i;
  f << ",bem_ok,saturated";
  for (int i = 0; i < N; ++i) f << ",qdd" << i;
  for (int i = 0; i < N; ++i) f << ",qdd_cmd" << i;
  for (int i = 0; i < log.n; ++i) f << ",excitation" << i;
  f << '\n';
  f.precision(9);
  for (int k = 0; k < log.steps; ++k) {
    f << log.t[k];
    auto row = [&](const Eigen::MatrixXd& M) {
      for (int j = 0; j < M.cols(); ++j) f << ',' << M(k, j);
    };
    row(log.q_true);
    row(log.qd_true);
    row(log.q_meas);
    row(log.qd_meas);
    row(log.qa_ref);
    row(log.qe);
    row(log.u);
    row(log.var);
    f << ',' << log.bem_ok[k] << ',' << log.saturated[k];
    row(log.qdd_true);
    row(log.qdd_cmd);
    if (log.excitation.rows() >= log.steps) row(log.excitation);
    else for (int i = 0; i < log.n; ++i) f << ",0";
    f << '\n';
  }
}

}  // namespace peic::experiment
