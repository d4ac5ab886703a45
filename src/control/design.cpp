// Gains designed from the model: see include/peic/control/design.hpp.
#include "peic/control/design.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

namespace peic::control {

void DesignLimits::validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("design limits: ") + what);
  };
  need(disturbance_margin >= 0 && disturbance_margin < 1, "disturbance_margin must be in [0, 1)");
  need(noise_fraction > 0 && std::isfinite(noise_fraction), "noise_fraction must be > 0");
  need(separation >= 1 && std::isfinite(separation), "separation must be >= 1");
  need(rate_fraction > 0 && rate_fraction <= 0.5, "rate_fraction must be in (0, 0.5]");
  need(min_decay_rate >= 0 && std::isfinite(min_decay_rate), "min_decay_rate must be >= 0");
  need(gain_margin >= 1 && std::isfinite(gain_margin), "gain_margin must be >= 1");
  need(std::isfinite(delay_margin_s), "delay_margin_s must be finite");
}

GainSchedule gains_of(const Bandwidths& b) {
  auto pd = [](const Eigen::VectorXd& w, const Eigen::VectorXd& z, std::vector<ScheduledGain>& kp,
               std::vector<ScheduledGain>& kd) {
    kp.clear();
    kd.clear();
    for (Eigen::Index i = 0; i < w.size(); ++i) {
      const double p = w[i] * w[i], d = 2.0 * z[i] * w[i];
      kp.push_back({p, 0.0, p, p});
      kd.push_back({d, 0.0, d, d});
    }
  };
  GainSchedule g;
  pd(b.w_ext, b.z_ext, g.kp1, g.kd1);
  pd(b.w_int, b.z_int, g.kp2, g.kd2);
  return g;
}

Bandwidths bandwidths_of(const GainSchedule& g) {
  auto wz = [](const std::vector<ScheduledGain>& kp, const std::vector<ScheduledGain>& kd, Eigen::VectorXd& w,
               Eigen::VectorXd& z) {
    const Eigen::Index k = static_cast<Eigen::Index>(kp.size());
    w.resize(k);
    z.resize(k);
    for (Eigen::Index i = 0; i < k; ++i) {
      w[i] = std::sqrt(std::max(kp[i].k0, 1e-12));
      z[i] = kd[i].k0 / (2.0 * w[i]);
    }
  };
  Bandwidths b;
  wz(g.kp1, g.kd1, b.w_ext, b.z_ext);
  wz(g.kp2, g.kd2, b.w_int, b.z_int);
  return b;
}

double DesignEvaluation::total_excess() const {
  double s = 0.0;
  for (const LimitCheck& c : checks) s += std::max(0.0, c.excess);
  return s;
}

