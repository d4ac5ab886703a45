#include "peic/control/analysis.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <unsupported/Eigen/MatrixFunctions>

#include <random>
#include <sstream>
#include <stdexcept>

namespace peic::control {

CouplingSvd coupling_svd(const Eigen::MatrixXd& Dua) {
  const int m = static_cast<int>(Dua.rows()), n = static_cast<int>(Dua.cols());
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Dua, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // Eigen sorts descending; the paper's Lambda_m = diag(sigma_1 <= ... <= sigma_m), eq. (7)
  CouplingSvd r;
  r.U = svd.matrixU().rowwise().reverse();
  r.sigma = svd.singularValues().reverse();
  r.V = svd.matrixV();
  r.V.leftCols(m) = svd.matrixV().leftCols(m).rowwise().reverse();
  for (int i = 0; i < m; ++i)  // (U_i, V_i) -> (-U_i, -V_i) keeps D_ua = U Lambda V^T
    if (r.V.col(i).sum() < 0.0) {
      r.V.col(i) *= -1.0;
      r.U.col(i) *= -1.0;
    }
  if (n > m && r.V.determinant() < 0.0) r.V.col(n - 1) *= -1.0;
  return r;
}

CouplingSvd coupling_svd(const DynamicsModel& model, const VecNd& q) {
  const int n = model.num_actuated(), m = model.num_unactuated();
  MatNd D;
  model.mass(q, D);
  return coupling_svd(Eigen::MatrixXd(D.block(n, 0, m, n)));
}

Eigen::VectorXd actuated_in_svd_coordinates(const Eigen::MatrixXd& Dua, const Eigen::VectorXd& qa) {
  return coupling_svd(Dua).V.transpose() * qa;  // eq. (8)
}

Eigen::VectorXd actuated_in_svd_coordinates(const DynamicsModel& model, const VecNd& q) {
  return coupling_svd(model, q).V.transpose() * Eigen::VectorXd(q.head(model.num_actuated()));  // eq. (8)
}

std::string ConditionReport::summary() const {
  std::ostringstream o;
  o << "C1 " << (c1 ? "holds" : "fails") << " (min eig Dbar " << min_eig_D << ", max |Dbar| " << max_norm_D
    << ", max |Hbar| " << max_norm_H << "); C2 " << (c2 ? "holds" : "fails") << " (min sigma(Dbar_ua) " << min_sigma_Dua
    << "); C3 " << (c3 ? "holds" : "fails") << (kernel_trivial ? " (n = m: ker Dbar_ua = {0})" : "")
    << (inertia_constant ? " [Dbar constant]" : "") << "; C4 " << (c4 ? "holds" : "fails")
    << "; C4 with the PEIC partition " << (c4_with_partition ? "holds" : "fails");
  return o.str();
}

ConditionReport check_conditions(const DynamicsModel& model, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                                 double qd_max, const std::vector<int>& balance_coords, int samples, unsigned seed) {
  const int N = model.dof(), n = model.num_actuated(), m = model.num_unactuated();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  ConditionReport r;
  r.kernel_trivial = (n == m);
  bool pd = true, ranks = true, partition_ok = !balance_coords.empty();
  double min_eig = 1e300, min_sig = 1e300, max_D = 0, max_H = 0, max_kernel_change = 0, max_D_change = 0;
  Eigen::VectorXd col_norm_max = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd P0, D0;
  for (int k = 0; k < samples; ++k) {
    VecNd q(N), qd(N);
    for (int i = 0; i < N; ++i) {
      q[i] = lo[i] + (hi[i] - lo[i]) * U(rng);
      qd[i] = qd_max * (2 * U(rng) - 1);
    }
    MatNd Dn;
    VecNd Hn;
    model.mass(q, Dn);
    model.bias(q, qd, Hn);
    const Eigen::MatrixXd D = Dn;
    const double asym = (D - D.transpose()).norm();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(D);
    min_eig = std::min(min_eig, es.eigenvalues().minCoeff());
    pd = pd && asym < 1e-9 * (1 + D.norm()) && es.eigenvalues().minCoeff() > 0;
    max_D = std::max(max_D, D.norm());
    max_H = std::max(max_H, Eigen::VectorXd(Hn).norm());
    const Eigen::MatrixXd Daa = D.topLeftCorner(n, n), Duu = D.bottomRightCorner(m, m), Dua = D.block(n, 0, m, n);
    Eigen::JacobiSVD<Eigen::MatrixXd> s(Dua, Eigen::ComputeFullV);
    const double tol = 1e-9;
    const double smin = s.singularValues().minCoeff();
    min_sig = std::min(min_sig, smin);
    ranks = ranks && Eigen::FullPivLU<Eigen::MatrixXd>(Daa).rank() == n &&
            Eigen::FullPivLU<Eigen::MatrixXd>(Duu).rank() == m && smin > tol;
    for (int j = 0; j < n; ++j) col_norm_max[j] = std::max(col_norm_max[j], Dua.col(j).norm());
    if (n > m) {  // projector on ker(Dbar_ua): V_{m+1..n} V_{m+1..n}^T
      const Eigen::MatrixXd Vk = s.matrixV().rightCols(n - m);
      const Eigen::MatrixXd P = Vk * Vk.transpose();
      if (k == 0) P0 = P;
      else max_kernel_change = std::max(max_kernel_change, (P - P0).norm());
    }
    if (k == 0) D0 = D;
    else max_D_change = std::max(max_D_change, (D - D0).norm());
    if (partition_ok) {
      Eigen::MatrixXd Du(m, m);
      for (int c = 0; c < m; ++c) Du.col(c) = Dua.col(balance_coords[c]);
      Eigen::JacobiSVD<Eigen::MatrixXd> su(Du);
      partition_ok = su.singularValues().minCoeff() > tol;
    }
  }
  r.min_eig_D = min_eig;
  r.min_sigma_Dua = min_sig;
  r.max_norm_D = max_D;
  r.max_norm_H = max_H;
  r.c1 = pd && std::isfinite(max_D) && std::isfinite(max_H);
  r.c2 = ranks;
  r.inertia_constant = max_D_change < 1e-12;
  r.c3 = r.kernel_trivial || max_kernel_change > 1e-6;
  int nonzero_cols = 0;
  for (int j = 0; j < n; ++j) nonzero_cols += col_norm_max[j] > 1e-12;
  r.c4 = nonzero_cols <= m;
  r.c4_with_partition = partition_ok || r.c4;
  return r;
}

double lemma1_error_bound(const Eigen::VectorXd& kappa, const Eigen::VectorXd& variance) {
  return std::sqrt((kappa.array().square() * variance.array().max(0.0)).sum());  // eq. (18)
}

double lemma1_kappa(double B, double sf2, double noise_var, long n_train, double eta) {
  const double varsigma = 0.5 * std::log(1.0 + sf2 / noise_var);
  const double l = std::log((n_train + 1.0) / (1.0 - eta));
  return std::sqrt(2.0 * B * B + 300.0 * varsigma * l * l * l);
}

LinearizedLoop linearize_closed_loop(const DynamicsModel& plant, BalanceController& controller, const VecNd& q_eq,
                                     double rate_hz, double velocity_cutoff_hz) {
  const int N = plant.dof(), n = plant.num_actuated();
  if (controller.robot_model().dof() != N) throw std::invalid_argument("linearize_closed_loop: sizes differ");
  // kReference is state-independent feedforward (zero on the zero reference at t = 0);
  // kImplicit is a static function of the reading; kFiltered carries state from step to step
  if (controller.config().bem_derivative == BemDerivative::kFiltered)
    throw std::invalid_argument(
        "linearize_closed_loop: needs a static law (BEM derivative neglect, reference or implicit)");
  // controller Jacobians, central differences, fresh state per evaluation
  auto u_of = [&](const VecNd& q, const VecNd& qd) {
    SensorReading s;
    s.q = q;
    s.qd = qd;
    Command c;
    controller.reset();
    controller.step(s, 0.0, c);
    return Eigen::VectorXd(c.u_unsaturated);
  };
  const double h = 1e-6;
  LinearizedLoop L;
  L.Kq.resize(n, N);
  L.Kqd.resize(n, N);
  const VecNd z = VecNd::Zero(N);
  for (int j = 0; j < N; ++j) {
    VecNd dq = VecNd::Zero(N);
    dq[j] = h;
    L.Kq.col(j) = (u_of(q_eq + dq, z) - u_of(q_eq - dq, z)) / (2 * h);
    L.Kqd.col(j) = (u_of(q_eq, dq) - u_of(q_eq, -dq)) / (2 * h);
  }
  const Eigen::VectorXd u0 = u_of(q_eq, z);
  controller.reset();
  // plant: qdd = D^-1 (B u - H)
  auto qdd_of = [&](const VecNd& q, const VecNd& qd, const Eigen::VectorXd& u) {
    MatNd D;
    VecNd H;
    plant.mass(q, D);
    plant.bias(q, qd, H);
    VecNd rhs = -H;
    rhs.head(n) += u;
    return Eigen::VectorXd(D.partialPivLu().solve(rhs));
  };
  Eigen::MatrixXd Ap = Eigen::MatrixXd::Zero(2 * N, 2 * N), Bp = Eigen::MatrixXd::Zero(2 * N, n);
  Ap.topRightCorner(N, N).setIdentity();
  for (int j = 0; j < N; ++j) {
    VecNd d = VecNd::Zero(N);
    d[j] = h;
    Ap.block(N, j, N, 1) = (qdd_of(q_eq + d, z, u0) - qdd_of(q_eq - d, z, u0)) / (2 * h);
    Ap.block(N, N + j, N, 1) = (qdd_of(q_eq, d, u0) - qdd_of(q_eq, -d, u0)) / (2 * h);
  }
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd du = Eigen::VectorXd::Zero(n);
    du[j] = h;
    Bp.block(N, j, N, 1) = (qdd_of(q_eq, z, u0 + du) - qdd_of(q_eq, z, u0 - du)) / (2 * h);
  }
  Eigen::MatrixXd K(n, 2 * N);
  K << L.Kq, L.Kqd;
  L.A = Ap + Bp * K;
  L.poles = Eigen::EigenSolver<Eigen::MatrixXd>(L.A).eigenvalues();
  L.max_real_pole = L.poles.real().maxCoeff();

