// EIC-based balance control: EIC, eqs. (3)-(6), and PEIC, eqs. (23)-(25),
// on a RobotModel (the physical model, or S^gp of eq. (16)).
//
// One step, shared by both laws:
//   v^ext   = qdd_a^d - k_p1(Sigma_a) e_a - k_d1(Sigma_a) edot_a          eq. (19)
//   qhat_u^e = argmin ||Gamma(q_u; v^ext)||                               eq. (20)
//   v_u^int = qdd_u^e - k_p2(Sigma_u) ehat_u - k_d2(Sigma_u) edot_u       eq. (21)
// then a law-specific commanded acceleration qdd* of all coordinates and
//   u = [Dbar qdd* + H^gp(x*)]_a,  x* = (q, qd, qdd*)              eqs. (6), (25)
// with qdd*_u = v_u^int, the unactuated acceleration the law imposes; with an
// exact model the closed loop is qdd = qdd* (error dynamics of eq. (26)).
//
// The unactuated rows with a GP (GpSolve::kNewton, the default). H^gp depends
// on qdd through x = (q, qd, qdd) (eq. (16)), so the row the law enforces,
//   g(z) = [Dbar qdd*(z) + Hbar + mu(q, qd, qdd*(z))]_u = 0,
// is nonlinear in the unknown actuated accelerations z (EIC: all of qdd_a,
// eq. (5); PEIC: qdd_au, eq. (25), with qdd_aa = v_a^ext fixed; qdd_u = v_u^int
// in both). It is solved by Newton's method, J = dg/dz = Dbar_{u,z} + dmu_u/dz
// analytically (ResidualModel::mean_free, only qdd_z free in the GP input) through the GP
// mean, warm-started from the last step's qdd*:
//   z+ = J^T (J J^T)^-1 (J z - g)   (EIC, n > m: the min-norm solution of the
//        linearized row, = D_ua^+ of eq. (5) when mu does not depend on qdd;
//        n = m and PEIC: the plain Newton step z - J^-1 g),
// each step bounded to |dz|_inf <= newton_max_step. A near-singular J
// (sigma_min(J) < newton_singular_tol sigma_max(Dbar_{u,z})) or a non-finite
// iterate falls back to the last qdd* (counted: ControllerData::gp_solve_failures).
// Why not a fixed point on qdd (GpSolve::kFixedPoint, the old gp_passes): it
// converges only if |dmu_u/dz| < |Dbar_{u,z}|; on the data manifold
// dmu_u/dqdd_a = Dbar_uu D_uu^-1 D_ua - Dbar_ua, which for the Furuta S^n2
// (Dbar_ua = +0.01) is about -0.03: ratio -3, divergent (test/control/laws_test.cpp).
// The gains are scheduled on the variances at (q, qd, previous qdd*) (the
// variance at x* would feed back into v^ext and so into x* itself).
//
// Design decisions (see docs in configs/README.md):
//  * the BEM derivatives in eq. (21) are neglected by default (qdot_u^e =
//    qddot_u^e = 0) or, optionally, qdot_u^e is a first-order filtered
//    difference of the BEM; the pole analysis (analysis.hpp) decides;
//  * D_ua^+ of eq. (5) is the Moore-Penrose inverse D_ua^T (D_ua D_ua^T)^-1
//    (the paper's (D^T D)^-1 D^T is singular for n > m; both equal
//    V Lambda^+ U^T of eq. (7) for full-rank D_ua).
#pragma once

#include <algorithm>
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
/// The BEM derivatives qdot_u^e, qddot_u^e of eq. (21): neglected; qdot_u^e from a
/// filtered difference of the estimate; or both from the BEM along the reference
/// (eq. (20) at q_a = q_a^d, qd_a = qd_a^d, v^ext = qdd_a^d: state-independent
/// feedforward, so the closed loop keeps the poles of kNeglect).
enum class BemDerivative { kNeglect, kFiltered, kReference };
/// How the unactuated rows are solved for qdd* when H^gp depends on qdd (see above).
enum class GpSolve { kNewton, kFixedPoint };