std::string DesignEvaluation::summary() const {
  std::ostringstream o;
  o.precision(4);
  bool any = false;
  for (const LimitCheck& c : checks)
    if (c.excess > 0) {
      o << (any ? "; " : "") << c.name << " " << c.value << " against the limit " << c.bound << " ("
        << 100.0 * c.excess << " % beyond)";
      any = true;
    }
  return any ? o.str() : "every limit met";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::unique_ptr<BalanceController> make(const DesignProblem& p, const ControllerSetup& s) {
  ControllerConfig c = s.controller_config();
  c.bem.time_budget_s = 0.0;  // deterministic
  switch (s.law) {
    case ControlLaw::kEic: return std::make_unique<EicController>(p.controller_model, c);
    case ControlLaw::kPeic: return std::make_unique<PeicController>(p.controller_model, c);
    case ControlLaw::kLqr: return std::make_unique<LqrController>(p.controller_model, c);
  }
  return nullptr;
}

struct Point {
  double t;
  VecNd q, qd;
};

/// Rest at t = 0 and `count` points over one period (2 pi / the slowest omega) after the ramp:
/// q_a = q_a^d(t), qd_a = qd_a^d(t), q_u the controller model's BEM there (eq. (20)), qd_u = 0.
std::vector<Point> operating_points(const DesignProblem& p, const ControllerSetup& s) {
  const RobotModel& rm = p.controller_model;
  const int n = rm.n(), m = rm.m(), N = n + m;
  double w_min = kInf;
  for (const SumOfSines& c : s.trajectory.coordinates())
    for (const SineTerm& t : c.terms)
      if (t.omega > 0) w_min = std::min(w_min, t.omega);
  const double period = std::isfinite(w_min) ? 2.0 * M_PI / w_min : 1.0;
  std::unique_ptr<ResidualWorkspace> ws = rm.has_residual() ? rm.residual()->make_workspace() : nullptr;
  BemOptions bo = s.bem;
  bo.time_budget_s = 0.0;
  std::vector<Point> pts;
  VecNd qe = VecNd::Zero(m);
  for (int k = -1; k < p.points; ++k) {
    const double t = k < 0 ? 0.0 : s.trajectory.ramp() + period * k / std::max(1, p.points);
    VecNd qa(n), qda(n), qdda(n);
    s.trajectory.eval(t, qa, qda, qdda);
    Point pt{t, VecNd::Zero(N), VecNd::Zero(N)};
    pt.q.head(n) = qa;
    pt.qd.head(n) = qda;
    if (k < 0) {
      pt.qd.setZero(N);
      qdda.setZero(n);
    }
    solve_bem(rm, ws.get(), bo, pt.q, pt.qd, qdda, qe);  // a failed solve keeps the last estimate
    pt.q.tail(m) = qe;
    pts.push_back(pt);
  }
  return pts;
}

/// The setup with every gain at its schedule's max (the Sigma corner of eq. (22)).
ControllerSetup at_max(const ControllerSetup& s) {
  ControllerSetup c = s;
  for (auto* v : {&c.gains.kp1, &c.gains.kd1, &c.gains.kp2, &c.gains.kd2})
    for (ScheduledGain& g : *v) g = {g.max, 0.0, g.max, g.max};
  return c;
}

bool has_schedule(const ControllerSetup& s) {
  for (const auto* v : {&s.gains.kp1, &s.gains.kd1, &s.gains.kp2, &s.gains.kd2})
    for (const ScheduledGain& g : *v)
      if (g.max > g.k0 * (1 + 1e-12)) return true;
  return false;
}

struct Worst {
  LimitCheck c;
  bool set = false;
  void offer(const std::string& name, double value, double bound, double excess) {
    if (!set || excess > c.excess) {
      c = {name, value, bound, excess};
      set = true;
    }
  }
};

std::string where(int plant, double t) {
  std::ostringstream o;
  o.precision(3);
  o << "(" << (plant == 0 ? std::string("design model") : "variant " + std::to_string(plant)) << ", t = " << t << " s)";
  return o.str();
}

/// The design model's sampled closed loop along the reference: RK4 physics (steps <= 1 ms), the
/// encoders quantized on the joints, the derivative filter, the input acting delay_s late.
struct SimResult {
  Eigen::VectorXd peak_u, mean_abs_e;
  bool balanced = true;
};
SimResult simulate(const DesignProblem& p, BalanceController& ctl, double duration) {
  const RobotModel& plant = p.plants.front();
  const int N = plant.dof(), n = plant.n(), m = plant.m();
  const double T = 1.0 / p.loop.rate_hz;
  const int sub = std::max(1, static_cast<int>(std::ceil(T / 1e-3 - 1e-9)));
  const double h = T / sub;
  const int K = static_cast<int>(std::lround(duration / T));
  const bool mapped = p.joint_from_model.size() > 0;
  const Eigen::MatrixXd J = mapped ? p.joint_from_model : Eigen::MatrixXd::Identity(N, N);
  const Eigen::MatrixXd Jinv = J.inverse();
  const double a = p.loop.velocity_cutoff_hz > 0 ? std::exp(-2 * M_PI * p.loop.velocity_cutoff_hz * T) : 0.0;
  std::unique_ptr<ResidualWorkspace> ws = plant.has_residual() ? plant.residual()->make_workspace() : nullptr;
  auto measure = [&](const VecNd& q) {
    Eigen::VectorXd th = J * Eigen::VectorXd(q);
    for (int i = 0; i < N; ++i) {
      const double d = i < static_cast<int>(p.encoder_step.size()) ? p.encoder_step[i] : 0.0;
      if (d > 0) th[i] = std::round(th[i] / d) * d;
    }
    return VecNd(Jinv * th);
  };
  VecNd q = VecNd::Zero(N), qd = VecNd::Zero(N), qm_prev = measure(q), v = VecNd::Zero(N), qdd = VecNd::Zero(N);
  std::vector<VecNd> cmds;
  cmds.reserve(K);
  SimResult r;
  r.peak_u = Eigen::VectorXd::Zero(n);
  r.mean_abs_e = Eigen::VectorXd::Zero(N);
  int counted = 0;
  ctl.reset();
  auto input_at = [&](double t) {  // the newest command whose sample + delay <= t
    const int k = static_cast<int>(std::floor((t - p.loop.delay_s) / T + 1e-9));
    if (k < 0 || cmds.empty()) return VecNd(VecNd::Zero(n));
    return cmds[static_cast<std::size_t>(std::min<int>(k, static_cast<int>(cmds.size()) - 1))];
  };
  auto accel = [&](const VecNd& qq, const VecNd& qqd, const VecNd& u, VecNd& out) {
    out = qdd;
    return plant_acceleration(plant, ws.get(), qq, qqd, u, out);
  };
  for (int k = 0; k < K && r.balanced; ++k) {
    const double t = k * T;
    SensorReading s;
    s.t = t;
    s.q = measure(q);
    if (p.loop.velocity_cutoff_hz > 0) {
      v = a * v + (1.0 - a) * (s.q - qm_prev) / T;
      s.qd = v;
    } else {
      s.qd = qd;
    }
    qm_prev = s.q;
    Command c;
    ctl.step(s, t, c);
    cmds.push_back(c.u);
    r.peak_u = r.peak_u.cwiseMax(Eigen::VectorXd(c.u_unsaturated.cwiseAbs()));
    if (t >= ctl.config().reference.ramp()) {
      const ControllerData& d = ctl.data();
      r.mean_abs_e.head(n) += Eigen::VectorXd((q.head(n) - d.qa_ref).cwiseAbs());
      r.mean_abs_e.tail(m) += Eigen::VectorXd((q.tail(m) - d.qe).cwiseAbs());
      ++counted;
    }
    for (int j = 0; j < sub && r.balanced; ++j) {  // RK4 with the input of the substep's start
      const double ts = t + j * h;
      const VecNd u = input_at(ts + 1e-12);
      VecNd k1, k2, k3, k4;
      bool ok = accel(q, qd, u, k1);
      ok = ok && accel(q + 0.5 * h * qd, qd + 0.5 * h * k1, u, k2);
      ok = ok && accel(q + 0.5 * h * (qd + 0.5 * h * k1), qd + 0.5 * h * k2, u, k3);
      ok = ok && accel(q + h * (qd + 0.5 * h * k2), qd + h * k3, u, k4);
      if (!ok) {
        r.balanced = false;
        break;
      }
      q += h * qd + h * h / 6.0 * (k1 + k2 + k3);
      qd += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      qdd = k4;
    }
    if (!q.allFinite() || q.tail(m).cwiseAbs().maxCoeff() > p.balance_loss_limit) r.balanced = false;
  }
  if (counted > 0) r.mean_abs_e /= counted;
  else r.mean_abs_e.setConstant(std::numeric_limits<double>::quiet_NaN());
  ctl.reset();
  return r;
}

double sim_duration(const DesignProblem& p, const ControllerSetup& s) {
  if (p.sim_duration_s > 0) return p.sim_duration_s;
  double w_min = kInf;
  for (const SumOfSines& c : s.trajectory.coordinates())
    for (const SineTerm& t : c.terms)
      if (t.omega > 0) w_min = std::min(w_min, t.omega);
  const double period = std::isfinite(w_min) ? 2.0 * M_PI / w_min : 2.0;
  return std::min(20.0, s.trajectory.ramp() + period);
}

}  // namespace