  // sampled loop: ZOH over T, exp([[Ap, Bp], [0, 0]] T) = [[Phi_p, Gam], [0, I]]
  const double T = 1.0 / rate_hz;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(2 * N + n, 2 * N + n);
  M.topLeftCorner(2 * N, 2 * N) = Ap * T;
  M.topRightCorner(2 * N, n) = Bp * T;
  const Eigen::MatrixXd E = M.exp();
  const Eigen::MatrixXd Php = E.topLeftCorner(2 * N, 2 * N), Gam = E.topRightCorner(2 * N, n);
  if (velocity_cutoff_hz <= 0) {
    L.Phi = Php + Gam * K;
  } else {
    // state z = (x_k, q_{k-1}, v_{k-1});  v_k = a v_{k-1} + b (q_k - q_{k-1}),  u_k = Kq q_k + Kqd v_k
    const double a = std::exp(-2 * M_PI * velocity_cutoff_hz * T), b = (1 - a) / T;
    const int S = 4 * N;
    Eigen::MatrixXd Vk = Eigen::MatrixXd::Zero(N, S);  // v_k as a function of z
    Vk.block(0, 0, N, N) = b * Eigen::MatrixXd::Identity(N, N);
    Vk.block(0, 2 * N, N, N) = -b * Eigen::MatrixXd::Identity(N, N);
    Vk.block(0, 3 * N, N, N) = a * Eigen::MatrixXd::Identity(N, N);
    Eigen::MatrixXd Qk = Eigen::MatrixXd::Zero(N, S);
    Qk.block(0, 0, N, N).setIdentity();
    const Eigen::MatrixXd Uk = L.Kq * Qk + L.Kqd * Vk;
    Eigen::MatrixXd X = Eigen::MatrixXd::Zero(2 * N, S);
    X.leftCols(2 * N).setIdentity();
    L.Phi.setZero(S, S);
    L.Phi.topRows(2 * N) = Php * X + Gam * Uk;
    L.Phi.middleRows(2 * N, N) = Qk;
    L.Phi.bottomRows(N) = Vk;
  }
  L.poles_discrete = Eigen::EigenSolver<Eigen::MatrixXd>(L.Phi).eigenvalues();
  L.spectral_radius = L.poles_discrete.cwiseAbs().maxCoeff();
  return L;
}

}  // namespace peic::control
