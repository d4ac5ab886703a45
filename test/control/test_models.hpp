// Analytic models for the control tests (test-only): the paper's nominal
// models S^n1, S^n2 (Furuta) and the leg nominal (Sec. V), a catalog-value
// Furuta rigid-body model in voltage units, three S^n1 side by side (n = m = 3)
// and a fake residual model.
#pragma once

#include <cmath>

#include "peic/control/residual_model.hpp"
#include "peic/dynamics/model.hpp"

namespace peic::test {

using std::cos;
using std::sin;

/// Furuta S^n1: Dbar = 1/100 [[5, -2c2], [-2c2, 2]], Hbar = [0, -s2].
struct FurutaN1 : DynamicsModelImpl<FurutaN1> {
  int dof() const override { return 2; }
  int num_actuated() const override { return 1; }
  std::string name() const override { return "furuta-n1-test"; }
  template <class T> void massT(const VecN<T>& q, MatN<T>& D) const {
    D.resize(2, 2);
    const T c2 = cos(q[1]);
    D(0, 0) = T(0.05); D(0, 1) = -0.02 * c2; D(1, 0) = -0.02 * c2; D(1, 1) = T(0.02);
  }
  template <class T> void biasT(const VecN<T>& q, const VecN<T>&, VecN<T>& H) const {
    H.resize(2);
    H[0] = T(0.0); H[1] = -sin(q[1]);
  }
};

/// Furuta S^n2: Dbar = 1/100 [[2, 1], [1, 2]], Hbar = 0.
struct FurutaN2 : DynamicsModelImpl<FurutaN2> {
  int dof() const override { return 2; }
  int num_actuated() const override { return 1; }
  std::string name() const override { return "furuta-n2-test"; }
  template <class T> void massT(const VecN<T>&, MatN<T>& D) const {
    D.resize(2, 2);
    D << T(0.02), T(0.01), T(0.01), T(0.02);
  }
  template <class T> void biasT(const VecN<T>&, const VecN<T>&, VecN<T>& H) const { H.setZero(2); }
};

/// Leg nominal (Sec. V), c_ij = cos(theta_i - theta_j); `g3` is the top-link
/// gravity coefficient (0.1 in the paper).
struct LegNominal : DynamicsModelImpl<LegNominal> {
  double g3 = 0.1;
  LegNominal() = default;
  explicit LegNominal(double top_gravity) : g3(top_gravity) {}
  int dof() const override { return 3; }
  int num_actuated() const override { return 2; }
  std::string name() const override { return "leg-nominal-test"; }
  template <class T> void massT(const VecN<T>& q, MatN<T>& D) const {
    D.resize(3, 3);
    const T c2 = cos(q[1]), c3 = cos(q[2]), c23 = cos(q[1] - q[2]);
    D(0, 0) = T(0.15); D(0, 1) = 0.025 * c2; D(0, 2) = 0.025 * c3;
    D(1, 0) = D(0, 1); D(1, 1) = T(0.15); D(1, 2) = 0.05 * c23;
    D(2, 0) = D(0, 2); D(2, 1) = D(1, 2); D(2, 2) = T(0.1);
  }
  template <class T> void biasT(const VecN<T>& q, const VecN<T>&, VecN<T>& H) const {
    H.resize(3);
    H[0] = T(0.0); H[1] = 0.2 * cos(q[1]); H[2] = g3 * sin(q[2]);
  }
};

/// Furuta rigid body with the catalog values of robot-parameters.md, in
/// voltage units (rows divided by K_v = 0.1284 N m/V, back-EMF in H_1).
/// theta2 = 0 upright; D12 = -mp Lr lp c2 (the sign convention of S^n1).
struct FurutaCatalog : DynamicsModelImpl<FurutaCatalog> {
  double Kv = 0.9 * 70 * 0.69 * 7.68e-3 / 2.6, Ke = 70 * 7.68e-3;
  double J1 = 2.08e-3 + 9.98e-4 + 0.257 * 0.0619 * 0.0619;  // Jeq + arm about pivot
  double mp = 0.127, Lr = 0.2159, lp = 0.156, Jp = 1.2e-3, g = 9.81, b1 = 2.4e-3, b2 = 2.4e-3;
  int dof() const override { return 2; }
  int num_actuated() const override { return 1; }
  std::string name() const override { return "furuta-catalog-test"; }
  template <class T> void massT(const VecN<T>& q, MatN<T>& D) const {
    D.resize(2, 2);
    const T s2 = sin(q[1]), c2 = cos(q[1]);
    const double J2 = Jp + mp * lp * lp;
    D(0, 0) = (J1 + mp * Lr * Lr + J2 * s2 * s2) / Kv;
    D(0, 1) = -mp * Lr * lp * c2 / Kv;
    D(1, 0) = D(0, 1);
    D(1, 1) = T(J2 / Kv);
  }
  template <class T> void biasT(const VecN<T>& q, const VecN<T>& qd, VecN<T>& H) const {
    H.resize(2);
    const T s2 = sin(q[1]), c2 = cos(q[1]);
    const double J2 = Jp + mp * lp * lp;
    H[0] = (2.0 * J2 * s2 * c2 * qd[0] * qd[1] + mp * Lr * lp * s2 * qd[1] * qd[1] + b1 * qd[0]) / Kv + Ke * qd[0];
    H[1] = (-J2 * s2 * c2 * qd[0] * qd[0] - mp * g * lp * s2 + b2 * qd[1]) / Kv;
  }
};

/// Three S^n1 Furutas side by side (n = m = 3, q = (theta1_1..3, theta2_1..3)), with an
/// optional coupling: Dbar_uu gains k cos(theta2_i - theta2_j) off the diagonal and Dbar_ua
/// k cos(theta2_i) off the diagonal. With k = 0 each pair (theta1_i, theta2_i) is one S^n1.
struct TripleFuruta : DynamicsModelImpl<TripleFuruta> {
  double k = 0.0;
  TripleFuruta() = default;
  explicit TripleFuruta(double coupling) : k(coupling) {}
  int dof() const override { return 6; }
  int num_actuated() const override { return 3; }
  std::string name() const override { return "triple-furuta-test"; }
  template <class T> void massT(const VecN<T>& q, MatN<T>& D) const {
    D.setZero(6, 6);
    for (int i = 0; i < 3; ++i) {
      const T c2 = cos(q[3 + i]);
      D(i, i) = T(0.05);
      D(i, 3 + i) = D(3 + i, i) = -0.02 * c2;
      D(3 + i, 3 + i) = T(0.02);
      for (int j = 0; j < 3; ++j) {
        if (j == i) continue;
        D(3 + i, 3 + j) = k * cos(q[3 + i] - q[3 + j]);
        D(3 + i, j) = D(j, 3 + i) = k * c2;
      }
    }
  }
  template <class T> void biasT(const VecN<T>& q, const VecN<T>&, VecN<T>& H) const {
    H.setZero(6);
    for (int i = 0; i < 3; ++i) H[3 + i] = -sin(q[3 + i]);
  }
};

/// A smooth fake residual: mean_i = a_i sin(x_{i}) + b_i x_{dof+i}, variance var0.
struct FakeResidual : control::ResidualModelImpl<FakeResidual> {
  int N;
  VecNd a, b;
  double var0;
  FakeResidual(int dof, double amp, double slope, double v) : N(dof), a(VecNd::Constant(dof, amp)),
      b(VecNd::Constant(dof, slope)), var0(v) {}
  int dof() const override { return N; }
  template <class T> T mean_channel_t(control::ResidualWorkspace&, int c, const T* x) const {
    using std::sin;
    return a[c] * sin(x[c]) + b[c] * x[N + c];
  }
  void predict(control::ResidualWorkspace& ws, const double* x, VecNd& mean, VecNd& var) const noexcept override {
    mean.resize(N);
    var.setConstant(N, var0);
    for (int c = 0; c < N; ++c) mean[c] = mean_channel_t(ws, c, x);
  }
};

}  // namespace peic::test