DesignEvaluation evaluate_design(const DesignProblem& p, const ControllerSetup& setup, bool sim) {
  const DesignLimits& L = p.limits;
  const int n = p.controller_model.n();
  const double T = 1.0 / p.loop.rate_hz;
  const double rho_max = std::exp(-L.min_decay_rate * T);
  const double extra_delay = L.delay_margin_s < 0 ? 0.5 * T : L.delay_margin_s;
  const Eigen::VectorXd umax = setup.controller_config().u_max;
  DesignEvaluation e;
  Worst rho, gm_lo, gm_hi, delay, noise, sep, rate, peak, bal;
  const bool pd = setup.law != ControlLaw::kLqr;
  if (pd) {  // the bandwidth structure (k0 and, with a schedule, max)
    for (const ControllerSetup& s : {setup, at_max(setup)}) {
      const Bandwidths b = bandwidths_of(s.gains);
      const double we = b.w_ext.maxCoeff(), wi = b.w_int.minCoeff(), wi_max = b.w_int.maxCoeff();
      sep.offer("time-scale separation w_int / max w_ext", wi / we, L.separation, 1.0 - wi / (L.separation * we));
      const double wr = L.rate_fraction * 2 * M_PI * p.loop.rate_hz;
      rate.offer("internal bandwidth against the rate [rad/s]", wi_max, wr, wi_max / wr - 1.0);
    }
  }
  std::vector<ControllerSetup> corners{setup};
  if (pd && has_schedule(setup)) corners.push_back(at_max(setup));
  for (const ControllerSetup& s : corners) {
    std::unique_ptr<BalanceController> ctl = make(p, s);
    for (const Point& pt : operating_points(p, s)) {
      const ControllerJacobian Jc = controller_jacobian(*ctl, pt.q, pt.qd, pt.t);
      for (std::size_t j = 0; j < p.plants.size(); ++j) {
        const std::string at = where(int(j), pt.t) + (&s == &corners.front() ? "" : " at the gains' max");
        PlantJacobian Jp;
        try {
          Jp = plant_jacobian(p.plants[j], pt.q, pt.qd, Jc.u0);
        } catch (const std::invalid_argument&) {
          rho.offer("spectral radius " + at + ": singular plant", kInf, rho_max, kInf);
          continue;
        }
        SampledLoopOptions o = p.loop;
        const SampledLoop l = sampled_loop(Jp, Jc, o);
        rho.offer("spectral radius " + at, l.spectral_radius, rho_max,
                  (l.spectral_radius - rho_max) / std::max(1e-12, 1.0 - rho_max));
        e.worst_spectral_radius = std::max(e.worst_spectral_radius, l.spectral_radius);
        o.input_gain = 1.0 / L.gain_margin;
        double r = sampled_loop(Jp, Jc, o).spectral_radius;
        gm_lo.offer("spectral radius at loop gain 1/" + std::to_string(L.gain_margin).substr(0, 4) + " " + at, r, 1.0,
                    r - 1.0 + 1e-9);
        o.input_gain = L.gain_margin;
        r = sampled_loop(Jp, Jc, o).spectral_radius;
        gm_hi.offer("spectral radius at loop gain x" + std::to_string(L.gain_margin).substr(0, 4) + " " + at, r, 1.0,
                    r - 1.0 + 1e-9);
        o = p.loop;
        o.delay_s += extra_delay;
        r = sampled_loop(Jp, Jc, o).spectral_radius;
        delay.offer("spectral radius with " + std::to_string(extra_delay * 1e3).substr(0, 5) + " ms more delay " + at, r,
                    1.0, r - 1.0 + 1e-9);
        if (j == 0 && p.noise_cov.size() > 0) {
          const Eigen::VectorXd rms = input_noise_rms(l, p.noise_cov);
          if (&s == &corners.front()) e.noise_rms = e.noise_rms.size() == 0 ? rms : Eigen::VectorXd(e.noise_rms.cwiseMax(rms));
          for (int i = 0; i < n; ++i) {
            const double b = L.noise_fraction * umax[i];
            noise.offer("RMS |u_" + std::to_string(i + 1) + "| from encoder noise " + at, rms[i], b, rms[i] / b - 1.0);
          }
        }
      }
    }
    if (sim) {
      const SimResult r = simulate(p, *ctl, sim_duration(p, s));
      if (&s == &corners.front()) {
        e.peak_input = r.peak_u;
        e.mean_abs_error = r.mean_abs_e;
        e.simulated_balanced = r.balanced;
      }
      for (int i = 0; i < n; ++i) {
        const double b = (1.0 - L.disturbance_margin) * umax[i];
        peak.offer("predicted peak |u_" + std::to_string(i + 1) + "|" + (&s == &corners.front() ? "" : " at the gains' max"),
                   r.peak_u[i], b, r.peak_u[i] / b - 1.0);
      }
      bal.offer("the design model's closed loop balanced", r.balanced ? 1.0 : 0.0, 1.0, r.balanced ? -1.0 : 1.0);
    }
  }
  for (Worst* w : {&rho, &gm_lo, &gm_hi, &delay, &noise, &sep, &rate, &peak, &bal})
    if (w->set) e.checks.push_back(w->c);
  e.feasible = e.total_excess() <= 0.0;
  if (pd) {
    const Bandwidths b = bandwidths_of(setup.gains);
    e.score = b.w_ext.array().log().sum();
  } else {
    e.score = -std::log(setup.lqr_r.minCoeff() * umax.cwiseAbs2().minCoeff());
  }
  return e;
}

