// EIC-based balance control: EIC, eqs. (3)-(6), and PEIC, eqs. (23)-(25),
// on a RobotModel (the physical model, or S^gp of eq. (16)).
//
// One step, shared by both laws:
//   v^ext   = qdd_a^d - k_p1(Sigma_a) e_a - k_d1(Sigma_a) edot_a          eq. (19)
//   qhat_u^e = argmin ||Gamma(q_u; v^ext)||                               eq. (20)
//   v_u^int = qdd_u^e - k_p2(Sigma_u) ehat_u - k_d2(Sigma_u) edot_u       eq. (21)
// then a law-specific commanded acceleration qdd* of all coordinates and
//   u = [Dbar qdd* + H^gp]_a                                       eqs. (6), (25)
// with qdd*_u = v_u^int, the unactuated acceleration the law imposes; with an
// exact model the closed loop is qdd = qdd* (error dynamics of eq. (26)).
//
// Design decisions (see docs in configs/README.md):
//  * the BEM derivatives in eq. (21) are neglected by default (qdot_u^e =
//    qddot_u^e = 0) or, optionally, qdot_u^e is a first-order filtered
//    difference of the BEM; the pole analysis (analysis.hpp) decides;
//  * the GP input x = (q, qd, qdd) uses, for qdd, the acceleration the law
//    commands (the true one is not measured): first the previous step's qdd*,
//    then (gp_passes > 1) this step's, as in learned inverse dynamics;
//  * D_ua^+ of eq. (5) is the Moore-Penrose inverse D_ua^T (D_ua D_ua^T)^-1
//    (the paper's (D^T D)^-1 D^T is singular for n > m; both equal
//    V Lambda^+ U^T of eq. (7) for full-rank D_ua).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "peic/control/bem.hpp"
#include "peic/control/gains.hpp"
#include "peic/control/io.hpp"
#include "peic/control/trajectory.hpp"

namespace peic::control {

enum class ControlLaw { kEic, kPeic };
enum class BemDerivative { kNeglect, kFiltered };

/// Immutable settings of one controller (from the experiment config).
struct ControllerConfig {
  Trajectory reference;            ///< q_a^d, n coordinates
  GainSchedule gains;              ///< eqs. (19), (21)
  VecNd u_max;                     ///< |u_i| <= u_max_i, n entries
  BemOptions bem;
  BemDerivative bem_derivative = BemDerivative::kNeglect;
  double bem_derivative_cutoff_hz = 5.0;  ///< for kFiltered
  double rate_hz = 400.0;                 ///< control rate (step period for the filter)
  std::vector<int> balance_coords;        ///< PEIC: indices of q_au within q_a (m entries), eq. (23)
  /// With a GP: how often H^gp is evaluated per step. Pass 1 uses the previous
  /// qdd* in x = (q, qd, qdd); each further pass re-evaluates at this step's qdd*.
  int gp_passes = 2;
};

/// Workspace and the latest internals (for logs and analysis). Preallocated;
/// step() writes it without allocating.
struct ControllerData {
  VecNd qa_ref, qda_ref, qdda_ref;  ///< q_a^d and derivatives
  VecNd e_a, ed_a;                  ///< external errors
  VecNd var;                        ///< GP variances, all channels (Sigma_a then Sigma_u)
  VecNd kp1, kd1, kp2, kd2;         ///< scheduled gains of this step
  VecNd v_ext;                      ///< eq. (19)
  VecNd qe, qe_prev, qe_dot;        ///< BEM estimate eq. (20), its previous value, its derivative estimate
  VecNd e_u;                        ///< ehat_u = q_u - qhat_u^e
  VecNd v_u_int;                    ///< eq. (21)
  VecNd qdd_cmd;                    ///< qdd* (all coordinates)
  VecNd qdd_gp;                     ///< the qdd entering the GP input (previous qdd*)
  MatNd D;                          ///< Dbar(q)
  VecNd H;                          ///< H^gp
  BemStatus bem;                    ///< last BEM solve
  long steps = 0, bem_failures = 0, bem_timeouts = 0, saturations = 0;
  bool started = false;
  double x[3 * kMaxDof] = {};       ///< GP input scratch
};

/// Common part of EIC and PEIC. Holds the model by reference.
class BalanceController {
 public:
  virtual ~BalanceController() = default;
  BalanceController(const BalanceController&) = delete;
  BalanceController& operator=(const BalanceController&) = delete;

