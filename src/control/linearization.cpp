#include "peic/control/linearization.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace peic::control {

bool plant_acceleration(const RobotModel& plant, ResidualWorkspace* ws, const VecNd& q, const VecNd& qd,
                        const VecNd& u, VecNd& qdd) {
  const int N = plant.dof(), n = plant.n();
  MatNd D(N, N);
  VecNd H(N);
  double x[3 * kMaxDof];
  if (qdd.size() != N) qdd.setZero(N);
  auto residual = [&](const VecNd& a, VecNd& F) {
    plant.evaluate_mean(q, qd, a, D, H, x, ws);
    F = D * a + H;
    F.head(n) -= u;
  };
  if (!plant.has_residual()) {
    plant.model().mass(q, D);
    plant.model().bias(q, qd, H);
    VecNd rhs = -H;
    rhs.head(n) += u;
    const Eigen::LDLT<MatNd> ldlt(D);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return false;
    qdd = ldlt.solve(rhs);
    return qdd.allFinite();
  }
  // D qdd + H^gp(q, qd, qdd) = B u: Newton with the slope of the GP mean in qdd by differences
  VecNd F(N), Fp(N), Fm(N), step(N);
  MatNd J(N, N);
  for (int it = 0; it < 20; ++it) {
    residual(qdd, F);
    if (F.cwiseAbs().maxCoeff() <= 1e-10 * (1.0 + u.cwiseAbs().maxCoeff())) return true;
    for (int j = 0; j < N; ++j) {
      const double h = 1e-4 * (1.0 + std::abs(qdd[j]));
      VecNd a = qdd;
      a[j] += h;
      residual(a, Fp);
      a[j] -= 2 * h;
      residual(a, Fm);
      J.col(j) = (Fp - Fm) / (2 * h);
    }
    const Eigen::FullPivLU<MatNd> lu(J);
    if (lu.rank() < N) return false;
    step = lu.solve(F);
    qdd -= step;
    if (!qdd.allFinite()) return false;
  }
  residual(qdd, F);
  return F.cwiseAbs().maxCoeff() <= 1e-6 * (1.0 + u.cwiseAbs().maxCoeff());
}

PlantJacobian plant_jacobian(const RobotModel& plant, const VecNd& q, const VecNd& qd, const VecNd& u) {
  const int N = plant.dof(), n = plant.n();
  std::unique_ptr<ResidualWorkspace> ws = plant.has_residual() ? plant.residual()->make_workspace() : nullptr;
  PlantJacobian J;
  VecNd a0(N);
  a0.setZero();
  if (!plant_acceleration(plant, ws.get(), q, qd, u, a0))
    throw std::invalid_argument("plant_jacobian: the plant's inertia is singular at the point");
  auto qdd_of = [&](const VecNd& qq, const VecNd& qqd, const VecNd& uu) {
    VecNd a = a0;
    if (!plant_acceleration(plant, ws.get(), qq, qqd, uu, a))
      throw std::invalid_argument("plant_jacobian: the plant's inertia is singular near the point");
    return Eigen::VectorXd(a);
  };
  const double h = 1e-6;
  J.Ap = Eigen::MatrixXd::Zero(2 * N, 2 * N);
  J.Bp = Eigen::MatrixXd::Zero(2 * N, n);
  J.Ap.topRightCorner(N, N).setIdentity();
  for (int j = 0; j < N; ++j) {
    VecNd d = VecNd::Zero(N);
    d[j] = h;
    J.Ap.block(N, j, N, 1) = (qdd_of(q + d, qd, u) - qdd_of(q - d, qd, u)) / (2 * h);
    J.Ap.block(N, N + j, N, 1) = (qdd_of(q, qd + d, u) - qdd_of(q, qd - d, u)) / (2 * h);
  }
  for (int j = 0; j < n; ++j) {
    VecNd du = VecNd::Zero(n);
    du[j] = h;
    J.Bp.block(N, j, N, 1) = (qdd_of(q, qd, u + du) - qdd_of(q, qd, u - du)) / (2 * h);
  }
  J.qdd = a0;
  return J;
}

