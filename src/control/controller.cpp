#include "peic/control/controller.hpp"

#include "peic/control/linearization.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace peic::control {

ControllerModel::ControllerModel(const RobotModel& robot_model, ControllerConfig cfg, ControlLaw control_law)
    : robot(robot_model), config(std::move(cfg)), law(control_law) {
  const int n = robot.n(), m = robot.m();
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("controller for model '" + robot.model().name() + "': " + what);
  };
  need(m >= 1 && m <= n, "the EIC needs at least as many actuated as unactuated coordinates (rank D_ua = m, eq. (5)); "
                         "the model has n = " + std::to_string(n) + ", m = " + std::to_string(m));
  need(config.reference.size() == n, "reference has " + std::to_string(config.reference.size()) +
                                         " coordinates, the model has n = " + std::to_string(n));
  if (law != ControlLaw::kLqr) {
    need(int(config.gains.kp1.size()) == n && int(config.gains.kd1.size()) == n, "k_p1, k_d1 need n entries");
    need(int(config.gains.kp2.size()) == m && int(config.gains.kd2.size()) == m, "k_p2, k_d2 need m entries");
  }
  need(config.u_max.size() == n && (config.u_max.array() > 0).all(), "input limits need n positive entries");
  need(config.rate_hz > 0, "rate_hz must be positive");
  bem_filter_a = std::exp(-2.0 * M_PI * config.bem_filter_hz / config.rate_hz);
  bem_derivative_a = std::exp(-2.0 * M_PI * config.bem_derivative_cutoff_hz / config.rate_hz);
  if (law == ControlLaw::kLqr) {
    const int N = n + m;
    need(config.lqr_q.size() == 2 * N && (config.lqr_q.array() >= 0).all() && config.lqr_q.allFinite(),
         "LQR: q needs 2N = " + std::to_string(2 * N) + " finite weights >= 0 (q, then qd)");
    need(config.lqr_r.size() == n && (config.lqr_r.array() > 0).all() && config.lqr_r.allFinite(),
         "LQR: r needs n = " + std::to_string(n) + " finite weights > 0");
    // the equilibrium: q_a at the reference's offsets, q_u balanced at rest (eq. (20), v = 0)
    std::unique_ptr<ResidualWorkspace> ws = robot.has_residual() ? robot.residual()->make_workspace() : nullptr;
    VecNd q = VecNd::Zero(N), qd = VecNd::Zero(N), v = VecNd::Zero(n), qe = VecNd::Zero(m);
    for (int i = 0; i < n; ++i) q[i] = config.reference.coordinates()[i].offset;
    BemOptions bo = config.bem;
    bo.time_budget_s = 0.0;
    need(solve_bem(robot, ws.get(), bo, q, qd, v, qe).ok, "LQR: no balance equilibrium at rest (eq. (20)) to linearize at");
    q.tail(m) = qe;
    MatNd D(N, N);
    VecNd H(N);
    double x[3 * kMaxDof];
    robot.evaluate_mean(q, qd, VecNd::Zero(N), D, H, x, ws.get());
    const VecNd u_eq = H.head(n);
    Eigen::MatrixXd Phi, Gam, K;
    try {
      const PlantJacobian J = plant_jacobian(robot, q, qd, u_eq);
      zoh(J.Ap, J.Bp, 1.0 / config.rate_hz, Phi, Gam);
      K = dlqr(Phi, Gam, Eigen::MatrixXd(config.lqr_q.asDiagonal()), Eigen::MatrixXd(config.lqr_r.asDiagonal()));
    } catch (const std::invalid_argument& e) {
      need(false, std::string("LQR about the equilibrium: ") + e.what());
    }
    lqr_gain = K;
    lqr_q_eq = q;
  }
  if (law == ControlLaw::kPeic) {
    if (int(config.balance_coords.size()) != m)
      throw std::invalid_argument("PEIC: balance_coords (q_au) needs m = " + std::to_string(m) + " indices");
    is_au.assign(n, false);
    for (int i : config.balance_coords) {
      if (i < 0 || i >= n || is_au[i]) throw std::invalid_argument("PEIC: balance_coords must be distinct indices in [0, n)");
      is_au[i] = true;
    }
  }
}

ControllerData::ControllerData(const ControllerModel& model) { reset(model, *this); }