  /// One control step from the sensors at time t. Allocation-free, noexcept.
  void step(const SensorReading& s, double t, Command& out) noexcept {
    ControllerData& d = data_;
    const int n = model_.n(), m = model_.m(), N = n + m;
    // reference and external error
    cfg_.reference.eval(t, d.qa_ref, d.qda_ref, d.qdda_ref);
    d.e_a = s.q.head(n) - d.qa_ref;
    d.ed_a = s.qd.head(n) - d.qda_ref;
    // S^gp at x = (q, qd, previous qdd*), eq. (16)
    model_.evaluate(s.q, s.qd, d.qdd_gp, d.D, d.H, d.var, d.x);
    // scheduled gains, eqs. (19), (21)
    VecNd var_a = d.var.head(n), var_u = d.var.tail(m);
    GainSchedule::eval(cfg_.gains.kp1, var_a, d.kp1);
    GainSchedule::eval(cfg_.gains.kd1, var_a, d.kd1);
    GainSchedule::eval(cfg_.gains.kp2, var_u, d.kp2);
    GainSchedule::eval(cfg_.gains.kd2, var_u, d.kd2);
    // eq. (19)
    d.v_ext = d.qdda_ref - d.kp1.cwiseProduct(d.e_a) - d.kd1.cwiseProduct(d.ed_a);
    // eq. (20), warm-started from the last estimate
    d.bem = solve_bem(model_, cfg_.bem, s.q, s.qd, d.v_ext, d.qe);
    if (!d.bem.ok) ++d.bem_failures;
    if (d.bem.timed_out) ++d.bem_timeouts;
    // BEM derivative used in eq. (21)
    if (cfg_.bem_derivative == BemDerivative::kFiltered && d.started) {
      const double dt = 1.0 / cfg_.rate_hz;
      const double a = std::exp(-2.0 * M_PI * cfg_.bem_derivative_cutoff_hz * dt);
      d.qe_dot = a * d.qe_dot + (1.0 - a) * (d.qe - d.qe_prev) / dt;
    } else {
      d.qe_dot.setZero(m);
    }
    d.qe_prev = d.qe;
    d.started = true;
    // eq. (21); qddot_u^e is neglected
    d.e_u = s.q.tail(m) - d.qe;
    d.v_u_int = -d.kp2.cwiseProduct(d.e_u) - d.kd2.cwiseProduct(s.qd.tail(m) - d.qe_dot);
    // law-specific qdd*, then u = [Dbar qdd* + H^gp]_a
    d.qdd_cmd.resize(N);
    commanded_acceleration(d);
    for (int pass = 1; pass < cfg_.gp_passes && model_.has_residual(); ++pass) {
      VecNd var_pass(N);  // the gains keep the first pass's variances
      model_.evaluate(s.q, s.qd, d.qdd_cmd, d.D, d.H, var_pass, d.x);
      commanded_acceleration(d);
    }
    out.u_unsaturated = (d.D.topRows(n) * d.qdd_cmd + d.H.head(n));
    out.u = out.u_unsaturated.cwiseMax(-cfg_.u_max).cwiseMin(cfg_.u_max);
    out.saturated = (out.u.array() != out.u_unsaturated.array()).any();
    out.bem_ok = d.bem.ok;
    if (out.saturated) ++d.saturations;
    if (!out.u.allFinite()) out.u.setZero(n);  // never command NaN
    d.qdd_gp = d.qdd_cmd;
    ++d.steps;
  }

  /// Forget the run's state (BEM warm start back to q_u = 0, counters to 0).
  void reset() noexcept {
    const int n = model_.n(), m = model_.m(), N = n + m;
    ControllerData& d = data_;
    d = ControllerData{};
    d.qe.setZero(m);
    d.qe_prev.setZero(m);
    d.qe_dot.setZero(m);
    d.qdd_gp.setZero(N);
    d.qdd_cmd.setZero(N);
    d.var.setZero(N);
    d.D.setZero(N, N);
    d.H.setZero(N);
    (void)n;
  }

  const ControllerData& data() const { return data_; }
  const ControllerConfig& config() const { return cfg_; }
  const RobotModel& robot_model() const { return model_; }
  virtual ControlLaw law() const = 0;