ControllerJacobian controller_jacobian(BalanceController& controller, const VecNd& q, const VecNd& qd, double t) {
  if (controller.config().bem_derivative == BemDerivative::kFiltered)
    throw std::invalid_argument(
        "controller_jacobian: needs a static law (BEM derivative neglect, reference or implicit, not filtered)");
  const int N = controller.robot_model().dof(), n = controller.robot_model().n();
  auto u_of = [&](const VecNd& qq, const VecNd& qqd) {
    SensorReading s;
    s.t = t;
    s.q = qq;
    s.qd = qqd;
    Command c;
    controller.reset();
    controller.step(s, t, c);
    return Eigen::VectorXd(c.u_unsaturated);
  };
  const double h = 1e-6;
  ControllerJacobian J;
  J.Kq.resize(n, N);
  J.Kqd.resize(n, N);
  for (int j = 0; j < N; ++j) {
    VecNd d = VecNd::Zero(N);
    d[j] = h;
    J.Kq.col(j) = (u_of(q + d, qd) - u_of(q - d, qd)) / (2 * h);
    J.Kqd.col(j) = (u_of(q, qd + d) - u_of(q, qd - d)) / (2 * h);
  }
  J.u0 = u_of(q, qd);
  controller.reset();
  return J;
}

void zoh(const Eigen::MatrixXd& Ap, const Eigen::MatrixXd& Bp, double T, Eigen::MatrixXd& Phi, Eigen::MatrixXd& Gam) {
  const Eigen::Index S = Ap.rows(), n = Bp.cols();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(S + n, S + n);
  M.topLeftCorner(S, S) = Ap * T;
  M.topRightCorner(S, n) = Bp * T;
  const Eigen::MatrixXd E = M.exp();
  Phi = E.topLeftCorner(S, S);
  Gam = E.topRightCorner(S, n);
}

SampledLoop sampled_loop(const PlantJacobian& P, const ControllerJacobian& K, const SampledLoopOptions& opt) {
  if (!(opt.rate_hz > 0) || !(opt.delay_s >= 0) || !std::isfinite(opt.delay_s))
    throw std::invalid_argument("sampled_loop: needs rate_hz > 0 and a finite delay_s >= 0");
  const int N2 = static_cast<int>(P.Ap.rows()), N = N2 / 2, n = static_cast<int>(P.Bp.cols());
  const double T = 1.0 / opt.rate_hz;
  // the delay as d whole periods and a fraction tau of one: during [t_k, t_k + tau) the plant
  // gets u_{k-d-1}, during [t_k + tau, t_{k+1}) u_{k-d}
  int d = static_cast<int>(std::floor(opt.delay_s / T + 1e-12));
  double tau = opt.delay_s - d * T;
  if (tau < 1e-12 * T) tau = 0.0;
  Eigen::MatrixXd Php, Gb, Ga = Eigen::MatrixXd::Zero(N2, n);
  {
    Eigen::MatrixXd Phi_rest, G_rest;
    zoh(P.Ap, P.Bp, T - tau, Phi_rest, Gb);
    if (tau > 0) {
      Eigen::MatrixXd Phi_tau, G_tau;
      zoh(P.Ap, P.Bp, tau, Phi_tau, G_tau);
      Ga = Phi_rest * G_tau;
      Php = Phi_rest * Phi_tau;
    } else {
      Php = Phi_rest;
    }
  }
  Gb *= opt.input_gain;
  Ga *= opt.input_gain;
  const int L = d + (tau > 0 ? 1 : 0);  // past inputs kept: u_{k-1} .. u_{k-L}
  const bool filt = opt.velocity_cutoff_hz > 0;
  const int off_q = N2, off_v = N2 + (filt ? N : 0), off_u = N2 + (filt ? 2 * N : 0);
  const int S = off_u + L * n;
  // u_k = C z + E w: the measured q^m_k = q_k + w, v_k = a v_{k-1} + b (q^m_k - q^m_{k-1})
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, S), E = K.Kq;
  Eigen::MatrixXd Vz = Eigen::MatrixXd::Zero(N, S), Vw = Eigen::MatrixXd::Zero(N, N);
  if (filt) {
    const double a = std::exp(-2 * M_PI * opt.velocity_cutoff_hz * T), b = (1 - a) / T;
    Vz.leftCols(N) = b * Eigen::MatrixXd::Identity(N, N);
    Vz.middleCols(off_q, N) = -b * Eigen::MatrixXd::Identity(N, N);
    Vz.middleCols(off_v, N) = a * Eigen::MatrixXd::Identity(N, N);
    Vw = b * Eigen::MatrixXd::Identity(N, N);
    C.leftCols(N) = K.Kq;
    C += K.Kqd * Vz;
    E = K.Kq + K.Kqd * Vw;
  } else {
    C.leftCols(N) = K.Kq;
    C.middleCols(N, N) = K.Kqd;
  }
  // the input of slot j (u_{k-j}) as a function of (z, w)
  auto input_rows = [&](int j, Eigen::MatrixXd& Uz, Eigen::MatrixXd& Uw) {
    Uz = Eigen::MatrixXd::Zero(n, S);
    Uw = Eigen::MatrixXd::Zero(n, N);
    if (j == 0) {
      Uz = C;
      Uw = E;
    } else {
      Uz.middleCols(off_u + (j - 1) * n, n).setIdentity();
    }
  };
  SampledLoop r;
  r.Phi = Eigen::MatrixXd::Zero(S, S);
  r.G = Eigen::MatrixXd::Zero(S, N);
  Eigen::MatrixXd Uz, Uw;
  r.Phi.topLeftCorner(N2, N2) = Php;
  input_rows(d, Uz, Uw);
  r.Phi.topRows(N2) += Gb * Uz;
  r.G.topRows(N2) += Gb * Uw;
  if (tau > 0) {
    input_rows(d + 1, Uz, Uw);
    r.Phi.topRows(N2) += Ga * Uz;
    r.G.topRows(N2) += Ga * Uw;
  }
  if (filt) {
    r.Phi.block(off_q, 0, N, N).setIdentity();  // q^m_k = q_k + w_k
    r.G.block(off_q, 0, N, N).setIdentity();
    r.Phi.middleRows(off_v, N) = Vz;
    r.G.middleRows(off_v, N) = Vw;
  }
  for (int j = 0; j < L; ++j) {  // shift: slot 0 <- u_k, slot j <- slot j - 1
    if (j == 0) {
      r.Phi.middleRows(off_u, n) = C;
      r.G.middleRows(off_u, n) = E;
    } else {
      r.Phi.block(off_u + j * n, off_u + (j - 1) * n, n, n).setIdentity();
    }
  }
  r.C = C;
  r.E = E;
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(r.Phi, false).eigenvalues();
  r.spectral_radius = ev.cwiseAbs().maxCoeff();
  return r;
}

