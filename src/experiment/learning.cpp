// The learning pipeline: collection, Savitzky-Golay qdd, H^e targets, GP fit.
// See include/peic/experiment/learning.hpp.
#include "peic/experiment/learning.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "peic/core/error.hpp"
#include "peic/dynamics/nominal_models.hpp"
#include "peic/dynamics/coordinate_map.hpp"
#include "peic/gp/predict.hpp"

namespace peic::experiment {

// ---- Savitzky-Golay ---------------------------------------------------------

Eigen::VectorXd savgol_coefficients(int h, int order, int deriv, double dt) {
  const int w = 2 * h + 1;
  if (h < 1 || order < 0 || deriv < 0 || deriv > order || order >= w || !(dt > 0))
    throw Error("savgol: need 0 <= deriv <= order < window = 2 half_window + 1 and dt > 0 (half_window " +
                std::to_string(h) + ", order " + std::to_string(order) + ", deriv " + std::to_string(deriv) + ")");
  // Least-squares polynomial p(tau) = sum_i a_i tau^i on tau = j (sample units), j = -h..h;
  // p^(deriv)(0) = deriv! a_deriv. In sample units for conditioning, then / dt^deriv.
  Eigen::MatrixXd A(w, order + 1);
  for (int j = -h; j <= h; ++j)
    for (int i = 0; i <= order; ++i) A(j + h, i) = std::pow(double(j), i);
  const Eigen::MatrixXd P = (A.transpose() * A).ldlt().solve(A.transpose());  // (order+1) x w
  double fact = 1.0;
  for (int i = 2; i <= deriv; ++i) fact *= i;
  return P.row(deriv).transpose() * (fact / std::pow(dt, deriv));
}

Eigen::MatrixXd savgol_filter(const Eigen::MatrixXd& Y, int h, int order, int deriv, double dt) {
  const Eigen::VectorXd c = savgol_coefficients(h, order, deriv, dt);
  const Eigen::Index K = Y.rows();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(K, Y.cols());
  for (Eigen::Index k = h; k + h < K; ++k) out.row(k) = c.transpose() * Y.middleRows(k - h, 2 * h + 1);
  return out;
}

int savgol_half_window(double window_s, double rate_hz, int order) {
  const int h = static_cast<int>(std::lround(0.5 * window_s * rate_hz));
  return std::max(h, order / 2 + 1);
}

// ---- data -------------------------------------------------------------------

LearningData make_training_data(const RunLog& log, const DynamicsModel& nominal, const TargetOptions& opt) {
  const int n = log.n, m = log.m, N = n + m;
  if (nominal.dof() != N || nominal.num_actuated() != n)
    throw Error("learning: nominal model '" + nominal.name() + "' does not fit the logged robot (n = " +
                std::to_string(n) + ", m = " + std::to_string(m) + ")");
  const int K = log.steps;
  const double dt = 1.0 / opt.rate_hz;
  const int h = savgol_half_window(opt.savgol_window_s, opt.rate_hz, opt.savgol_order);
  const Eigen::MatrixXd qm = log.q_meas.topRows(K);
  // u over [t_{k-1}, t_{k+1}] around sample k: (u_{k-1} + u_k) / 2 (ZOH)
  Eigen::MatrixXd u_mid = log.u.topRows(K);
  for (int k = K - 1; k >= 1; --k) u_mid.row(k) = 0.5 * (log.u.row(k - 1) + log.u.row(k));
  const Eigen::MatrixXd q_s = savgol_filter(qm, h, opt.savgol_order, 0, dt);
  const Eigen::MatrixXd qd_s = savgol_filter(qm, h, opt.savgol_order, 1, dt);
  const Eigen::MatrixXd qdd_s = savgol_filter(qm, h, opt.savgol_order, 2, dt);
  const Eigen::MatrixXd u_s = savgol_filter(u_mid, h, opt.savgol_order, 0, dt);

  // usable rows: after the transient, away from the filter edges (k = 0 has no u_{k-1}),
  // and (failed run) well before the failure
  int k_end = K - h;  // exclusive
  if (log.failed) k_end = std::min(k_end, static_cast<int>(std::floor((log.fail_time - opt.drop_before_failure_s) / dt)));
  int k_begin = std::max(h + 1, static_cast<int>(std::ceil(opt.settle_s / dt)));
  const int rows = std::max(0, k_end - k_begin);

  LearningData d;
  d.t.resize(rows);
  d.X.resize(rows, 3 * N);
  d.Y.resize(rows, N);
  d.qdd_true.resize(rows, N);
  VecNd q(N), qd(N), H(N);
  MatNd D(N, N);
  for (int r = 0; r < rows; ++r) {
    const int k = k_begin + r;
    d.t[r] = log.t[k];
    d.X.row(r) << log.q_meas.row(k), log.qd_meas.row(k), qdd_s.row(k);
    for (int i = 0; i < N; ++i) {
      q[i] = q_s(k, i);
      qd[i] = qd_s(k, i);
    }
    nominal.mass(q, D);
    nominal.bias(q, qd, H);
    const Eigen::VectorXd a = qdd_s.row(k).transpose();
    Eigen::VectorXd y = -(Eigen::MatrixXd(D) * a + Eigen::VectorXd(H));
    y.head(n) += u_s.row(k).transpose();
    d.Y.row(r) = y.transpose();
    d.qdd_true.row(r) = log.qdd_true.row(k);
  }
  for (int i = 0; i < N; ++i) d.input_names.push_back("q" + std::to_string(i));
  for (int i = 0; i < N; ++i) d.input_names.push_back("qd" + std::to_string(i));
  for (int i = 0; i < N; ++i) d.input_names.push_back("qdd" + std::to_string(i));
  for (int i = 0; i < n; ++i) d.output_names.push_back("He_a" + std::to_string(i));
  for (int i = 0; i < m; ++i) d.output_names.push_back("He_u" + std::to_string(i));
  return d;
}

LearningData subsample(const LearningData& d, int max_rows) {
  const Eigen::Index R = d.X.rows();
  if (max_rows <= 0 || R <= max_rows) return d;
  LearningData s;
  s.input_names = d.input_names;
  s.output_names = d.output_names;
  s.t.resize(max_rows);
  s.X.resize(max_rows, d.X.cols());
  s.Y.resize(max_rows, d.Y.cols());
  s.qdd_true.resize(max_rows, d.qdd_true.cols());
  for (int r = 0; r < max_rows; ++r) {
    const Eigen::Index k = static_cast<Eigen::Index>(std::floor((r + 0.5) * double(R) / max_rows));
    s.t[r] = d.t[k];
    s.X.row(r) = d.X.row(k);
    s.Y.row(r) = d.Y.row(k);
    s.qdd_true.row(r) = d.qdd_true.row(k);
  }
  return s;
}

// ---- the pipeline -----------------------------------------------------------

std::unique_ptr<DynamicsModel> nominal_model_of(const ExperimentConfig& cfg) {
  if (cfg.controller.model == ControllerModelKind::kPhysical || cfg.controller.nominal.empty())
    throw FileError(cfg.run().path, "controller.nominal: learning needs a nominal model (controller.model: gp or nominal)");
  return make_nominal_model(cfg.controller.nominal);
}

gp::FitOptions fit_options(const ExperimentConfig& cfg, std::uint64_t seed) {
  const ExcitationConfig& x = cfg.excitation;
  gp::FitOptions f;
  f.sparse = gp::sparse_method_from_string(x.sparse);
  f.num_basis = x.num_basis;
  f.restarts = x.restarts;
  f.max_iterations = x.max_iterations;
  f.normalize_inputs = x.normalize;
  f.normalize_targets = x.normalize;
  f.seed = seed;
  f.hyperopt_subset = std::min(512, std::max(x.num_basis, 2));
  f.vfe_max_iterations = std::min(60, x.max_iterations);
  return f;
}

namespace {

/// u = excitation only (clamped to the input limits); same logging as run_closed_loop.
RunLog run_open_loop(sim::MujocoPlant& plant, sim::SensorModel& sensors, const RunOptions& opt,
                     const std::vector<double>& u_max) {
  const RunSetup rs(plant, sensors, opt, "open-loop excitation");
  RunLog log = rs.make_log();
  rs.start(plant, sensors, opt);
  const int n = rs.n;
  Eigen::VectorXd thm, thdm, u(n);
  for (int k = 0; k < rs.K; ++k) {
    const double t = k * rs.T;
    const Eigen::VectorXd th = plant.q();
    sensors.sample(th, thm, thdm);
    for (int i = 0; i < n; ++i) {
      double x, xd, xdd;
      opt.excitation[i].eval(t, x, xd, xdd);
      u[i] = std::clamp(x, -u_max[i], u_max[i]);
    }
    log.t[k] = t;
    log.q_true.row(k) = rs.to_model(th).transpose();
    log.qd_true.row(k) = rs.to_model(plant.qd()).transpose();
    log.q_meas.row(k) = rs.to_model(thm).transpose();
    log.qd_meas.row(k) = rs.to_model(thdm).transpose();
    log.u.row(k) = u.transpose();
    log.steps = k + 1;
    sim::step_period(plant, rs.substeps, [&](int) -> const Eigen::VectorXd& { return u; });
    log.qdd_true.row(k) = rs.to_model(plant.qdd()).transpose();
    const std::string why = sim::divergence(plant, rs.model_from_joint, opt.balance_loss_limit);
    if (!why.empty()) {
      log.failed = true;
      log.fail_time = (k + 1) * rs.T;
      log.fail_reason = why;
      break;
    }
  }
  return log;
}

}  // namespace

gp::GpModel mask_inputs(const gp::GpModel& model, const std::vector<int>& inputs) {
  gp::GpModelMeta meta = model.meta();
  std::vector<gp::GpChannel> channels = model.channels();
  for (int i : inputs) {
    if (i < 0 || i >= model.input_dim()) throw Error("mask_inputs: input index out of range");
    for (gp::GpChannel& ch : channels) {
      // u_i = sqrt_w_i (x_i - offset_i) - b_ji must vanish: the column was constant in training
      ch.basis.col(i).array() -= ch.basis.col(i).mean();
      if (ch.basis.col(i).cwiseAbs().maxCoeff() > 1e-9)
        throw Error("mask_inputs: input " + model.input_names()[i] + " was not constant in the training data");
      ch.basis.col(i).setZero();
      ch.sqrt_w[i] = 0.0;
      ch.hyper.lengthscales[i] = kMaskedLengthscale;
    }
  }
  return gp::GpModel(std::move(meta), std::move(channels));
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Eigen::VectorXd rms_cols(const Eigen::MatrixXd& A) {
  if (A.rows() == 0) return Eigen::VectorXd::Zero(A.cols());
  return (A.array().square().colwise().sum() / double(A.rows())).sqrt().transpose();
}

}  // namespace

RunLog collect(const ExperimentConfig& cfg, const std::string& repo_root, double duration_s) {
  const ExcitationConfig& x = cfg.excitation;
  if (!x.present) throw FileError(cfg.run().path, "excitation: missing section (the learning pipeline needs it)");
  RunOptions opt = run_options(cfg);
  opt.duration_s = duration_s > 0 ? duration_s : x.duration_s;
  opt.excitation = x.input;
  opt.stop_on_failure = true;
  sim::MujocoPlant plant = sim::make_plant(cfg.plant, repo_root);
  sim::SensorModel sensors(cfg.plant.sensors);
  if (x.mode == "open_loop") return run_open_loop(plant, sensors, opt, cfg.run().input_limits);

  // closed_loop: the stabilizer's controller on this experiment's plant and sensors
  const std::string stab_path = resolve_data_path(repo_root, x.stabilizer);
  ExperimentConfig stab = load_experiment_config(stab_path);
  if (stab.run().robot != cfg.run().robot)
    throw FileError(cfg.run().path, "excitation.stabilizer: " + stab_path + " is for robot " + stab.run().robot + ", not " + cfg.run().robot);
  if (stab.controller.model == ControllerModelKind::kGp)
    throw FileError(cfg.run().path, "excitation.stabilizer: the stabilizing controller must not itself need a GP model");
  if (std::abs(stab.run().rate_hz - cfg.run().rate_hz) > 1e-9)
    throw FileError(cfg.run().path, "excitation.stabilizer: rate_hz differs from this experiment's");
  if (!x.reference.empty()) {
    stab.controller.trajectory = control::Trajectory(x.reference);
  } else {
    std::vector<control::SumOfSines> ref = cfg.controller.trajectory.coordinates();
    for (auto& c : ref) {
      c.offset *= x.reference_scale;
      for (auto& term : c.terms) term.amplitude *= x.reference_scale;
    }
    stab.controller.trajectory = control::Trajectory(ref);
  }
  stab.controller.trajectory.set_ramp(cfg.controller.trajectory.ramp());
  stab.controller.run.input_limits = cfg.run().input_limits;
  // no wall-clock budget for the stabilizer's BEM: the collection (and so the model) is
  // then deterministic; the iteration cap still applies
  stab.controller.bem.time_budget_s = 0.0;
  control::ControllerStack s = control::make_controller(stab.controller, repo_root);
  return run_closed_loop(plant, sensors, *s.controller, opt);
}

LearningReport learn(const ExperimentConfig& cfg, const std::string& repo_root, const LearnOptions& lo) {
  auto say = [&](const std::string& s) {
    if (lo.log) lo.log(s);
  };
  const ExcitationConfig& x = cfg.excitation;
  if (!x.present) throw FileError(cfg.run().path, "excitation: missing section (the learning pipeline needs it)");
  const std::unique_ptr<DynamicsModel> nominal = nominal_model_of(cfg);

  LearningReport rep;
  auto t0 = std::chrono::steady_clock::now();
  if (!lo.plant_model.empty()) {
    ExperimentConfig c = cfg;
    c.plant.mjcf = lo.plant_model;  // resolve(): absolute, or relative to repo_root
    say("collection plant: " + resolve_data_path(repo_root, c.plant.mjcf));
    rep.collection = collect(c, repo_root, lo.duration_s);
  } else {
    rep.collection = collect(cfg, repo_root, lo.duration_s);
  }
  rep.collect_seconds = seconds_since(t0);
  {
    std::ostringstream os;
    os << "collection (" << x.mode << (x.mode == "closed_loop" ? ", stabilizer " + x.stabilizer : std::string()) << "): "
       << rep.collection.steps << " samples (" << rep.collection.steps / cfg.run().rate_hz << " s)";
    if (rep.collection.failed) os << ", FAILED at t = " << rep.collection.fail_time << " s: " << rep.collection.fail_reason;
    os << ", " << rep.collect_seconds << " s wall";
    say(os.str());
  }

  TargetOptions to;
  to.rate_hz = cfg.run().rate_hz;
  to.savgol_window_s = x.savgol_window_s;
  to.savgol_order = x.savgol_order;
  to.settle_s = x.settle_s;
  rep.half_window = savgol_half_window(x.savgol_window_s, cfg.run().rate_hz, x.savgol_order);
  rep.data = make_training_data(rep.collection, *nominal, to);
  const Eigen::Index R = rep.data.X.rows();
  const int min_rows = std::max(50, 2 * x.num_basis);
  if (R < min_rows)
    throw Error("learning: only " + std::to_string(R) + " usable samples (need " + std::to_string(min_rows) + ")" +
                (rep.collection.failed ? "; the collection run failed: " + rep.collection.fail_reason +
                                             " -- lower the excitation or use a stronger stabilizer"
                                       : std::string()));
  const int N = rep.collection.n + rep.collection.m;
  rep.qdd_rms_error = rms_cols(rep.data.X.rightCols(N) - rep.data.qdd_true);
  rep.qdd_rms = rms_cols(rep.data.qdd_true);
  rep.target_rms = rms_cols(rep.data.Y);
  {
    std::ostringstream os;
    os << "targets: " << R << " usable rows; Savitzky-Golay window " << 2 * rep.half_window + 1 << " samples ("
       << (2 * rep.half_window + 1) / cfg.run().rate_hz << " s), order " << x.savgol_order
       << "; qdd RMS error vs the simulator (diagnostic):";
    for (int i = 0; i < N; ++i) os << " " << rep.qdd_rms_error[i] << "/" << rep.qdd_rms[i];
    say(os.str());
  }

  rep.train = subsample(rep.data, x.max_points);
  // Which qdd entries of x each channel uses (qdd_inputs: auto; see learning.hpp):
  // channel inputs not used are trained constant and get zero weight.
  const int n = rep.collection.n, m = rep.collection.m;
  rep.qdd_used.assign(N, {});
  for (int c = 0; c < N; ++c) {
    const bool unact = c >= n;
    for (int i = 0; i < N; ++i) {
      bool use = true;
      if (x.qdd_inputs == "auto") use = i < n;
      else if (x.qdd_inputs == "own") use = (unact && n == m) ? i >= n : i < n;
      if (use) rep.qdd_used[c].push_back(i);
    }
  }
  gp::FitOptions fo = fit_options(cfg, lo.seed);
  fo.input_names = rep.data.input_names;
  fo.log = lo.log;
  if (fo.sparse != gp::SparseMethod::kNone && rep.train.X.rows() < fo.num_basis) fo.num_basis = int(rep.train.X.rows());
  t0 = std::chrono::steady_clock::now();
  std::vector<gp::GpChannel> channels;
  gp::GpModelMeta meta;
  bool same_inputs = true;
  for (int c = 1; c < N; ++c) same_inputs = same_inputs && rep.qdd_used[c] == rep.qdd_used[0];
  if (same_inputs) {  // one fit of every channel (gp::fit seeds channel c with seed + 7919 c)
    Eigen::MatrixXd Xc = rep.train.X;
    std::vector<int> masked;
    for (int i = 0; i < N; ++i)
      if (std::find(rep.qdd_used[0].begin(), rep.qdd_used[0].end(), i) == rep.qdd_used[0].end()) {
        masked.push_back(2 * N + i);
        Xc.col(2 * N + i).setZero();
      }
    fo.output_names = rep.data.output_names;
    gp::GpModel mc = gp::fit(Xc, rep.train.Y, fo);
    if (!masked.empty()) mc = mask_inputs(mc, masked);
    meta = mc.meta();
    channels = mc.channels();
  }
  for (int c = 0; c < N && !same_inputs; ++c) {
    Eigen::MatrixXd Xc = rep.train.X;
    std::vector<int> masked;
    for (int i = 0; i < N; ++i)
      if (std::find(rep.qdd_used[c].begin(), rep.qdd_used[c].end(), i) == rep.qdd_used[c].end()) {
        masked.push_back(2 * N + i);
        Xc.col(2 * N + i).setZero();
      }
    fo.output_names = {rep.data.output_names[c]};
    fo.seed = lo.seed + 7919u * static_cast<std::uint64_t>(c);
    gp::GpModel mc = gp::fit(Xc, rep.train.Y.col(c), fo);
    if (!masked.empty()) mc = mask_inputs(mc, masked);
    if (c == 0) meta = mc.meta();
    channels.push_back(mc.channel(0));
  }
  // one model: the unmasked columns share the offset (same rows); masked ones have zero weight
  meta.output_names = rep.data.output_names;
  if (!same_inputs) meta.x_offset = rep.train.X.colwise().mean().transpose();
  for (gp::GpChannel& ch : channels)
    for (int i = 0; i < 3 * N; ++i)
      if (ch.sqrt_w[i] == 0.0) ch.basis.col(i).setZero();
  rep.model = gp::GpModel(std::move(meta), std::move(channels));
  rep.train_seconds = seconds_since(t0);

  // fit quality over every usable row
  gp::GpWorkspace ws(rep.model);
  Eigen::MatrixXd err(R, N);
  Eigen::VectorXd mu(N);
  for (Eigen::Index r = 0; r < R; ++r) {
    const Eigen::VectorXd xr = rep.data.X.row(r).transpose();
    gp::predict_mean(rep.model, ws, xr, mu);
    err.row(r) = (mu - rep.data.Y.row(r).transpose()).transpose();
  }
  rep.fit_rms_error = rms_cols(err);
  {
    std::ostringstream os;
    os << "GP (" << gp::to_string(fo.sparse) << "): N = " << rep.train.X.rows() << " rows";
    for (int c = 0; c < rep.model.num_outputs(); ++c) {
      const gp::ChannelHyper& h = rep.model.hyper(c);
      os << "\n  " << rep.model.output_names()[c] << ": M = " << rep.model.num_basis(c) << ", sf2 = " << h.signal_var
         << ", noise = " << h.noise_var << ", l = [" << h.lengthscales.transpose() << "], RMS error " << rep.fit_rms_error[c]
         << " of RMS target " << rep.target_rms[c];
    }
    os << "\n  training " << rep.train_seconds << " s wall";
    say(os.str());
  }
  return rep;
}

}  // namespace peic::experiment