/// Immutable settings of one controller (from the experiment config).
struct ControllerConfig {
  Trajectory reference;            ///< q_a^d, n coordinates
  GainSchedule gains;              ///< eqs. (19), (21)
  VecNd u_max;                     ///< |u_i| <= u_max_i, n entries
  BemOptions bem;
  BemDerivative bem_derivative = BemDerivative::kNeglect;
  double bem_derivative_cutoff_hz = 5.0;  ///< for kFiltered
  /// First-order low-pass on the BEM estimate that eq. (21) tracks [Hz]; 0: off
  /// (the solver's own solution, warm start of the next solve, stays unfiltered).
  double bem_filter_hz = 0.0;
  double rate_hz = 400.0;                 ///< control rate (step period for the filter)
  std::vector<int> balance_coords;        ///< PEIC: indices of q_au within q_a (m entries), eq. (23)
  /// With a GP: the solve of the unactuated rows (see the file comment).
  GpSolve gp_solve = GpSolve::kNewton;
  int newton_iterations = 8;         ///< kNewton: at most this many Newton steps
  double newton_tolerance = 1e-12;   ///< kNewton: stop when |g|_inf <= tol (1 + |Dbar_u qdd*| + |Hbar_u|)
  double newton_max_step = 200.0;    ///< kNewton: |dz|_inf per step [rad/s^2]
  double newton_singular_tol = 1e-3; ///< kNewton: fallback when sigma_min(J) < tol sigma_max(Dbar_{u,z})
  /// kFixedPoint only: how often H^gp is evaluated per step. Pass 1 uses the previous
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
  VecNd qe, qe_prev, qe_dot;        ///< BEM estimate eq. (20) as eq. (21) uses it, its previous value, its derivative
  VecNd qe_solve;                   ///< the solver's last solution of eq. (20) (warm start; qe = qe_solve unless filtered)
  VecNd qe_ddot;                    ///< qddot_u^e used in eq. (21) (kReference; else 0)
  VecNd qe_ref[3];                  ///< kReference: the BEM along the reference at t - h, t, t + h
  VecNd ref_q, ref_qd, ref_qa, ref_qda, ref_qdda;  ///< kReference scratch
  double ref_t = 0.0;               ///< kReference: t of qe_ref[1]
  bool ref_started = false;
  long ref_bem_failures = 0;        ///< kReference: reference BEM solves that failed (last value kept)
  VecNd e_u;                        ///< ehat_u = q_u - qhat_u^e
  VecNd v_u_int;                    ///< eq. (21)
  VecNd qdd_cmd;                    ///< qdd* (all coordinates)
  VecNd qdd_gp;                     ///< the previous step's qdd* (gain variances, Newton warm start)
  MatNd D;                          ///< Dbar(q)
  VecNd H;                          ///< H^gp at x* = (q, qd, qdd*) (kNewton) -- what u uses
  VecNd Hbar;                       ///< Hbar(q, qd) of the nominal model
  BemStatus bem;                    ///< last BEM solve
  int gp_iterations = 0;            ///< Newton steps of this step's row solve
  double gp_row_residual = 0.0;     ///< |g|_inf of the unactuated rows at qdd* (with a GP)
  bool gp_solve_ok = true;          ///< this step's row solve converged (else: fallback or unconverged)
  long steps = 0, bem_failures = 0, bem_timeouts = 0, saturations = 0;
  long gp_solve_failures = 0;       ///< fallbacks to the last qdd* (singular J / non-finite)
  long gp_solve_unconverged = 0;    ///< Newton hit newton_iterations (last iterate used if |g| decreased)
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
    d.bem = solve_bem(model_, cfg_.bem, s.q, s.qd, d.v_ext, d.qe_solve);
    if (!d.bem.ok) ++d.bem_failures;
    if (d.bem.timed_out) ++d.bem_timeouts;
    if (cfg_.bem_filter_hz > 0.0 && d.started) {
      const double a = bem_filter_a_;
      d.qe = a * d.qe + (1.0 - a) * d.qe_solve;
    } else {
      d.qe = d.qe_solve;
    }
    // BEM derivative used in eq. (21)
    if (cfg_.bem_derivative == BemDerivative::kFiltered && d.started) {
      const double dt = 1.0 / cfg_.rate_hz;
      const double a = bem_derivative_a_;
      d.qe_dot = a * d.qe_dot + (1.0 - a) * (d.qe - d.qe_prev) / dt;
    } else if (cfg_.bem_derivative == BemDerivative::kReference) {
      reference_bem_derivatives(t, d);
    } else {
      d.qe_dot.setZero(m);
    }
    d.qe_prev = d.qe;
    d.started = true;
    // eq. (21); qddot_u^e = 0 unless kReference
    d.e_u = s.q.tail(m) - d.qe;
    d.v_u_int = d.qe_ddot - d.kp2.cwiseProduct(d.e_u) - d.kd2.cwiseProduct(s.qd.tail(m) - d.qe_dot);
    // law-specific qdd*, then u = [Dbar qdd* + H^gp]_a
    d.qdd_cmd.resize(N);
    if (model_.has_residual() && cfg_.gp_solve == GpSolve::kNewton) {
      solve_rows_newton(s, d);
      // the actuated rows at the consistent x* = (q, qd, qdd*)
      model_.evaluate_mean(s.q, s.qd, d.qdd_cmd, d.D, d.H, d.x);
    } else {
      commanded_acceleration(d);
      for (int pass = 1; pass < cfg_.gp_passes && model_.has_residual(); ++pass) {
        model_.evaluate_mean(s.q, s.qd, d.qdd_cmd, d.D, d.H, d.x);  // the gains keep the first pass's variances
        commanded_acceleration(d);
      }
      if (model_.has_residual()) d.gp_row_residual = row_residual_inf(s, d);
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
    d.qe_solve.setZero(m);
    d.qe_ddot.setZero(m);
    for (VecNd& v : d.qe_ref) v.setZero(m);
    d.ref_q.setZero(N);
    d.ref_qd.setZero(N);
    d.ref_qa.setZero(n);
    d.ref_qda.setZero(n);
    d.ref_qdda.setZero(n);
    d.qe_prev.setZero(m);
    d.qe_dot.setZero(m);
    d.qdd_gp.setZero(N);
    d.qdd_cmd.setZero(N);
    d.var.setZero(N);
    d.D.setZero(N, N);
    d.H.setZero(N);
    d.Hbar.setZero(N);
    (void)n;
  }