Eigen::VectorXd input_noise_rms(const SampledLoop& loop, const Eigen::MatrixXd& W) {
  const Eigen::Index n = loop.C.rows();
  if (!(loop.spectral_radius < 1.0)) return Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  // P = sum_k Phi^k S Phi^k^T by doubling: P <- P + A P A^T, A <- A^2
  Eigen::MatrixXd A = loop.Phi, P = loop.G * W * loop.G.transpose();
  for (int it = 0; it < 64; ++it) {
    const Eigen::MatrixXd inc = A * P * A.transpose();
    P += inc;
    A = A * A;
    if (inc.norm() <= 1e-14 * (1.0 + P.norm())) break;
  }
  const Eigen::MatrixXd U = loop.C * P * loop.C.transpose() + loop.E * W * loop.E.transpose();
  return U.diagonal().cwiseMax(0.0).cwiseSqrt();
}

Eigen::MatrixXd dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R) {
  const Eigen::Index S = A.rows();
  if (A.cols() != S || B.rows() != S || Q.rows() != S || Q.cols() != S || R.rows() != B.cols() || R.cols() != B.cols())
    throw std::invalid_argument("dlqr: the sizes of A, B, Q and R do not fit");
  const Eigen::LLT<Eigen::MatrixXd> Rl(R);
  if (Rl.info() != Eigen::Success) throw std::invalid_argument("dlqr: R must be positive definite");
  // structure-preserving doubling: A_k, G_k, H_k -> H_inf = X
  Eigen::MatrixXd Ak = A, Gk = B * Rl.solve(B.transpose()), Hk = Q;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(S, S);
  bool converged = false;
  for (int it = 0; it < 100; ++it) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> W(I + Gk * Hk);
    const Eigen::MatrixXd WA = W.solve(Ak), WG = W.solve(Gk);
    const Eigen::MatrixXd Hn = Hk + Ak.transpose() * Hk * WA;
    Gk = Gk + Ak * WG * Ak.transpose();
    Ak = Ak * WA;
    const double change = (Hn - Hk).norm();
    Hk = Hn;
    if (!Hk.allFinite()) break;
    if (change <= 1e-12 * (1.0 + Hk.norm())) {
      converged = true;
      break;
    }
  }
  if (!converged) throw std::invalid_argument("dlqr: the Riccati iteration did not converge (is (A, B) stabilizable?)");
  const Eigen::MatrixXd X = 0.5 * (Hk + Hk.transpose());
  const Eigen::MatrixXd K = (R + B.transpose() * X * B).ldlt().solve(B.transpose() * X * A);
  const double rho = Eigen::EigenSolver<Eigen::MatrixXd>(A - B * K, false).eigenvalues().cwiseAbs().maxCoeff();
  if (!(rho < 1.0)) throw std::invalid_argument("dlqr: the Riccati solution does not stabilize (A, B)");
  return K;
}

}  // namespace peic::control
