// The learning pipeline: collection, Savitzky-Golay qdd, H^e targets, GP fit.
// See include/peic/experiment/learning.hpp.
#include "peic/experiment/learning.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "peic/core/error.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/control/gp_residual.hpp"
#include "peic/control/local_gp_residual.hpp"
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
  std::vector<int> rows(static_cast<std::size_t>(max_rows));
  for (int r = 0; r < max_rows; ++r)
    rows[static_cast<std::size_t>(r)] = static_cast<int>(std::floor((r + 0.5) * double(R) / max_rows));
  return select_rows(d, rows);
}

LearningData select_rows(const LearningData& d, const std::vector<int>& rows) {
  LearningData s;
  s.input_names = d.input_names;
  s.output_names = d.output_names;
  const Eigen::Index R = static_cast<Eigen::Index>(rows.size());
  s.t.resize(R);
  s.X.resize(R, d.X.cols());
  s.Y.resize(R, d.Y.cols());
  s.qdd_true.resize(R, d.qdd_true.cols());
  for (Eigen::Index r = 0; r < R; ++r) {
    const int k = rows[static_cast<std::size_t>(r)];
    if (k < 0 || k >= d.X.rows()) throw Error("select_rows: row index out of range");
    s.t[r] = d.t[k];
    s.X.row(r) = d.X.row(k);
    s.Y.row(r) = d.Y.row(k);
    s.qdd_true.row(r) = d.qdd_true.row(k);
  }
  return s;
}

HoldoutSplit holdout_split(const Eigen::VectorXd& t, double block_s, int every, double guard_s) {
  if (!(block_s > 0) || !std::isfinite(block_s) || every < 2 || !(guard_s >= 0) || !std::isfinite(guard_s))
    throw Error("holdout_split: need block_s > 0, every >= 2 and guard_s >= 0");
  const Eigen::Index R = t.size();
  for (Eigen::Index r = 1; r < R; ++r)
    if (!(t[r] > t[r - 1])) throw Error("holdout_split: the sample times must be increasing");
  HoldoutSplit sp;
  if (R == 0) return sp;
  std::vector<char> held(static_cast<std::size_t>(R), 0);
  for (Eigen::Index r = 0; r < R; ++r) {
    // a small tolerance keeps a row exactly on a block boundary out of the earlier block
    const long b = static_cast<long>(std::floor((t[r] - t[0]) / block_s + 1e-9));
    held[static_cast<std::size_t>(r)] = (b % every == every - 1) ? 1 : 0;
  }
  // distance in time to the nearest held-out row, both directions (two sweeps)
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(static_cast<std::size_t>(R), inf);
  double last = -inf;
  for (Eigen::Index r = 0; r < R; ++r) {
    if (held[static_cast<std::size_t>(r)]) last = t[r];
    dist[static_cast<std::size_t>(r)] = t[r] - last;
  }
  last = inf;
  for (Eigen::Index r = R - 1; r >= 0; --r) {
    if (held[static_cast<std::size_t>(r)]) last = t[r];
    dist[static_cast<std::size_t>(r)] = std::min(dist[static_cast<std::size_t>(r)], last - t[r]);
  }
  long last_block = -1;
  for (Eigen::Index r = 0; r < R; ++r) {
    const std::size_t i = static_cast<std::size_t>(r);
    if (held[i]) {
      const long b = static_cast<long>(std::floor((t[r] - t[0]) / block_s + 1e-9));
      if (b != last_block) ++sp.blocks;
      last_block = b;
    }
    if (held[i]) sp.validation.push_back(int(r));
    else if (dist[i] <= guard_s + 1e-12) ++sp.guard_rows;
    else sp.train.push_back(int(r));
  }
  return sp;
}

// ---- the pipeline -----------------------------------------------------------