  const ControllerData& data() const { return data_; }

 private:
  /// kReference: qe^d(t) from eq. (20) along the reference, one solve per step at
  /// t + h (warm-started), derivatives by central differences over t - h, t, t + h.
  void reference_bem_derivatives(double t, ControllerData& d) noexcept {
    const int n = model_.n(), m = model_.m();
    const double h = 1.0 / cfg_.rate_hz;
    auto solve_at = [&](double tau, VecNd& qe) {
      cfg_.reference.eval(tau, d.ref_qa, d.ref_qda, d.ref_qdda);
      d.ref_q.head(n) = d.ref_qa;
      d.ref_qd.head(n) = d.ref_qda;
      d.ref_q.tail(m).setZero();
      d.ref_qd.tail(m).setZero();
      if (!solve_bem(model_, cfg_.bem, d.ref_q, d.ref_qd, d.ref_qdda, qe).ok) ++d.ref_bem_failures;
    };
    if (d.ref_started && std::abs(t - (d.ref_t + h)) < 0.25 * h) {
      d.qe_ref[0] = d.qe_ref[1];
      d.qe_ref[1] = d.qe_ref[2];
      // warm start (and the value kept if the solve fails): the linear extrapolation
      d.qe_ref[2] = 2.0 * d.qe_ref[1] - d.qe_ref[0];
      solve_at(t + h, d.qe_ref[2]);
    } else {  // first step or a jump in t: a fresh history
      d.qe_ref[1] = d.qe_solve;
      solve_at(t, d.qe_ref[1]);
      d.qe_ref[0] = d.qe_ref[1];
      solve_at(t - h, d.qe_ref[0]);
      d.qe_ref[2] = d.qe_ref[1];
      solve_at(t + h, d.qe_ref[2]);
      d.ref_started = true;
    }
    d.ref_t = t;
    d.qe_dot = (d.qe_ref[2] - d.qe_ref[0]) / (2.0 * h);
    d.qe_ddot = (d.qe_ref[2] - 2.0 * d.qe_ref[1] + d.qe_ref[0]) / (h * h);
  }

