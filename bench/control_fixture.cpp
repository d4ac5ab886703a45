#include "control_fixture.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>

#include "peic/control/gp_residual.hpp"
#include "peic/dynamics/nominal_models.hpp"
#include "peic/experiment/learning.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"
#include "peic/sim/sensors.hpp"

namespace peic::bench {

namespace {

constexpr int kBasis = 256;       // M per channel
constexpr int kTrainRows = 1500;  // rows given to gp::fit
constexpr double kRunSeconds = 30.0;
constexpr double kSettleSeconds = 0.0;  // the start (from rest) is where the loop begins: keep it

struct CaseSpec {
  const char* config;      // the benchmarked controller's experiment
  const char* stabilizer;  // physical-model controller recording the GP data and the fallback replay
  bool to_gp = false;      // turn the config's controller into S^gp with `nominal`
  const char* nominal = "";
  const char* gp_config = "";  // to_gp: the robot's GP config, whose BEM-derivative setting is used
};

const std::map<std::string, CaseSpec>& specs() {
  static const std::map<std::string, CaseSpec> s = {
      {"furuta_eic_gp", {"configs/furuta_eic_gp_n1.yaml", "configs/furuta_eic_physical.yaml", false, ""}},
      {"leg_peic_gp", {"configs/leg_peic_physical.yaml", "configs/leg_peic_physical.yaml", true, "leg_nominal",
                       "configs/leg_peic_gp.yaml"}},
      {"leg_eic_model", {"configs/leg_eic_physical.yaml", "configs/leg_peic_physical.yaml", false, ""}},
  };
  return s;
}

experiment::RunLog closed_loop(const ExperimentConfig& cfg, control::BalanceController& c) {
  sim::MujocoPlant plant = sim::make_plant(cfg.plant, repo_root());
  sim::SensorModel sensors(cfg.plant.sensors);
  experiment::RunOptions opt = experiment::run_options(cfg);
  opt.duration_s = kRunSeconds;
  return experiment::run_closed_loop(plant, sensors, c, opt);
}

// x = (q_meas, qd_meas, qdd_true) of the recording; H^e = (D_p qdd + H_p) - (Dbar qdd + Hbar):
// the physical model's inverse dynamics (= B u on the plant, which uses the same URDF data)
// minus the nominal model's, noise-free, so that S^gp ~ the physical model; qdd_u masked.
gp::GpModel fit_residual(const experiment::RunLog& log, const DynamicsModel& nominal, const DynamicsModel& physical,
                         double rate_hz) {
  const int n = log.n, m = log.m, N = n + m;
  const int k0 = static_cast<int>(kSettleSeconds * rate_hz), K = log.steps - k0;
  (void)log.u;
  if (K < 2 * kBasis) throw std::runtime_error("control fixture: the recording run has only " + std::to_string(log.steps) + " steps");
  const int R = std::min(kTrainRows, K);
  Eigen::MatrixXd X(R, 3 * N), Y(R, N);
  VecNd q(N), qd(N), qdd(N), H(N);
  MatNd D(N, N);
  for (int r = 0; r < R; ++r) {
    const int k = k0 + static_cast<int>((static_cast<long>(r) * (K - 1)) / std::max(1, R - 1));
    for (int i = 0; i < N; ++i) {
      q[i] = log.q_meas(k, i);
      qd[i] = log.qd_meas(k, i);
      qdd[i] = log.qdd_true(k, i);
    }
    nominal.mass(q, D);
    nominal.bias(q, qd, H);
    const VecNd tau = D * qdd + H;
    physical.mass(q, D);
    physical.bias(q, qd, H);
    const VecNd tau_p = D * qdd + H;
    for (int i = 0; i < N; ++i) {
      X(r, i) = q[i];
      X(r, N + i) = qd[i];
      X(r, 2 * N + i) = i < n ? qdd[i] : 0.0;  // qdd_u masked (constant), as the learning pipeline
      Y(r, i) = tau_p[i] - tau[i];
    }
  }
  // Fixed hyperparameters: l_i = 3 std of input i (PEIC_BENCH_GP_LSCALE, default 3),
  // sf2 = mean y^2, noise sf2 / 100 (RMS fit error 1-4 % of the target on most channels).
  // Trained ones are longer on some channels, where the greedy subset selection then stops
  // before M (the data are explained): M = 256 is what is to be measured.
  const char* ls = std::getenv("PEIC_BENCH_GP_LSCALE");
  const double lscale = ls ? std::atof(ls) : 3.0;
  gp::FitOptions fo;
  fo.sparse = gp::SparseMethod::kSoD;
  fo.num_basis = kBasis;
  fo.optimize = false;
  for (int c = 0; c < N; ++c) {
    gp::ChannelHyper h;
    h.lengthscales.resize(3 * N);
    for (int i = 0; i < 3 * N; ++i) {
      const double mean = X.col(i).mean();
      const double sd = std::sqrt((X.col(i).array() - mean).square().mean());
      h.lengthscales[i] = sd > 1e-9 ? lscale * sd : 1.0;  // masked columns: any (weight set to 0 below)
    }
    h.signal_var = std::max(Y.col(c).squaredNorm() / R, 1e-12);
    h.noise_var = h.signal_var / 100.0;
    fo.initial_hyper.push_back(h);
  }
  gp::GpModel model = gp::fit(X, Y, fo);
  std::vector<int> masked;
  for (int i = n; i < N; ++i) masked.push_back(2 * N + i);
  model = experiment::mask_inputs(model, masked);
  for (int c = 0; c < model.num_outputs(); ++c)
    if (model.num_basis(c) != kBasis)
      throw std::runtime_error("control fixture: channel " + std::to_string(c) + " has M = " +
                               std::to_string(model.num_basis(c)) + ", not " + std::to_string(kBasis));
  gp::GpWorkspace ws(model);
  Eigen::VectorXd mu(N), xr(3 * N);
  Eigen::VectorXd se = Eigen::VectorXd::Zero(N), sy = Eigen::VectorXd::Zero(N);
  for (int r = 0; r < R; ++r) {
    xr = X.row(r).transpose();
    gp::predict_mean(model, ws, xr, mu);
    se += (mu - Y.row(r).transpose()).cwiseAbs2();
    sy += Y.row(r).transpose().cwiseAbs2();
  }
  std::fprintf(stderr, "[peic_bench] GP fit: RMS error / RMS target per channel:");
  for (int c = 0; c < N; ++c) std::fprintf(stderr, " %.3g/%.3g", std::sqrt(se[c] / R), std::sqrt(sy[c] / R));
  std::fprintf(stderr, "\n");
  return model;
}

control::ControllerStack gp_stack(const ExperimentConfig& cfg, const gp::GpModel& model) {
  control::ControllerStack s;
  s.model = make_nominal_model(cfg.controller.nominal);
  s.gp = std::make_unique<gp::GpModel>(model);
  s.residual = std::make_unique<control::GpResidual>(*s.gp, s.model->dof());
  const control::RobotModel rm(*s.model, s.residual.get());
  if (cfg.controller.law == control::ControlLaw::kEic)
    s.controller = std::make_unique<control::EicController>(rm, cfg.controller.controller_config());
  else
    s.controller = std::make_unique<control::PeicController>(rm, cfg.controller.controller_config());
  return s;
}

std::unique_ptr<ControlFixture> build(const std::string& name) {
  const auto it = specs().find(name);
  if (it == specs().end()) throw std::invalid_argument("unknown control case '" + name + "'");
  const CaseSpec& spec = it->second;
  const auto t0 = std::chrono::steady_clock::now();
  auto f = std::make_unique<ControlFixture>();
  f->name = name;
  f->cfg = load_experiment_config(resolve_data_path(repo_root(), spec.config));
  if (spec.to_gp) {
    f->cfg.controller.model = ControllerModelKind::kGp;
    f->cfg.controller.nominal = spec.nominal;
    f->cfg.controller.run.name = name;
    // the BEM-derivative setting of the robot's GP config (leg: reference, one more BEM solve per step)
    f->cfg.controller.bem_derivative = load_experiment_config(resolve_data_path(repo_root(), spec.gp_config)).controller.bem_derivative;
  }
  const ExperimentConfig stab = load_experiment_config(resolve_data_path(repo_root(), spec.stabilizer));
  experiment::RunLog stab_log;
  control::ControllerStack ss = control::make_controller(stab.controller, repo_root());
  auto record_stabilizer = [&] { stab_log = closed_loop(stab, *ss.controller); };
  if (f->cfg.controller.model == ControllerModelKind::kGp) {
    record_stabilizer();
    const std::unique_ptr<DynamicsModel> nominal = make_nominal_model(f->cfg.controller.nominal);
    f->stack = gp_stack(f->cfg, fit_residual(stab_log, *nominal, *ss.model, stab.run().rate_hz));
  } else {
    f->stack = control::make_controller(f->cfg.controller, repo_root());
  }
  // replay: the benchmarked controller's own closed loop, if it keeps its balance
  experiment::RunLog log = closed_loop(f->cfg, *f->stack.controller);
  f->replay_self = !log.failed;
  if (log.failed) {
    std::fprintf(stderr, "[peic_bench] %s: its own closed loop fell at t = %.2f s (%s); replaying %s's run\n",
                 name.c_str(), log.fail_time, log.fail_reason.c_str(), stab.run().name.c_str());
    if (stab_log.steps == 0) record_stabilizer();
    log = stab_log;
  }
  if (log.steps < 100) throw std::runtime_error("control fixture " + name + ": the closed-loop run fell at once");
  const int N = log.n + log.m;
  f->readings.resize(log.steps);
  for (int k = 0; k < log.steps; ++k) {
    control::SensorReading& r = f->readings[k];
    r.t = log.t[k];
    r.q.resize(N);
    r.qd.resize(N);
    for (int i = 0; i < N; ++i) {
      r.q[i] = log.q_meas(k, i);
      r.qd[i] = log.qd_meas(k, i);
    }
  }
  // BEM inputs as the loop has them: run the controller over the replay once
  control::BalanceController& c = *f->stack.controller;
  c.reset();
  control::Command cmd;
  for (const control::SensorReading& r : f->readings) {
    f->bem_qe0.push_back(c.data().qe);
    c.step(r, r.t, cmd);
    f->bem_q.push_back(r.q);
    f->bem_qd.push_back(r.qd);
    f->bem_v.push_back(c.data().v_ext);
  }
  c.reset();
  f->setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "[peic_bench] %s: %zu replayed states (%s), GP M = %s, setup %.1f s\n", name.c_str(),
               f->readings.size(), f->replay_self ? "own closed loop" : ("the run of " + stab.run().name).c_str(),
               f->stack.gp ? std::to_string(f->stack.gp->max_basis()).c_str() : "-", f->setup_seconds);
  return f;
}

}  // namespace

std::string repo_root() {
  if (const char* e = std::getenv("PEIC_REPO"); e && *e) return e;
  return PEIC_BENCH_REPO;
}

const std::vector<std::string>& control_cases() {
  static const std::vector<std::string> c = {"furuta_eic_gp", "leg_peic_gp", "leg_eic_model"};
  return c;
}

ControlFixture& control_fixture(const std::string& name) {
  static std::map<std::string, std::unique_ptr<ControlFixture>> cache;
  auto& slot = cache[name];
  if (!slot) slot = build(name);
  return *slot;
}

}  // namespace peic::bench