 protected:
  BalanceController(const RobotModel& model, ControllerConfig cfg) : model_(model), cfg_(std::move(cfg)) {
    const int n = model_.n(), m = model_.m();
    auto need = [&](bool ok, const std::string& what) {
      if (!ok) throw std::invalid_argument("controller for model '" + model_.model().name() + "': " + what);
    };
    need(m == 1 || m == 2, "the BEM solver supports m = 1 or 2 unactuated coordinates");
    need(cfg_.reference.size() == n, "reference has " + std::to_string(cfg_.reference.size()) +
                                         " coordinates, the model has n = " + std::to_string(n));
    need(int(cfg_.gains.kp1.size()) == n && int(cfg_.gains.kd1.size()) == n, "k_p1, k_d1 need n entries");
    need(int(cfg_.gains.kp2.size()) == m && int(cfg_.gains.kd2.size()) == m, "k_p2, k_d2 need m entries");
    need(cfg_.u_max.size() == n && (cfg_.u_max.array() > 0).all(), "input limits need n positive entries");
    need(cfg_.rate_hz > 0, "rate_hz must be positive");
    reset();
  }

  /// Fill d.qdd_cmd (all N entries) from d.v_ext, d.v_u_int, d.D, d.H.
  virtual void commanded_acceleration(ControllerData& d) const noexcept = 0;

  RobotModel model_;
  ControllerConfig cfg_;
  ControllerData data_;
};

/// EIC, eqs. (3)-(6): v^int = -D_ua^+ (H_u + D_uu v_u^int) for all of q_a.
class EicController final : public BalanceController {
 public:
  EicController(const RobotModel& model, ControllerConfig cfg) : BalanceController(model, std::move(cfg)) {}
  ControlLaw law() const override { return ControlLaw::kEic; }

 protected:
  void commanded_acceleration(ControllerData& d) const noexcept override {
    const int n = model_.n(), m = model_.m();
    const MatNd Dua = d.D.block(n, 0, m, n);
    const VecNd rhs = d.H.tail(m) + d.D.block(n, n, m, m) * d.v_u_int;
    const MatNd DDt = Dua * Dua.transpose();
    const VecNd w = DDt.partialPivLu().solve(rhs);
    d.qdd_cmd.head(n) = -Dua.transpose() * w;  // eq. (5), D_ua^+ = D_ua^T (D_ua D_ua^T)^-1
    d.qdd_cmd.tail(m) = d.v_u_int;
  }
};

/// PEIC, eqs. (23)-(25): q_a = [q_aa; q_au]; q_aa follows v_a^ext, q_au
/// balances: vhat^int = -(Dbar^u_ua)^-1 (H_un + Dbar_uu vhat_u^int),
/// H_un = Dbar^a_ua v_a^ext + H_u^gp.
class PeicController final : public BalanceController {
 public:
  PeicController(const RobotModel& model, ControllerConfig cfg) : BalanceController(model, std::move(cfg)) {
    const int n = model_.n(), m = model_.m();
    if (int(cfg_.balance_coords.size()) != m)
      throw std::invalid_argument("PEIC: balance_coords (q_au) needs m = " + std::to_string(m) + " indices");
    is_au_.assign(n, false);
    for (int i : cfg_.balance_coords) {
      if (i < 0 || i >= n || is_au_[i]) throw std::invalid_argument("PEIC: balance_coords must be distinct indices in [0, n)");
      is_au_[i] = true;
    }
  }
  ControlLaw law() const override { return ControlLaw::kPeic; }

 protected:
  void commanded_acceleration(ControllerData& d) const noexcept override {
    const int n = model_.n(), m = model_.m();
    VecNd Hun = d.H.tail(m) + d.D.block(n, n, m, m) * d.v_u_int;
    MatNd Du(m, m);
    for (int j = 0; j < n; ++j) {
      if (is_au_[j]) continue;
      d.qdd_cmd[j] = d.v_ext[j];                       // q_aa: v_a^ext, eq. (25)
      Hun += d.D.block(n, j, m, 1) * d.v_ext[j];       // Dbar^a_ua qdd_aa in H_un, eq. (24c)
    }
    for (int k = 0; k < m; ++k) Du.col(k) = d.D.block(n, cfg_.balance_coords[k], m, 1);
    const VecNd vint = -Du.partialPivLu().solve(Hun);  // eq. (25)
    for (int k = 0; k < m; ++k) d.qdd_cmd[cfg_.balance_coords[k]] = vint[k];
    d.qdd_cmd.tail(m) = d.v_u_int;
  }

 private:
  std::vector<bool> is_au_;
};

}  // namespace peic::control