void reset(const ControllerModel& model, ControllerData& d) {
  const int n = model.n(), m = model.m(), N = n + m;
  std::unique_ptr<ResidualWorkspace> ws = std::move(d.residual_ws);
  if (!ws && model.robot.has_residual()) ws = model.robot.residual()->make_workspace();
  d = ControllerData{};
  d.residual_ws = std::move(ws);
  d.qe.setZero(m);
  d.qe_solve.setZero(m);
  d.qe_ddot.setZero(m);
  d.qddda_ref.setZero(n);
  d.qdddda_ref.setZero(n);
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
}

namespace {

void fill_x(const SensorReading& s, const VecNd& qdd, double* x) noexcept {
  const int N = static_cast<int>(s.q.size());
  for (int i = 0; i < N; ++i) {
    x[i] = s.q[i];
    x[N + i] = s.qd[i];
    x[2 * N + i] = qdd[i];
  }
}

/// Fill d.qdd_cmd (all N entries) from d.v_ext, d.v_u_int, d.D, d.H (H^gp at a fixed x:
/// linear in qdd*). EIC eq. (5); PEIC eqs. (24c), (25).
void commanded_acceleration(const ControllerModel& model, ControllerData& d) noexcept {
  const int n = model.n(), m = model.m();
  if (model.law == ControlLaw::kEic) {
    const MatNd Dua = d.D.block(n, 0, m, n);
    const VecNd rhs = d.H.tail(m) + d.D.block(n, n, m, m) * d.v_u_int;
    const MatNd DDt = Dua * Dua.transpose();
    const VecNd w = DDt.partialPivLu().solve(rhs);
    d.qdd_cmd.head(n) = -Dua.transpose() * w;  // eq. (5), D_ua^+ = D_ua^T (D_ua D_ua^T)^-1
    d.qdd_cmd.tail(m) = d.v_u_int;
    return;
  }
  const std::vector<int>& au = model.config.balance_coords;
  VecNd Hun = d.H.tail(m) + d.D.block(n, n, m, m) * d.v_u_int;
  MatNd Du(m, m);
  for (int j = 0; j < n; ++j) {
    if (model.is_au[j]) continue;
    d.qdd_cmd[j] = d.v_ext[j];                  // q_aa: v_a^ext, eq. (25)
    Hun += d.D.block(n, j, m, 1) * d.v_ext[j];  // Dbar^a_ua qdd_aa in H_un, eq. (24c)
  }
  for (int k = 0; k < m; ++k) Du.col(k) = d.D.block(n, au[k], m, 1);
  const VecNd vint = -Du.partialPivLu().solve(Hun);  // eq. (25)
  for (int k = 0; k < m; ++k) d.qdd_cmd[au[k]] = vint[k];
  d.qdd_cmd.tail(m) = d.v_u_int;
}

/// kNewton: set the fixed entries of d.qdd_cmd (qdd_u = v_u^int; PEIC: qdd_aa = v_a^ext)
/// and list the unknown coordinates z (EIC: all of qdd_a, eq. (5); PEIC: qdd_au, eq. (25)).
int row_unknowns(const ControllerModel& model, ControllerData& d, int* idx) noexcept {
  const int n = model.n(), m = model.m();
  if (model.law == ControlLaw::kEic) {
    d.qdd_cmd.tail(m) = d.v_u_int;
    for (int j = 0; j < n; ++j) idx[j] = j;
    return n;
  }
  for (int j = 0; j < n; ++j)
    if (!model.is_au[j]) d.qdd_cmd[j] = d.v_ext[j];
  d.qdd_cmd.tail(m) = d.v_u_int;
  for (int k = 0; k < m; ++k) idx[k] = model.config.balance_coords[k];
  return m;
}

/// |g|_inf of the unactuated rows [Dbar qdd* + Hbar + mu(q, qd, qdd*)]_u at d.qdd_cmd.
double row_residual_inf(const ControllerModel& model, const SensorReading& s, ControllerData& d) noexcept {
  const int n = model.n(), m = model.m(), N = n + m;
  model.robot.model().bias(s.q, s.qd, d.Hbar);
  fill_x(s, d.qdd_cmd, d.x);
  double r = 0.0;
  for (int i = 0; i < m; ++i) {
    double g = d.Hbar[n + i] + model.robot.residual()->mean_channel(*d.residual_ws, n + i, d.x);
    for (int j = 0; j < N; ++j) g += d.D(n + i, j) * d.qdd_cmd[j];
    r = std::max(r, std::abs(g));
  }
  return r;
}

/// Newton solve of the unactuated rows for the unknown accelerations (header comment).
/// Uses d.D (Dbar(q)); writes d.qdd_cmd, d.Hbar, the gp_* fields. Allocation-free.
void solve_rows_newton(const ControllerModel& model, const SensorReading& s, ControllerData& d) noexcept {
  const ControllerConfig& cfg = model.config;
  const ResidualModel& residual = *model.robot.residual();
  ResidualWorkspace& ws = *d.residual_ws;
  const int n = model.n(), m = model.m(), N = n + m;
  int idx[kMaxDof];
  const int k = row_unknowns(model, d, idx);
  model.robot.model().bias(s.q, s.qd, d.Hbar);
  for (int j = 0; j < k; ++j) d.qdd_cmd[idx[j]] = d.qdd_gp[idx[j]];  // warm start: the last qdd*
  // mu_u and dmu_u/dz with only qdd_z free in x = (q, qd, qdd*): the rest is fixed for the solve
  int free[kMaxDof];
  double zf[kMaxDof], grad[kMaxDof];
  fill_x(s, d.qdd_cmd, d.x);
  for (int j = 0; j < k; ++j) free[j] = 2 * N + idx[j];
  residual.fix_inputs(ws, d.x, free, k, n, N);
  // the extreme eigenvalues of S = A A^T for the singularity test: closed form for m <= 2,
  // Eigen's fixed-capacity symmetric solver (no heap) beyond
  auto sym_eigs = [m](const MatNd& S, double& lmin, double& lmax) {
    if (m == 1) {
      lmin = lmax = S(0, 0);
      return;
    }
    if (m == 2) {
      const double a = S(0, 0), b = S(0, 1), c = S(1, 1);
      const double mid = 0.5 * (a + c), rad = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
      lmin = mid - rad;
      lmax = mid + rad;
      return;
    }
    const Eigen::SelfAdjointEigenSolver<MatNd> eig(S, Eigen::EigenvaluesOnly);
    lmin = eig.eigenvalues().minCoeff();
    lmax = eig.eigenvalues().maxCoeff();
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
      gi += residual.mean_free(ws, n + i, zf, grad);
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
    if (gnorm <= cfg.newton_tolerance * scale) {
      converged = true;
      break;
    }
    if (it >= cfg.newton_iterations) break;
    S.noalias() = J * J.transpose();
    sym_eigs(S, lmin, lmax);
    const double smin = std::sqrt(std::max(lmin, 0.0));
    if (!(smin > cfg.newton_singular_tol * dz_scale)) {
      ok = false;
      break;
    }
    for (int j = 0; j < k; ++j) z[j] = d.qdd_cmd[idx[j]];
    rhs.noalias() = J * z;
    rhs -= g;
    if (m == 1) {
      w[0] = rhs[0] / S(0, 0);
    } else if (m == 2) {
      const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
      w[0] = (S(1, 1) * rhs[0] - S(0, 1) * rhs[1]) / det;
      w[1] = (S(0, 0) * rhs[1] - S(1, 0) * rhs[0]) / det;
    } else {
      w = S.ldlt().solve(rhs);  // S is symmetric positive definite here (smin checked above)
    }
    znew.noalias() = J.transpose() * w;  // min-norm solution of J z+ = J z - g
    double step = (znew - z).cwiseAbs().maxCoeff();
    const double f = step > cfg.newton_max_step ? cfg.newton_max_step / step : 1.0;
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
  d.gp_row_residual = ok ? gnorm : row_residual_inf(model, s, d);
}

/// kReference: qe^d(t) from eq. (20) along the reference, one solve per step at
/// t + h (warm-started), derivatives by central differences over t - h, t, t + h.
void reference_bem_derivatives(const ControllerModel& model, double t, ControllerData& d) noexcept {
  const ControllerConfig& cfg = model.config;
  const int n = model.n(), m = model.m();
  const double h = 1.0 / cfg.rate_hz;
  auto solve_at = [&](double tau, VecNd& qe) {
    cfg.reference.eval(tau, d.ref_qa, d.ref_qda, d.ref_qdda);
    d.ref_q.head(n) = d.ref_qa;
    d.ref_qd.head(n) = d.ref_qda;
    d.ref_q.tail(m).setZero();
    d.ref_qd.tail(m).setZero();
    if (!solve_bem(model.robot, d.residual_ws.get(), cfg.bem, d.ref_q, d.ref_qd, d.ref_qdda, qe).ok) ++d.ref_bem_failures;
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

/// Gamma(q_u; q_a, qd_a, v^ext) of eq. (4) at qd_u = qdd_u = 0, as the BEM solve builds it
/// (bem.hpp): [Dbar (v, 0) + Hbar(q, (qd_a, 0)) + mu(q, (qd_a, 0), (v, 0))]_u. T: double or Jet.
template <class T>
void bem_residual(const RobotModel& robot, ResidualWorkspace* ws, const T* qa, const T* qu, const T* qda, const T* v,
                  T* res) noexcept {
  const int n = robot.n(), m = robot.m(), N = n + m;
  VecN<T> q(N), qd(N);
  for (int i = 0; i < n; ++i) {
    q[i] = qa[i];
    qd[i] = qda[i];
  }
  for (int i = 0; i < m; ++i) {
    q[n + i] = qu[i];
    qd[n + i] = T(0.0);
  }
  MatN<T> D(N, N);
  VecN<T> H(N);
  robot.model().mass(q, D);
  robot.model().bias(q, qd, H);
  T x[3 * kMaxDof];
  for (int i = 0; i < N; ++i) {
    x[i] = q[i];
    x[N + i] = qd[i];
    x[2 * N + i] = i < n ? v[i] : T(0.0);
  }
  for (int i = 0; i < m; ++i) {
    T r = H[n + i];
    for (int j = 0; j < n; ++j) r += D(n + i, j) * v[j];
    if (robot.has_residual()) r += robot.residual()->mean_channel(*ws, n + i, x);
    res[i] = r;
  }
}

/// kImplicit: qdot_u^e, qddot_u^e from the implicit-function derivative of Gamma(qhat_u^e; p) = 0
/// along qdd_a = v^ext (controller.hpp). Jet2 evaluations of Gamma: the directional
/// derivatives along p' and p'', then dGamma/dq_u two columns per evaluation.
void implicit_bem_derivatives(const ControllerModel& model, const SensorReading& s, double t,
                              ControllerData& d) noexcept {
  const RobotModel& robot = model.robot;
  const int n = robot.n(), m = robot.m();
  model.config.reference.eval_higher(t, d.qddda_ref, d.qdddda_ref);
  Jet2 qa[kMaxDof], qda[kMaxDof], v[kMaxDof], qu[kMaxDof], r[kMaxDof];
  for (int j = 0; j < n; ++j) {
    const double edd = d.v_ext[j] - d.qdda_ref[j];                                        // qdd_a = v^ext
    const double vd = d.qddda_ref[j] - d.kp1[j] * d.ed_a[j] - d.kd1[j] * edd;             // v'
    const double vdd = d.qdddda_ref[j] - d.kp1[j] * edd - d.kd1[j] * (vd - d.qddda_ref[j]);  // v''
    qa[j] = Jet2(s.q[j]);
    qa[j].v << s.qd[j], d.v_ext[j];
    qda[j] = Jet2(s.qd[j]);
    qda[j].v << d.v_ext[j], vd;
    v[j] = Jet2(d.v_ext[j]);
    v[j].v << vd, vdd;
  }
  for (int i = 0; i < m; ++i) qu[i] = Jet2(d.qe_solve[i]);
  bem_residual(robot, d.residual_ws.get(), qa, qu, qda, v, r);
  double g1[kMaxDof], g2[kMaxDof];
  for (int i = 0; i < m; ++i) {
    g1[i] = r[i].v[0];  // Gamma_p p'
    g2[i] = r[i].v[1];  // Gamma_p p''
  }
  for (int j = 0; j < n; ++j) {
    qa[j].v.setZero();
    qda[j].v.setZero();
    v[j].v.setZero();
  }
  MatNd Gu(m, m);  // Gamma_u = dGamma/dq_u
  for (int c0 = 0; c0 < m; c0 += 2) {
    for (int i = 0; i < m; ++i) qu[i] = Jet2(d.qe_solve[i]);
    qu[c0].v[0] = 1.0;
    if (c0 + 1 < m) qu[c0 + 1].v[1] = 1.0;
    bem_residual(robot, d.residual_ws.get(), qa, qu, qda, v, r);
    for (int i = 0; i < m; ++i) {
      Gu(i, c0) = r[i].v[0];
      if (c0 + 1 < m) Gu(i, c0 + 1) = r[i].v[1];
    }
  }
  // qdot_u^e = -Gamma_u^-1 Gamma_p p', qddot_u^e = -Gamma_u^-1 Gamma_p p''
  bool ok = true;
  if (m == 1) {
    const double gu = Gu(0, 0);
    ok = std::abs(gu) > 1e-12 && std::isfinite(gu);
    if (ok) {
      d.qe_dot[0] = -g1[0] / gu;
      d.qe_ddot[0] = -g2[0] / gu;
    }
  } else if (m == 2) {
    const double a = Gu(0, 0), b = Gu(0, 1), c = Gu(1, 0), e = Gu(1, 1);
    const double det = a * e - b * c, scale = std::abs(a * e) + std::abs(b * c);
    ok = std::isfinite(det) && std::abs(det) > 1e-12 * scale && scale > 0.0;
    if (ok) {
      d.qe_dot[0] = -(e * g1[0] - b * g1[1]) / det;
      d.qe_dot[1] = -(a * g1[1] - c * g1[0]) / det;
      d.qe_ddot[0] = -(e * g2[0] - b * g2[1]) / det;
      d.qe_ddot[1] = -(a * g2[1] - c * g2[0]) / det;
    }
  } else {
    const Eigen::FullPivLU<MatNd> lu(Gu);
    ok = Gu.allFinite() && lu.rank() == m;
    if (ok) {
      d.qe_dot = -lu.solve(Eigen::Map<const VecNd>(g1, m));
      d.qe_ddot = -lu.solve(Eigen::Map<const VecNd>(g2, m));
    }
  }
  if (!ok || !d.qe_dot.allFinite() || !d.qe_ddot.allFinite()) {
    d.qe_dot.setZero(m);
    d.qe_ddot.setZero(m);
    ++d.implicit_failures;
  }
}

}  // namespace

/// q_a^d and its derivatives at t, and the external errors (every law).
static void reference_and_errors(const ControllerModel& model, ControllerData& d, const SensorReading& s,
                                 double t) noexcept {
  const int n = model.n();
  model.config.reference.eval(t, d.qa_ref, d.qda_ref, d.qdda_ref);
  d.e_a = s.q.head(n) - d.qa_ref;
  d.ed_a = s.qd.head(n) - d.qda_ref;
}

/// ControlLaw::kLqr (controller.hpp): u = u_ff - K (x - x_ref) along the reference and its BEM.
static void lqr_step(const ControllerModel& model, ControllerData& d, const SensorReading& s, double t, Command& out) noexcept {
  const ControllerConfig& cfg = model.config;
  const RobotModel& robot = model.robot;
  const int n = robot.n(), m = robot.m(), N = n + m;
  reference_and_errors(model, d, s, t);
  reference_bem_derivatives(model, t, d);  // qe_ref[1] = qhat_u^e(t), qe_dot, qe_ddot
  d.qe = d.qe_ref[1];
  d.qe_solve = d.qe;
  d.e_u = s.q.tail(m) - d.qe;
  d.var.setZero(N);
  d.ref_q.head(n) = d.qa_ref;
  d.ref_q.tail(m) = d.qe;
  d.ref_qd.head(n) = d.qda_ref;
  d.ref_qd.tail(m) = d.qe_dot;
  d.qdd_cmd.head(n) = d.qdda_ref;
  d.qdd_cmd.tail(m) = d.qe_ddot;
  robot.evaluate_mean(d.ref_q, d.ref_qd, d.qdd_cmd, d.D, d.H, d.x, d.residual_ws.get());
  out.u_unsaturated = d.D.topRows(n) * d.qdd_cmd + d.H.head(n);
  for (int i = 0; i < n; ++i) {
    double fb = 0.0;
    for (int j = 0; j < N; ++j)
      fb += model.lqr_gain(i, j) * (s.q[j] - d.ref_q[j]) + model.lqr_gain(i, N + j) * (s.qd[j] - d.ref_qd[j]);
    out.u_unsaturated[i] -= fb;
  }
  out.u = out.u_unsaturated.cwiseMax(-cfg.u_max).cwiseMin(cfg.u_max);
  out.saturated = (out.u.array() != out.u_unsaturated.array()).any();
  out.bem_ok = true;
  if (out.saturated) ++d.saturations;
  if (!out.u.allFinite()) out.u.setZero(n);
  d.bem_failures = d.ref_bem_failures;
  d.qdd_gp = d.qdd_cmd;
  d.started = true;
  ++d.steps;
}

void step(const ControllerModel& model, ControllerData& d, const SensorReading& s, double t, Command& out) noexcept {
  if (model.law == ControlLaw::kLqr) {
    lqr_step(model, d, s, t, out);
    return;
  }
  const ControllerConfig& cfg = model.config;
  const RobotModel& robot = model.robot;
  const int n = robot.n(), m = robot.m(), N = n + m;
  reference_and_errors(model, d, s, t);
  // S^gp at x = (q, qd, previous qdd*), eq. (16)
  robot.evaluate(s.q, s.qd, d.qdd_gp, d.D, d.H, d.var, d.x, d.residual_ws.get());
  // scheduled gains, eqs. (19), (21)
  VecNd var_a = d.var.head(n), var_u = d.var.tail(m);
  GainSchedule::eval(cfg.gains.kp1, var_a, d.kp1);
  GainSchedule::eval(cfg.gains.kd1, var_a, d.kd1);
  GainSchedule::eval(cfg.gains.kp2, var_u, d.kp2);
  GainSchedule::eval(cfg.gains.kd2, var_u, d.kd2);
  // eq. (19)
  d.v_ext = d.qdda_ref - d.kp1.cwiseProduct(d.e_a) - d.kd1.cwiseProduct(d.ed_a);
  // eq. (20), warm-started from the last estimate
  d.bem = solve_bem(robot, d.residual_ws.get(), cfg.bem, s.q, s.qd, d.v_ext, d.qe_solve);
  if (!d.bem.ok) ++d.bem_failures;
  if (d.bem.timed_out) ++d.bem_timeouts;
  if (cfg.bem_filter_hz > 0.0 && d.started) {
    const double a = model.bem_filter_a;
    d.qe = a * d.qe + (1.0 - a) * d.qe_solve;
  } else {
    d.qe = d.qe_solve;
  }
  // BEM derivative used in eq. (21)
  if (cfg.bem_derivative == BemDerivative::kFiltered && d.started) {
    const double dt = 1.0 / cfg.rate_hz;
    const double a = model.bem_derivative_a;
    d.qe_dot = a * d.qe_dot + (1.0 - a) * (d.qe - d.qe_prev) / dt;
  } else if (cfg.bem_derivative == BemDerivative::kReference) {
    reference_bem_derivatives(model, t, d);
  } else if (cfg.bem_derivative == BemDerivative::kImplicit) {
    implicit_bem_derivatives(model, s, t, d);
  } else {
    d.qe_dot.setZero(m);
  }
  d.qe_prev = d.qe;
  d.started = true;
  // eq. (21); qddot_u^e = 0 unless kReference or kImplicit
  d.e_u = s.q.tail(m) - d.qe;
  d.v_u_int = d.qe_ddot - d.kp2.cwiseProduct(d.e_u) - d.kd2.cwiseProduct(s.qd.tail(m) - d.qe_dot);
  // law-specific qdd*, then u = [Dbar qdd* + H^gp]_a
  d.qdd_cmd.resize(N);
  if (robot.has_residual() && cfg.gp_solve == GpSolve::kNewton) {
    solve_rows_newton(model, s, d);
    // the actuated rows at the consistent x* = (q, qd, qdd*)
    robot.evaluate_mean(s.q, s.qd, d.qdd_cmd, d.D, d.H, d.x, d.residual_ws.get());
  } else {
    commanded_acceleration(model, d);
    for (int pass = 1; pass < cfg.gp_passes && robot.has_residual(); ++pass) {
      robot.evaluate_mean(s.q, s.qd, d.qdd_cmd, d.D, d.H, d.x, d.residual_ws.get());  // the gains keep the first pass's variances
      commanded_acceleration(model, d);
    }
    if (robot.has_residual()) d.gp_row_residual = row_residual_inf(model, s, d);
  }
  out.u_unsaturated = (d.D.topRows(n) * d.qdd_cmd + d.H.head(n));
  out.u = out.u_unsaturated.cwiseMax(-cfg.u_max).cwiseMin(cfg.u_max);
  out.saturated = (out.u.array() != out.u_unsaturated.array()).any();
  out.bem_ok = d.bem.ok;
  if (out.saturated) ++d.saturations;
  if (!out.u.allFinite()) out.u.setZero(n);  // never command NaN
  d.qdd_gp = d.qdd_cmd;
  ++d.steps;
}

}  // namespace peic::control