LoopMargins measure_margins(const DesignProblem& p, const ControllerSetup& setup) {
  const double T = 1.0 / p.loop.rate_hz;
  LoopMargins M;
  M.gain_low = 0.0;
  M.gain_high = kInf;
  M.delay_s = kInf;
  std::unique_ptr<BalanceController> ctl = make(p, setup);
  for (const Point& pt : operating_points(p, setup)) {
    const ControllerJacobian Jc = controller_jacobian(*ctl, pt.q, pt.qd, pt.t);
    for (const RobotModel& plant : p.plants) {
      PlantJacobian Jp;
      try {
        Jp = plant_jacobian(plant, pt.q, pt.qd, Jc.u0);
      } catch (const std::invalid_argument&) {
        M.gain_low = kInf;
        continue;
      }
      auto rho = [&](double gain, double extra) {
        SampledLoopOptions o = p.loop;
        o.input_gain = gain;
        o.delay_s += extra;
        return sampled_loop(Jp, Jc, o).spectral_radius;
      };
      const double r0 = rho(1.0, 0.0);
      M.spectral_radius = std::max(M.spectral_radius, r0);
      if (!(r0 < 1.0)) {
        M.gain_low = kInf;
        M.gain_high = 0.0;
        M.delay_s = 0.0;
        continue;
      }
      auto edge = [&](double good, double bad, auto stable) {  // bisection in log (gains) or linear (delay)
        for (int it = 0; it < 30; ++it) {
          const double mid = 0.5 * (good + bad);
          (stable(mid) ? good : bad) = mid;
        }
        return good;
      };
      // the loop gain's stable interval around 1 (an inverted pendulum needs some gain), in log
      auto stable_gain = [&](double x) { return rho(std::exp(x), 0.0) < 1.0; };
      const double lo = stable_gain(std::log(0.01)) ? 0.0 : std::exp(edge(0.0, std::log(0.01), stable_gain));
      const double hi = stable_gain(std::log(100.0)) ? kInf : std::exp(edge(0.0, std::log(100.0), stable_gain));
      M.gain_low = std::max(M.gain_low, lo);
      M.gain_high = std::min(M.gain_high, hi);
      const double dmax = 40 * T;
      auto stable_delay = [&](double x) { return rho(1.0, x) < 1.0; };
      const double dl = stable_delay(dmax) ? dmax : edge(0.0, dmax, stable_delay);
      M.delay_s = std::min(M.delay_s, dl);
    }
  }
  return M;
}