 public:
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
    bem_filter_a_ = std::exp(-2.0 * M_PI * cfg_.bem_filter_hz / cfg_.rate_hz);
    bem_derivative_a_ = std::exp(-2.0 * M_PI * cfg_.bem_derivative_cutoff_hz / cfg_.rate_hz);
    reset();
  }

  /// Fill d.qdd_cmd (all N entries) from d.v_ext, d.v_u_int, d.D, d.H
  /// (H^gp at a fixed x: linear in qdd*).
  virtual void commanded_acceleration(ControllerData& d) const noexcept = 0;

  /// kNewton: set the fixed entries of d.qdd_cmd (qdd_u = v_u^int; PEIC:
  /// qdd_aa = v_a^ext) and list the unknown coordinates z; returns their number.
  virtual int row_unknowns(ControllerData& d, int* idx) const noexcept = 0;

  /// |g|_inf of the unactuated rows [Dbar qdd* + Hbar + mu(q, qd, qdd*)]_u at d.qdd_cmd.
  double row_residual_inf(const SensorReading& s, ControllerData& d) const noexcept {
    const int n = model_.n(), m = model_.m(), N = n + m;
    model_.model().bias(s.q, s.qd, d.Hbar);
    fill_x(s, d.qdd_cmd, d.x);
    double r = 0.0;
    for (int i = 0; i < m; ++i) {
      double g = d.Hbar[n + i] + model_.residual()->mean_channel(n + i, d.x);
      for (int j = 0; j < N; ++j) g += d.D(n + i, j) * d.qdd_cmd[j];
      r = std::max(r, std::abs(g));
    }
    return r;
  }

  static void fill_x(const SensorReading& s, const VecNd& qdd, double* x) noexcept {
    const int N = static_cast<int>(s.q.size());
    for (int i = 0; i < N; ++i) {
      x[i] = s.q[i];
      x[N + i] = s.qd[i];
      x[2 * N + i] = qdd[i];
    }
  }

  /// Newton solve of the unactuated rows for the unknown accelerations (file comment).
  /// Uses d.D (Dbar(q)); writes d.qdd_cmd, d.Hbar, the gp_* fields. Allocation-free.
  void solve_rows_newton(const SensorReading& s, ControllerData& d) noexcept {
    const int n = model_.n(), m = model_.m(), N = n + m;
    int idx[kMaxDof];
    const int k = row_unknowns(d, idx);
    model_.model().bias(s.q, s.qd, d.Hbar);
    for (int j = 0; j < k; ++j) d.qdd_cmd[idx[j]] = d.qdd_gp[idx[j]];  // warm start: the last qdd*
    // mu_u and dmu_u/dz with only qdd_z free in x = (q, qd, qdd*): the rest is fixed for the solve
    int free[kMaxDof];
    double zf[kMaxDof], grad[kMaxDof];
    fill_x(s, d.qdd_cmd, d.x);
    for (int j = 0; j < k; ++j) free[j] = 2 * N + idx[j];
    model_.residual()->fix_inputs(d.x, free, k, n, N);
    // sigma_max(Dbar_{u,z}) for the singularity test (m <= 2: closed form of S = A A^T)
    auto sym_eigs = [m](const MatNd& S, double& lmin, double& lmax) {
      if (m == 1) {
        lmin = lmax = S(0, 0);
        return;
      }
      const double a = S(0, 0), b = S(0, 1), c = S(1, 1);
      const double mid = 0.5 * (a + c), rad = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
      lmin = mid - rad;
      lmax = mid + rad;
    };
    MatNd Dz(m, k), J(m, k), S(m, m);
    VecNd g(m), z(k), rhs(m), w(m), znew(k);
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < k; ++j) Dz(i, j) = d.D(n + i, idx[j]);
    S.noalias() = Dz * Dz.transpose();
    double lmin, lmax;
    sym_eigs(S, lmin, lmax);
    const double dz_scale = std::sqrt(std::max(lmax, 0.0));
    bool ok = true, converged = false;
    double g0 = -1.0, gnorm = 0.0;
    int it = 0;
    for (;; ++it) {
      // g and J at the current qdd*
      for (int j = 0; j < k; ++j) zf[j] = d.qdd_cmd[idx[j]];
      double scale = 1.0;
      gnorm = 0.0;
      for (int i = 0; i < m; ++i) {
        double gi = d.Hbar[n + i], dq = 0.0;
        for (int j = 0; j < N; ++j) {
          gi += d.D(n + i, j) * d.qdd_cmd[j];
          dq += std::abs(d.D(n + i, j) * d.qdd_cmd[j]);
        }
        gi += model_.residual()->mean_free(n + i, zf, grad);
        for (int j = 0; j < k; ++j) J(i, j) = Dz(i, j) + grad[j];
        g[i] = gi;
        gnorm = std::max(gnorm, std::abs(gi));
        scale = std::max(scale, 1.0 + dq + std::abs(d.Hbar[n + i]));
      }
      if (g0 < 0) g0 = gnorm;
      if (!std::isfinite(gnorm) || !J.allFinite()) {
        ok = false;
        break;
      }
      if (gnorm <= cfg_.newton_tolerance * scale) {
        converged = true;
        break;
      }
      if (it >= cfg_.newton_iterations) break;
      S.noalias() = J * J.transpose();
      sym_eigs(S, lmin, lmax);
      const double smin = std::sqrt(std::max(lmin, 0.0));
      if (!(smin > cfg_.newton_singular_tol * dz_scale)) {
        ok = false;
        break;
      }
      for (int j = 0; j < k; ++j) z[j] = d.qdd_cmd[idx[j]];
      rhs.noalias() = J * z;
      rhs -= g;
      if (m == 1) {
        w[0] = rhs[0] / S(0, 0);
      } else {
        const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
        w[0] = (S(1, 1) * rhs[0] - S(0, 1) * rhs[1]) / det;
        w[1] = (S(0, 0) * rhs[1] - S(1, 0) * rhs[0]) / det;
      }
      znew.noalias() = J.transpose() * w;  // min-norm solution of J z+ = J z - g
      double step = (znew - z).cwiseAbs().maxCoeff();
      const double f = step > cfg_.newton_max_step ? cfg_.newton_max_step / step : 1.0;
      for (int j = 0; j < k; ++j) d.qdd_cmd[idx[j]] = z[j] + f * (znew[j] - z[j]);
    }
    if (ok && !converged && !(gnorm < g0)) ok = false;  // no progress at all: fall back
    if (!ok) {
      for (int j = 0; j < k; ++j) d.qdd_cmd[idx[j]] = d.qdd_gp[idx[j]];
      ++d.gp_solve_failures;
    } else if (!converged) {
      ++d.gp_solve_unconverged;
    }
    d.gp_solve_ok = ok && converged;
    d.gp_iterations = it;
    d.gp_row_residual = ok ? gnorm : row_residual_inf(s, d);
  }

  RobotModel model_;
  ControllerConfig cfg_;
  double bem_filter_a_ = 0.0, bem_derivative_a_ = 0.0;  // first-order filter poles exp(-2 pi f / rate)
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
  int row_unknowns(ControllerData& d, int* idx) const noexcept override {
    const int n = model_.n(), m = model_.m();
    d.qdd_cmd.tail(m) = d.v_u_int;
    for (int j = 0; j < n; ++j) idx[j] = j;  // all of qdd_a, eq. (5)
    return n;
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
  int row_unknowns(ControllerData& d, int* idx) const noexcept override {
    const int n = model_.n(), m = model_.m();
    for (int j = 0; j < n; ++j)
      if (!is_au_[j]) d.qdd_cmd[j] = d.v_ext[j];  // q_aa: v_a^ext, eq. (25)
    d.qdd_cmd.tail(m) = d.v_u_int;
    for (int k = 0; k < m; ++k) idx[k] = cfg_.balance_coords[k];  // q_au, eq. (25)
    return m;
  }

 private:
  std::vector<bool> is_au_;
};

}  // namespace peic::control