std::unique_ptr<DynamicsModel> nominal_model_of(const ExperimentConfig& cfg) {
  if (cfg.controller.model == ControllerModelKind::kPhysical || cfg.controller.nominal.empty())
    throw FileError(cfg.run().path, "controller.nominal: learning needs a nominal model (controller.model: gp or nominal)");
  return control::make_nominal(cfg.controller);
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

Eigen::VectorXd validation_bounds(const ExperimentConfig& cfg, const std::vector<double>& override_bounds) {
  const int N = cfg.run().n + cfg.run().m;
  const std::vector<double>& b = !override_bounds.empty() ? override_bounds : cfg.excitation.validation.max_error;
  const std::string where = !override_bounds.empty() ? std::string("the validation bound")
                                                      : cfg.run().path + ": excitation.validation.max_error";
  if (b.size() > 1 && int(b.size()) != N)
    throw Error(where + ": expected one value or " + std::to_string(N) + " (one per channel), got " +
                std::to_string(b.size()));
  for (double v : b)
    if (!(v >= 0) || !std::isfinite(v)) throw Error(where + ": each bound must be finite and >= 0");
  if (b.empty()) return Eigen::VectorXd::Constant(N, kDefaultMaxValidationError);
  if (b.size() == 1) return Eigen::VectorXd::Constant(N, b[0]);
  return Eigen::Map<const Eigen::VectorXd>(b.data(), N);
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

std::string fmt(double v, int precision = 3) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

/// err / target, with 0 / 0 = 0 and e / 0 = inf.
double relative(double err, double target) {
  if (target > 0) return err / target;
  return err > 0 ? std::numeric_limits<double>::infinity() : 0.0;
}

}  // namespace

namespace {
/// RMS(mean(x) - y) per channel over the rows of d, for either kind of model.
template <class Model, class Workspace>
Eigen::VectorXd rms_error_of(const Model& model, const LearningData& d) {
  const int N = model.num_outputs();
  if (d.Y.cols() != N || d.X.cols() != model.input_dim())
    throw Error("rms_error: the data do not fit the model's inputs and outputs");
  Workspace ws(model);
  Eigen::MatrixXd err(d.X.rows(), N);
  Eigen::VectorXd mu(N);
  for (Eigen::Index r = 0; r < d.X.rows(); ++r) {
    const Eigen::VectorXd xr = d.X.row(r).transpose();
    gp::predict_mean(model, ws, xr, mu);
    err.row(r) = (mu - d.Y.row(r).transpose()).transpose();
  }
  return rms_cols(err);
}
}  // namespace

Eigen::VectorXd rms_error(const gp::GpModel& model, const LearningData& d) {
  return rms_error_of<gp::GpModel, gp::GpWorkspace>(model, d);
}

Eigen::VectorXd rms_error(const gp::LocalGpModel& model, const LearningData& d) {
  return rms_error_of<gp::LocalGpModel, gp::LocalGpWorkspace>(model, d);
}

namespace {

/// The collection reference: excitation.reference, else the trajectory x reference_scale; with
/// this experiment's ramp.
control::Trajectory collection_reference(const ExperimentConfig& cfg) {
  const ExcitationConfig& x = cfg.excitation;
  control::Trajectory t;
  if (!x.reference.empty()) {
    t = control::Trajectory(x.reference);
  } else {
    std::vector<control::SumOfSines> ref = cfg.controller.trajectory.coordinates();
    for (auto& c : ref) {
      c.offset *= x.reference_scale;
      for (auto& term : c.terms) term.amplitude *= x.reference_scale;
    }
    t = control::Trajectory(ref);
  }
  t.set_ramp(cfg.controller.trajectory.ramp());
  return t;
}

/// The stabilizer of a closed_loop collection (excitation.stabilizer) on this experiment's robot,
/// tracking the collection reference with this experiment's input limits.
control::ControllerStack make_stabilizer(const ExperimentConfig& cfg, const std::string& repo_root) {
  const ExcitationConfig& x = cfg.excitation;
  const std::string stab_path = resolve_data_path(repo_root, x.stabilizer);
  ExperimentConfig stab = load_experiment_config(stab_path);
  // The same robot: the same built-in name, or robot files of the same name (two paths may name one file).
  const RobotDescription &a = stab.run().description, &b = cfg.run().description;
  if (a.robot != b.robot || a.source.empty() != b.source.empty())
    throw FileError(cfg.run().path, "excitation.stabilizer: " + stab_path + " is for robot " + a.robot +
                                        (a.source.empty() ? "" : " (" + a.source + ")") + ", not " + b.robot +
                                        (b.source.empty() ? "" : " (" + b.source + ")"));
  if (stab.controller.model == ControllerModelKind::kGp)
    throw FileError(cfg.run().path, "excitation.stabilizer: the stabilizing controller must not itself need a GP model");
  if (std::abs(stab.run().rate_hz - cfg.run().rate_hz) > 1e-9)
    throw FileError(cfg.run().path, "excitation.stabilizer: rate_hz differs from this experiment's");
  stab.controller.trajectory = collection_reference(cfg);
  stab.controller.run.input_limits = cfg.run().input_limits;
  // no wall-clock budget for the stabilizer's BEM: the collection (and so the model) is
  // then deterministic; the iteration cap still applies
  stab.controller.bem.time_budget_s = 0.0;
  return control::make_controller(stab.controller, repo_root);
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
  control::ControllerStack s = make_stabilizer(cfg, repo_root);
  return run_closed_loop(plant, sensors, *s.controller, opt);
}

namespace {
/// The training rows of rep as the fit saw them (qdd inputs a channel does not use zeroed)
/// and those inputs; throws unless every channel uses the same inputs.
Eigen::MatrixXd fit_rows(const LearningReport& rep, std::vector<int>& masked) {
  const int N = static_cast<int>(rep.qdd_used.size());
  for (int c = 1; c < N; ++c)
    if (rep.qdd_used[c] != rep.qdd_used[0])
      throw Error("refit: the channels use different qdd inputs (qdd_inputs: own); refit needs auto or all");
  Eigen::MatrixXd Xc = rep.train.X;
  masked.clear();
  for (int i = 0; i < N; ++i)
    if (std::find(rep.qdd_used[0].begin(), rep.qdd_used[0].end(), i) == rep.qdd_used[0].end()) {
      masked.push_back(2 * N + i);
      Xc.col(2 * N + i).setZero();
    }
  return Xc;
}

/// The fit options of a refit: the config's, rep.model's hyperparameters fixed, M basis points.
gp::FitOptions refit_options(const LearningReport& rep, const ExperimentConfig& cfg, int M, std::uint64_t seed) {
  gp::FitOptions fo = fit_options(cfg, seed);
  fo.num_basis = M;
  fo.optimize = false;
  fo.input_names = rep.data.input_names;
  fo.output_names = rep.data.output_names;
  for (int c = 0; c < rep.model.num_outputs(); ++c) fo.initial_hyper.push_back(rep.model.hyper(c));
  return fo;
}
}  // namespace

gp::GpModel refit(const LearningReport& rep, const ExperimentConfig& cfg, int M, std::uint64_t seed) {
  std::vector<int> masked;
  const Eigen::MatrixXd Xc = fit_rows(rep, masked);
  gp::FitOptions fo = refit_options(rep, cfg, M, seed);
  if (fo.sparse != gp::SparseMethod::kNone) fo.num_basis = std::min<int>(M, static_cast<int>(Xc.rows()));
  const gp::GpModel m = gp::fit(Xc, rep.train.Y, fo);
  return masked.empty() ? m : mask_inputs(m, masked);
}

gp::LocalGpModel refit_local(const LearningReport& rep, const ExperimentConfig& cfg, int M, int K, int L,
                             std::uint64_t seed) {
  std::vector<int> masked;
  const Eigen::MatrixXd Xc = fit_rows(rep, masked);
  const int N = rep.model.num_outputs();
  gp::LocalFitOptions lf;
  lf.num_experts = K;
  lf.active_experts = L;
  for (int i = 0; i < 2 * N; ++i) lf.gate_inputs.push_back(i);  // regions of (q, qd)
  lf.seed = seed;
  lf.expert = refit_options(rep, cfg, M, seed);
  const gp::LocalGpModel fitted = gp::fit_local(Xc, rep.train.Y, lf);
  std::vector<gp::GpModel> experts;
  for (const gp::GpModel& e : fitted.experts()) experts.push_back(masked.empty() ? e : mask_inputs(e, masked));
  return gp::LocalGpModel(fitted.centers(), fitted.gate_scale(), std::move(experts), fitted.active_experts());
}

namespace {

using Say = std::function<void(const std::string&)>;

TargetOptions target_options(const ExperimentConfig& cfg) {
  const ExcitationConfig& x = cfg.excitation;
  TargetOptions to;
  to.rate_hz = cfg.run().rate_hz;
  to.savgol_window_s = x.savgol_window_s;
  to.savgol_order = x.savgol_order;
  to.settle_s = x.settle_s;
  return to;
}

/// Steps 4-5 on rep.data (rep.collection: the collection run the messages name): the held-out
/// split, the fits and their validation; rep.model is the validated model. Throws FitRefused.
void fit_and_validate(const ExperimentConfig& cfg, const LearnOptions& lo, LearningReport& rep, const Say& say) {
  const ExcitationConfig& x = cfg.excitation;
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
    if (rep.qdd_rms.allFinite())
      for (int i = 0; i < N; ++i) os << " " << rep.qdd_rms_error[i] << "/" << rep.qdd_rms[i];
    else
      os << " not known (a recorded run has no true qdd)";
    say(os.str());
  }

  // Held-out validation rows: contiguous blocks (neighbouring rows are strongly
  // correlated; a random row split would validate on the training data's neighbours),
  // with a guard of one Savitzky-Golay window (2 h samples) on either side.
  const ValidationConfig& vc = x.validation;
  ValidationReport& vr = rep.validation_report;
  vr.block_s = vc.block_s;
  vr.every = vc.every;
  vr.bound = validation_bounds(cfg, lo.max_validation_error);
  const int attempts = lo.attempts > 0 ? lo.attempts : vc.attempts;
  const HoldoutSplit split = holdout_split(rep.data.t, vc.block_s, vc.every, 2.0 * rep.half_window / cfg.run().rate_hz);
  vr.train_rows = int(split.train.size());
  vr.validation_rows = int(split.validation.size());
  vr.guard_rows = split.guard_rows;
  vr.blocks = split.blocks;
  vr.min_blocks = lo.min_validation_blocks;
  if (lo.min_validation_blocks < 1) throw Error("learning: min_validation_blocks must be >= 1");
  {
    std::ostringstream os;
    os << "validation split: " << vc.block_s << " s of every " << vc.every * vc.block_s << " s held out: " << vr.train_rows
       << " training, " << vr.validation_rows << " held-out (" << split.blocks << " blocks), " << vr.guard_rows
       << " guard rows";
    say(os.str());
  }
  rep.validation = select_rows(rep.data, split.validation);
  vr.target_rms = rms_cols(rep.validation.Y);
  vr.error = Eigen::VectorXd::Constant(N, std::numeric_limits<double>::quiet_NaN());
  vr.attempts = Eigen::VectorXi::Zero(N);
  vr.seed.assign(N, 0);
  if (split.blocks < lo.min_validation_blocks) {
    std::ostringstream os;
    os << "the usable rows (" << fmt(rep.data.t[R - 1] - rep.data.t[0]) << " s) hold out only " << split.blocks
       << " block" << (split.blocks == 1 ? "" : "s") << " of " << fmt(vc.block_s) << " s (" << vr.validation_rows
       << " rows); validating a fit needs at least " << lo.min_validation_blocks
       << " (1-2 s of held-out data did not tell fits that fell from fits that held). The GP model is refused"
          " without a fit.";
    if (rep.collection.failed)
      os << " The collection run failed at t = " << fmt(rep.collection.fail_time) << " s (" << rep.collection.fail_reason
         << "): lower the excitation or use a stronger stabilizer so that it runs at least "
         << fmt(vc.block_s * vc.every * lo.min_validation_blocks) << " s.";
    else
      os << " Collect at least " << fmt(vc.block_s * vc.every * lo.min_validation_blocks)
         << " s (excitation.duration_s, --duration) or hold out shorter blocks (excitation.validation).";
    throw FitRefused(os.str(), vr);
  }
  if (int(split.train.size()) < min_rows)
    throw Error("learning: the held-out split (" + fmt(vc.block_s) + " s of every " + fmt(vc.every * vc.block_s) +
                " s) leaves " + std::to_string(split.train.size()) + " training and " +
                std::to_string(split.validation.size()) + " validation rows of " + std::to_string(R) +
                " (need " + std::to_string(min_rows) + ")" +
                (rep.collection.failed ? "; the collection run failed: " + rep.collection.fail_reason +
                                             " -- lower the excitation or use a stronger stabilizer"
                                       : std::string(" -- collect longer or change excitation.validation")));
  rep.train = subsample(select_rows(rep.data, split.train), x.max_points);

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
  gp::FitOptions fo0 = fit_options(cfg, lo.seed);
  fo0.input_names = rep.data.input_names;
  fo0.log = lo.log;
  if (fo0.sparse != gp::SparseMethod::kNone && rep.train.X.rows() < fo0.num_basis) fo0.num_basis = int(rep.train.X.rows());
  bool same_inputs = true;
  for (int c = 1; c < N; ++c) same_inputs = same_inputs && rep.qdd_used[c] == rep.qdd_used[0];

  // One fit of every channel from `seed` with `restarts` starts. Channel c's fit depends
  // only on its rows, its inputs and seed + 7919 c (gp::fit), so channels of different
  // attempts (same rows, same inputs, same offsets) can be combined into one model.
  auto fit_all = [&](std::uint64_t seed, int restarts) {
    gp::FitOptions fo = fo0;
    fo.seed = seed;
    fo.restarts = restarts;
    std::vector<gp::GpChannel> channels;
    gp::GpModelMeta meta;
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
      fo.seed = seed + 7919u * static_cast<std::uint64_t>(c);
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
    return gp::GpModel(std::move(meta), std::move(channels));
  };

  auto t0 = std::chrono::steady_clock::now();
  // Attempt a: seed + a kRefitSeedStride (another hyperparameter subset, so other
  // inducing inputs, and other random starts) and restarts + a; only channels still
  // beyond their bound are taken from it.
  std::vector<bool> pass(N, false);
  gp::GpModelMeta meta;
  std::vector<gp::GpChannel> kept(N);
  for (int a = 0; a < attempts; ++a) {
    const std::uint64_t seed = lo.seed + kRefitSeedStride * static_cast<std::uint64_t>(a);
    const gp::GpModel ma = fit_all(seed, x.restarts + a);
    if (a == 0) meta = ma.meta();
    const Eigen::VectorXd e = rms_error(ma, rep.validation);
    Eigen::VectorXd rel = Eigen::VectorXd::Constant(N, std::numeric_limits<double>::quiet_NaN());
    std::ostringstream os;
    os << "validation, fit " << a + 1 << " of at most " << attempts << " (seed " << seed << ", restarts "
       << x.restarts + a << "):";
    for (int c = 0; c < N; ++c) {
      if (pass[c]) continue;
      rel[c] = relative(e[c], vr.target_rms[c]);
      // the best fit so far is kept (a refused model reports its best error)
      if (a == 0 || rel[c] < vr.error[c]) {
        kept[c] = ma.channel(c);
        vr.error[c] = rel[c];
        vr.seed[c] = seed;
      }
      vr.attempts[c] = a + 1;
      pass[c] = rel[c] <= vr.bound[c];
      os << " " << rep.data.output_names[c] << " " << fmt(rel[c]) << " of its RMS target (bound " << fmt(vr.bound[c])
         << (pass[c] ? ", ok)" : ", BEYOND)");
    }
    say(os.str());
    vr.attempt_errors.push_back(rel);
    if (std::all_of(pass.begin(), pass.end(), [](bool p) { return p; })) break;
  }
  vr.accepted = std::all_of(pass.begin(), pass.end(), [](bool p) { return p; });
  rep.train_seconds = seconds_since(t0);
  if (!vr.accepted) {
    std::ostringstream os;
    bool first = true;
    for (int c = 0; c < N; ++c) {
      if (pass[c]) continue;
      os << (first ? "channel " : " Channel ") << rep.data.output_names[c] << ": the RMS error of its GP on the "
         << vr.validation_rows << " held-out rows (" << fmt(vc.block_s) << " s of every " << fmt(vc.every * vc.block_s)
         << " s, never trained on) is " << fmt(vr.error[c]) << " of the channel's RMS target there (" << fmt(vr.target_rms[c])
         << "), beyond the bound " << fmt(vr.bound[c]) << ", after " << vr.attempts[c] << " fit"
         << (vr.attempts[c] > 1 ? "s" : "") << " (errors";
      for (const Eigen::VectorXd& ae : vr.attempt_errors) os << " " << fmt(ae[c]);
      os << ").";
      first = false;
    }
    os << " The GP model is refused: a controller using it may lose its balance. What to try: more fits"
          " (excitation.validation.attempts, or another --seed), a larger GP (excitation.num_basis, max_points),"
          " a longer or richer excitation (excitation.duration_s, excitation.input) so that the data cover the"
          " motion; a larger bound (excitation.validation.max_error, peic_learn --max-validation-error) accepts"
          " a fit that did not generalize to the held-out rows.";
    throw FitRefused(os.str(), vr);
  }
  rep.model = gp::GpModel(std::move(meta), std::move(kept));

  // fit quality over the training rows (not held out)
  const LearningData train_rows = select_rows(rep.data, split.train);
  rep.fit_rms_error = rms_error(rep.model, train_rows);
  if (x.experts > 1) {
    // Local experts (gp/local.hpp) over regions of (q, qd): the validated channels'
    // hyperparameters, num_basis inducing points per expert, the same rows and masks.
    if (!same_inputs)
      throw Error(cfg.run().path + ": excitation.experts needs every channel on the same inputs (qdd_inputs: auto or all)");
    t0 = std::chrono::steady_clock::now();
    const int L = std::min(x.active_experts, x.experts);
    rep.local = std::make_shared<const gp::LocalGpModel>(refit_local(rep, cfg, x.num_basis, x.experts, L, lo.seed));
    rep.local_validation_error = rms_error(*rep.local, rep.validation);
    rep.train_seconds += seconds_since(t0);
    std::ostringstream os;
    os << "local GP experts: K = " << x.experts << ", L = " << L << ", M = " << x.num_basis
       << " per expert; validation";
    bool ok = true;
    for (int c = 0; c < N; ++c) {
      rep.local_validation_error[c] = relative(rep.local_validation_error[c], vr.target_rms[c]);
      ok = ok && rep.local_validation_error[c] <= vr.bound[c];
      os << " " << rep.data.output_names[c] << " " << fmt(rep.local_validation_error[c]) << " (single GP "
         << fmt(vr.error[c]) << ", bound " << fmt(vr.bound[c]) << ")";
    }
    say(os.str());
    if (!ok)
      throw FitRefused("the local GP experts' error on the held-out rows is beyond the validation bound on some channel"
                       " (" + os.str() + "). Fewer experts (excitation.experts), more basis points per expert"
                       " (excitation.num_basis) or more data (excitation.max_points) may fit.", vr);
  }
  {
    std::ostringstream os;
    os << "GP (" << gp::to_string(fo0.sparse) << "): N = " << rep.train.X.rows() << " rows";
    for (int c = 0; c < rep.model.num_outputs(); ++c) {
      const gp::ChannelHyper& h = rep.model.hyper(c);
      os << "\n  " << rep.model.output_names()[c] << ": M = " << rep.model.num_basis(c) << ", sf2 = " << h.signal_var
         << ", noise = " << h.noise_var << ", l = [" << h.lengthscales.transpose() << "], RMS error " << rep.fit_rms_error[c]
         << " (training rows) of RMS target " << rep.target_rms[c] << "; validation " << fmt(vr.error[c]) << " of "
         << fmt(vr.target_rms[c]) << " (fit " << vr.attempts[c] << ", seed " << vr.seed[c] << ")";
    }
    os << "\n  training " << rep.train_seconds << " s wall";
    say(os.str());
  }
}

}  // namespace

namespace {

/// The excitation with every term's phase shifted by a draw of `seed` (seed 0: as configured).
std::vector<control::SumOfSines> shifted_phases(std::vector<control::SumOfSines> input, unsigned seed) {
  if (seed == 0) return input;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 2.0 * M_PI);
  for (auto& c : input)
    for (auto& t : c.terms) t.phase += U(rng);
  return input;
}

/// The targets of several collection runs as one data set: each run filtered on its own (no
/// Savitzky-Golay window spans two runs), its times shifted past the run before.
LearningData episodes_data(const std::vector<RunLog>& logs, const DynamicsModel& nominal, TargetOptions to,
                           double drop_before_failure_s) {
  to.drop_before_failure_s = drop_before_failure_s;
  std::vector<LearningData> parts;
  Eigen::Index rows = 0;
  double offset = 0.0;
  for (const RunLog& log : logs) {
    if (log.steps < 4) continue;
    LearningData d = make_training_data(log, nominal, to);
    d.t.array() += offset;
    offset += log.t[log.steps - 1] + 2.0 / to.rate_hz;
    rows += d.X.rows();
    parts.push_back(std::move(d));
  }
  if (parts.empty()) return make_training_data(logs.back(), nominal, to);
  LearningData all;
  all.input_names = parts[0].input_names;
  all.output_names = parts[0].output_names;
  all.t.resize(rows);
  all.X.resize(rows, parts[0].X.cols());
  all.Y.resize(rows, parts[0].Y.cols());
  all.qdd_true.resize(rows, parts[0].qdd_true.cols());
  Eigen::Index r = 0;
  for (const LearningData& d : parts) {
    const Eigen::Index k = d.X.rows();
    all.t.segment(r, k) = d.t;
    all.X.middleRows(r, k) = d.X;
    all.Y.middleRows(r, k) = d.Y;
    all.qdd_true.middleRows(r, k) = d.qdd_true;
    r += k;
  }
  return all;
}

/// LearnOptions::rounds > 1 (learning.hpp, "Rounds"): episodes from rest under the stabilizer,
/// then under the experiment's own controller with the last validated GP, each round relearned
/// on every episode so far and validated.
LearningReport bootstrap(const ExperimentConfig& cfg0, const std::string& repo_root, const LearnOptions& lo,
                         const DynamicsModel& nominal, const Say& say) {
  const ExcitationConfig& x = cfg0.excitation;
  if (x.mode != "closed_loop")
    throw FileError(cfg0.run().path, "excitation.mode: rounds need a closed_loop collection (its stabilizer holds the first)");
  if (lo.max_episodes < 1) throw Error("learning: max_episodes must be >= 1");
  if (cfg0.controller.law == control::ControlLaw::kLqr)
    throw FileError(cfg0.run().path, "controller.law: rounds collect under the experiment's EIC/PEIC with its GP");
  ExperimentConfig cfg = cfg0;
  if (!lo.plant_model.empty()) {
    cfg.plant.mjcf = lo.plant_model;
    say("collection plant: " + resolve_data_path(repo_root, cfg.plant.mjcf));
  }
  sim::MujocoPlant plant = sim::make_plant(cfg.plant, repo_root);
  sim::SensorModel sensors(cfg.plant.sensors);
  const RobotDescription& rd = cfg.run().description;
  const int n = rd.num_actuated, N = rd.dof(), m = N - n;
  const double T = 1.0 / cfg.run().rate_hz, limit = cfg.run().balance_loss_limit;
  // the back-off: the excitation's scale falls linearly from 1 at half the margin left to 0 at
  // the limit -- of each joint's range, of the balance (|q_u|) and of the BEM error (|e_u|, against
  // the balance limit) -- and recovers at most 1 per second
  std::vector<double> lo_r(N, -std::numeric_limits<double>::infinity()), hi_r(N, std::numeric_limits<double>::infinity());
  for (int i = 0; i < N; ++i) plant.joint_range(i, lo_r[i], hi_r[i]);
  const Eigen::MatrixXd Jinv = rd.model_from_joint.size() > 0 ? rd.model_from_joint : Eigen::MatrixXd::Identity(N, N);
  double scale_now = 1.0;
  RunOptions base = run_options(cfg);
  base.stop_on_failure = true;
  base.excitation_scale = [&](const Eigen::VectorXd& th, const control::ControllerData& d) {
    double margin = 1.0;
    for (int i = 0; i < N; ++i)
      if (std::isfinite(lo_r[i]) && std::isfinite(hi_r[i]) && hi_r[i] > lo_r[i])
        margin = std::min(margin, 1.0 - std::abs(th[i] - 0.5 * (hi_r[i] + lo_r[i])) / (0.5 * (hi_r[i] - lo_r[i])));
    const Eigen::VectorXd q = Jinv * th;
    margin = std::min(margin, 1.0 - q.tail(m).cwiseAbs().maxCoeff() / limit);
    if (d.e_u.size() == m) margin = std::min(margin, 1.0 - Eigen::VectorXd(d.e_u).cwiseAbs().maxCoeff() / limit);
    const double target = std::clamp(margin / kBackoffMargin, 0.0, 1.0);
    scale_now = std::min(target, scale_now + T);
    return scale_now;
  };
  const TargetOptions to = target_options(cfg);
  const int half_window = savgol_half_window(x.savgol_window_s, cfg.run().rate_hz, x.savgol_order);
  std::vector<RunLog> logs;
  LearningReport accepted;
  bool have = false;
  std::vector<RoundReport> rounds;
  // the round r + 1 collection under round r's model is that model's closed-loop check: a model
  // is returned only once a collection under it ran its whole duration
  for (int r = 1; r <= lo.rounds; ++r) {
    // the round's controller: the stabilizer, then the experiment's controller with the last model
    control::ControllerStack stab;
    std::unique_ptr<gp::GpModel> gpm;  // copies: the round's refit replaces `accepted`
    std::shared_ptr<const gp::LocalGpModel> local;
    std::unique_ptr<control::ResidualModel> residual;
    std::unique_ptr<control::BalanceController> own;
    control::BalanceController* ctl = nullptr;
    RoundReport rr;
    rr.round = r;
    if (r == 1) {
      stab = make_stabilizer(cfg, repo_root);
      ctl = stab.controller.get();
      rr.controller = "stabilizer " + x.stabilizer;
    } else {
      // the model the round would write: the local experts (excitation.experts > 1) or the single GP
      if (accepted.local) {
        local = accepted.local;
        residual = std::make_unique<control::LocalGpResidual>(*local, N, cfg.controller.gp_linear_qdd);
      } else {
        gpm = std::make_unique<gp::GpModel>(accepted.model);
        residual = std::make_unique<control::GpResidual>(*gpm, N, cfg.controller.gp_linear_qdd);
      }
      control::ControllerConfig cc = cfg.controller.controller_config();
      cc.reference = collection_reference(cfg);
      cc.bem.time_budget_s = 0.0;
      const control::RobotModel rm(nominal, residual.get());
      if (cfg.controller.law == control::ControlLaw::kEic) own = std::make_unique<control::EicController>(rm, cc);
      else own = std::make_unique<control::PeicController>(rm, cc);
      ctl = own.get();
      rr.controller = std::string(to_string(cfg.controller.law)) + " with the round " + std::to_string(r - 1) + " GP";
    }
    double usable = 0.0, applied = 0.0;
    long samples = 0;
    for (int e = 0; e < lo.max_episodes && usable < x.duration_s - 1e-9; ++e) {
      RunOptions opt = base;
      opt.duration_s = lo.duration_s > 0 ? lo.duration_s : x.duration_s;
      opt.excitation = shifted_phases(x.input, static_cast<unsigned>(r == 1 && e == 0 ? 0 : 1000 * r + e));
      scale_now = 1.0;
      RunLog log = run_closed_loop(plant, sensors, *ctl, opt);
      const double len = log.failed ? log.fail_time : opt.duration_s;
      usable += std::max(0.0, len - (log.failed ? kEpisodeDropBeforeFailure : 0.0) - x.settle_s);
      for (int k = 0; k < log.steps; ++k)
        for (int i = 0; i < n; ++i) {
          double xv, xd, xdd;
          opt.excitation[i].eval(log.t[k], xv, xd, xdd);
          if (xv != 0.0) {
            applied += log.excitation(k, i) / xv;
            ++samples;
          }
        }
      ++rr.episodes;
      rr.seconds += len;
      if (log.failed) ++rr.failed_episodes;
      const bool complete = !log.failed;
      logs.push_back(std::move(log));
      if (complete) {
        rr.completed = true;
        break;
      }
    }
    rr.mean_excitation_scale = samples > 0 ? applied / samples : 1.0;
    {
      std::ostringstream os;
      os << "round " << r << " (" << rr.controller << "): " << rr.episodes << " episode" << (rr.episodes == 1 ? "" : "s")
         << ", " << fmt(rr.seconds) << " s, " << rr.failed_episodes << " ended at a limit"
         << (rr.completed ? ", the last ran its whole duration" : "") << "; excitation applied at "
         << fmt(rr.mean_excitation_scale) << " of its amplitude on average (back-off)";
      say(os.str());
    }
    if (r >= 2 && rr.completed) {  // round r - 1's model held the plant for the whole collection
      rounds.push_back(rr);
      say("round " + std::to_string(r) + ": the round " + std::to_string(r - 1) +
          " model held the plant for the whole collection (its closed-loop check); it is the model");
      accepted.rounds = rounds;
      return accepted;
    }
    if (r == lo.rounds) {  // no round left to check a refit in
      rounds.push_back(rr);
      break;
    }
    LearningReport rep;
    rep.collection = logs.back();
    rep.half_window = half_window;
    rep.data = episodes_data(logs, nominal, to, kEpisodeDropBeforeFailure);
    try {
      fit_and_validate(cfg, lo, rep, say);
      rr.accepted = true;
      rr.validation_error = rep.validation_report.error;
      accepted = std::move(rep);
      have = true;
    } catch (const FitRefused& f) {
      rr.validation_error = f.report().error;
      rounds.push_back(rr);
      if (!have) throw;
      say("round " + std::to_string(r) + ": the refit was refused; round " + std::to_string(r - 1) +
          "'s model is checked again in the next round");
      continue;
    }
    rounds.push_back(rr);
  }
  // no model passed its closed-loop check
  ValidationReport vr = have ? accepted.validation_report : ValidationReport{};
  vr.accepted = false;
  std::ostringstream os;
  os << "after " << lo.rounds << " rounds no learned model held the plant for a whole collection under the"
     << " experiment's own controller (its closed-loop check; the last fell at t = " << fmt(logs.back().fail_time)
     << " s: " << logs.back().fail_reason << "). The GP model is refused: the data may fit, but these gains do not"
     << " hold the learned plant. What to try: more rounds (--rounds), other gains (peic_design), a gentler"
     << " collection reference (excitation.reference_scale).";
  throw FitRefused(os.str(), vr);
}

}  // namespace