GainDesign design_gains(const DesignProblem& p, const std::function<void(const std::string&)>& log) {
  p.limits.validate();
  auto say = [&](const std::string& s) {
    if (log) log(s);
  };
  GainDesign out;
  const ControllerSetup& base = p.setup;
  const int n = p.controller_model.n(), m = p.controller_model.m();
  // feasible first; then the faster tracking; at the same speed the larger slack (the most
  // binding limit's distance), so that a move of the other loops that makes room is taken
  auto slack = [](const DesignEvaluation& e) {
    double w = -kInf;
    for (const LimitCheck& c : e.checks) w = std::max(w, c.excess);
    return -w;
  };
  auto better = [&](const DesignEvaluation& a, const DesignEvaluation& b) {
    if (a.feasible != b.feasible) return a.feasible;
    if (a.feasible) {
      if (a.score > b.score + 1e-9) return true;
      return a.score > b.score - 1e-9 && slack(a) > slack(b) + 1e-6;
    }
    return a.total_excess() < b.total_excess() - 1e-12;
  };
  // evaluate: the linear limits first, the simulation only for a candidate that meets them
  auto evaluate = [&](const ControllerSetup& s) {
    ++out.candidates;
    DesignEvaluation e = evaluate_design(p, s, false);
    if (e.feasible) e = evaluate_design(p, s, true);
    return e;
  };
  if (base.law == ControlLaw::kLqr) {
    // Bryson's rule with two scales, x = (log r_scale, log qa_scale): R = r_scale diag(1 / u_max^2),
    // the q_a weights x qa_scale; score log(qa_scale / r_scale) (the arm's stiffness against the
    // input's cost): the largest that meets every limit
    auto setup_at = [&](const Eigen::Vector2d& x) {
      ControllerSetup s = base;
      bryson_weights(base, std::exp(x[0]), s.lqr_q, s.lqr_r);
      s.lqr_q.head(n) *= std::exp(x[1]);
      return s;
    };
    auto eval_at = [&](const Eigen::Vector2d& x) {
      DesignEvaluation e = evaluate(setup_at(x));
      e.score = x[1] - x[0];
      return e;
    };
    Eigen::Vector2d x(0.0, 0.0);
    double step = 2.0;
    DesignEvaluation best = eval_at(x);
    say("LQR r scale 1, q_a scale 1: " + best.summary());
    while (step > 0.02 && out.candidates < 400) {
      bool moved = false;
      for (int i = 0; i < 2 && !moved; ++i)
        for (double sgn : {-1.0, 1.0}) {
          Eigen::Vector2d y = x;
          y[i] += sgn * step;
          const DesignEvaluation e = eval_at(y);
          if (better(e, best)) {
            best = e;
            x = y;
            moved = true;
            say("LQR r scale " + std::to_string(std::exp(x[0])) + ", q_a scale " + std::to_string(std::exp(x[1])) +
                ": " + e.summary());
            break;
          }
        }
      if (!moved) step *= 0.5;
    }
    const ControllerSetup s = setup_at(x);
    out.lqr_q = s.lqr_q;
    out.lqr_r = s.lqr_r;
    out.evaluation = evaluate_design(p, s, true);
    out.evaluation.score = x[1] - x[0];
    out.margins = measure_margins(p, s);
    return out;
  }
  // EIC / PEIC: v = (log w_ext, log z_ext, log w_int, log z_int)
  const Bandwidths b0 = bandwidths_of(base.gains);
  Eigen::VectorXd v(2 * n + 2 * m);
  v << b0.w_ext.array().log().matrix(), b0.z_ext.array().log().matrix(), b0.w_int.array().log().matrix(),
      b0.z_int.array().log().matrix();
  const double w_top = std::log(0.5 * 2 * M_PI * p.loop.rate_hz);
  auto bw_of = [&](const Eigen::VectorXd& x) {
    Bandwidths b;
    b.w_ext = x.segment(0, n).array().exp();
    b.z_ext = x.segment(n, n).array().exp();
    b.w_int = x.segment(2 * n, m).array().exp();
    b.z_int = x.segment(2 * n + m, m).array().exp();
    return b;
  };
  auto setup_of = [&](const Bandwidths& b, double scale) {
    ControllerSetup s = base;
    Bandwidths c = b;
    c.w_ext *= scale;
    c.w_int *= scale;
    s.gains = gains_of(c);
    return s;
  };
  auto in_box = [&](const Eigen::VectorXd& x) {
    for (int i = 0; i < x.size(); ++i) {
      const bool is_z = (i >= n && i < 2 * n) || i >= 2 * n + m;
      if (is_z ? (x[i] < std::log(0.2) || x[i] > std::log(5.0)) : (x[i] < std::log(0.05) || x[i] > w_top)) return false;
    }
    return true;
  };
  DesignEvaluation best = evaluate(setup_of(bw_of(v), 1.0));
  say("start (the config's k0): " + best.summary());
  double step = 0.5;
  int rounds = 0;
  while (step > 0.03 && rounds < 200) {
    ++rounds;
    bool moved = false;
    Eigen::VectorXd best_v = v;
    DesignEvaluation cand_best = best;
    for (int i = 0; i < v.size(); ++i)
      for (double sgn : {1.0, -1.0}) {
        Eigen::VectorXd x = v;
        x[i] += sgn * step;
        if (!in_box(x)) continue;
        const DesignEvaluation e = evaluate(setup_of(bw_of(x), 1.0));
        if (better(e, cand_best)) {
          cand_best = e;
          best_v = x;
          moved = true;
        }
      }
    if (moved) {
      v = best_v;
      best = cand_best;
      std::ostringstream o;
      o.precision(4);
      const Bandwidths b = bw_of(v);
      o << "step " << step << ": w_ext " << b.w_ext.transpose() << " zeta " << b.z_ext.transpose() << ", w_int "
        << b.w_int.transpose() << " zeta " << b.z_int.transpose() << ": "
        << (best.feasible ? "every limit met" : best.summary());
      say(o.str());
    } else {
      step *= 0.5;
    }
  }
  out.bandwidths = bw_of(v);
  // the schedule's bound: the largest scaling of these bandwidths that still meets every limit
  double lo = 1.0, hi = 1.0;
  if (best.feasible) {
    hi = 3.0;
    if (evaluate(setup_of(out.bandwidths, hi)).feasible) {
      lo = hi;
    } else {
      for (int it = 0; it < 8; ++it) {
        const double mid = std::sqrt(lo * hi);
        (evaluate(setup_of(out.bandwidths, mid)).feasible ? lo : hi) = mid;
      }
    }
  }
  out.max_scale = lo > 1.0 ? std::max(1.0, 0.98 * lo) : 1.0;  // off the edge: the file's rounding stays inside
  GainSchedule g = gains_of(out.bandwidths);
  const GainSchedule gmax = setup_of(out.bandwidths, out.max_scale).gains;
  // k1 from the GP's prior variance of each channel: the gain reaches max where the GP knows nothing
  Eigen::VectorXd prior = Eigen::VectorXd::Zero(n + m);
  if (p.controller_model.has_residual()) {
    std::unique_ptr<ResidualWorkspace> ws = p.controller_model.residual()->make_workspace();
    double x[3 * kMaxDof];
    for (double& xi : x) xi = 1e6;
    VecNd mean(n + m), var(n + m);
    p.controller_model.residual()->predict(*ws, x, mean, var);
    prior = Eigen::VectorXd(var);
  }
  auto schedule = [&](std::vector<ScheduledGain>& k, const std::vector<ScheduledGain>& kmax, int channel0) {
    for (std::size_t i = 0; i < k.size(); ++i) {
      const double var = prior[channel0 + static_cast<int>(i)];
      k[i].max = kmax[i].k0;
      k[i].k1 = var > 0 ? (k[i].max - k[i].k0) / var : 0.0;
    }
  };
  schedule(g.kp1, gmax.kp1, 0);
  schedule(g.kd1, gmax.kd1, 0);
  schedule(g.kp2, gmax.kp2, n);
  schedule(g.kd2, gmax.kd2, n);
  out.gains = g;
  ControllerSetup final_setup = base;
  final_setup.gains = g;
  out.evaluation = evaluate_design(p, final_setup, true);
  out.margins = measure_margins(p, final_setup);
  return out;
}

std::vector<std::unique_ptr<PhysicalModel>> physical_variants(
    const PhysicalModel& base, int count, double spread, unsigned seed,
    std::vector<std::vector<std::pair<std::string, double>>>* factors) {
  if (count < 0 || !(spread >= 0 && spread < 1)) throw std::invalid_argument("physical_variants: need count >= 0, 0 <= spread < 1");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(1.0 - spread, 1.0 + spread);
  const int n = base.num_actuated(), N = base.dof();
  std::vector<std::string> act(base.joint_names().begin(), base.joint_names().begin() + n),
      unact(base.joint_names().begin() + n, base.joint_names().end());
  Eigen::MatrixXd J;
  if (base.has_coordinate_map()) J = Eigen::MatrixXd(base.joint_from_model());
  std::vector<std::unique_ptr<PhysicalModel>> out;
  if (factors) factors->clear();
  for (int v = 0; v < count; ++v) {
    std::vector<std::pair<std::string, double>> f;
    RigidBodyChain chain;
    chain.set_gravity(base.chain().gravity());
    chain.set_source(base.chain().source());
    chain.set_robot_name(base.chain().robot_name());
    for (int i = 0; i < N; ++i) {
      RigidBody b = base.chain().body(i);
      if (i > 0) {
        const double fl = U(rng);
        b.placement_translation *= fl;
        f.emplace_back("length " + base.chain().body(i - 1).link_name + "-" + b.link_name, fl);
      }
      const double fm = U(rng), fc = U(rng), fd = U(rng);
      b.mass *= fm;
      b.com *= fc;
      b.inertia_com *= fm * fc * fc;
      b.damping *= fd;
      f.emplace_back("mass " + b.link_name, fm);
      f.emplace_back("com " + b.link_name, fc);
      f.emplace_back("damping " + b.joint_name, fd);
      chain.add_body(b);
    }
    out.push_back(std::make_unique<PhysicalModel>(std::move(chain), act, unact, base.drives(),
                                                  base.name() + "-variant-" + std::to_string(v + 1), J));
    if (factors) factors->push_back(std::move(f));
  }
  return out;
}

void bryson_weights(const ControllerSetup& s, double r_scale, Eigen::VectorXd& q, Eigen::VectorXd& r) {
  const int n = s.run.n, m = s.run.m, N = n + m;
  q.resize(2 * N);
  r.resize(n);
  double w_max = 0.0;
  for (int i = 0; i < n; ++i) {
    double amp = 0.0, vel = 0.0;
    for (const SineTerm& t : s.trajectory.coordinates()[i].terms) {
      amp += std::abs(t.amplitude);
      vel += std::abs(t.amplitude * t.omega);
      w_max = std::max(w_max, t.omega);
    }
    q[i] = 1.0 / std::pow(std::max(amp, 0.05), 2);      // the reference's amplitude
    q[N + i] = 1.0 / std::pow(std::max(vel, 0.05), 2);  // and its velocity amplitude
    r[i] = r_scale / std::pow(s.run.input_limits[i], 2);
  }
  for (int i = 0; i < m; ++i) {
    const double lim = s.run.balance_loss_limit;
    q[n + i] = 1.0 / (lim * lim);
    q[N + n + i] = 1.0 / std::pow(lim * std::max(w_max, 1.0), 2);
  }
}

}  // namespace peic::control