LearningReport learn(const ExperimentConfig& cfg, const std::string& repo_root, const LearnOptions& lo) {
  auto say = [&](const std::string& s) {
    if (lo.log) lo.log(s);
  };
  const ExcitationConfig& x = cfg.excitation;
  if (!x.present) throw FileError(cfg.run().path, "excitation: missing section (the learning pipeline needs it)");
  const std::unique_ptr<DynamicsModel> nominal = nominal_model_of(cfg);

  if (lo.rounds > 1 && !lo.recorded) return bootstrap(cfg, repo_root, lo, *nominal, say);
  LearningReport rep;
  auto t0 = std::chrono::steady_clock::now();
  if (lo.recorded) {
    rep.collection = *lo.recorded;
    if (rep.collection.n != cfg.run().description.num_actuated ||
        rep.collection.n + rep.collection.m != cfg.run().description.dof())
      throw Error("learning: the recorded run does not fit robot " + cfg.run().robot);
  } else if (!lo.plant_model.empty()) {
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
    if (lo.recorded)
      os << "recorded run: ";
    else
      os << "collection (" << x.mode << (x.mode == "closed_loop" ? ", stabilizer " + x.stabilizer : std::string())
         << "): ";
    os << rep.collection.steps << " samples (" << rep.collection.steps / cfg.run().rate_hz << " s)";
    if (rep.collection.failed) os << ", FAILED at t = " << rep.collection.fail_time << " s: " << rep.collection.fail_reason;
    os << ", " << rep.collect_seconds << " s wall";
    say(os.str());
  }

  rep.half_window = savgol_half_window(x.savgol_window_s, cfg.run().rate_hz, x.savgol_order);
  rep.data = make_training_data(rep.collection, *nominal, target_options(cfg));
  fit_and_validate(cfg, lo, rep, say);
  return rep;
}

}  // namespace peic::experiment
