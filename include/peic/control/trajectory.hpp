// Reference trajectories q_a^d(t) with analytic first and second derivatives.
// Each coordinate is offset + sum_k a_k sin(w_k t + phi_k); e.g. the paper's
// Furuta reference theta1^d = 0.5 sin t + 0.3 sin 1.5t (Sec. V).
// Optional ramp-in: q^d(t) = s(t) f(t) with the quintic smoothstep s rising
// from 0 to 1 over [0, T_r] (s, s', s'' continuous), so a robot at rest at 0
// starts on its reference; q^d = f for t >= T_r (T_r = 0: no ramp).
#pragma once

#include <cmath>
#include <vector>

#include "peic/core/types.hpp"

namespace peic::control {

struct SineTerm {
  double amplitude = 0.0;  ///< a [rad]
  double omega = 0.0;      ///< w [rad/s]
  double phase = 0.0;      ///< phi [rad]
};

/// offset + sum of sines, one coordinate.
struct SumOfSines {
  double offset = 0.0;
  std::vector<SineTerm> terms;

  void eval(double t, double& x, double& xd, double& xdd) const noexcept {
    x = offset;
    xd = 0.0;
    xdd = 0.0;
    for (const SineTerm& s : terms) {
      const double arg = s.omega * t + s.phase;
      const double sn = std::sin(arg), cs = std::cos(arg);
      x += s.amplitude * sn;
      xd += s.amplitude * s.omega * cs;
      xdd -= s.amplitude * s.omega * s.omega * sn;
    }
  }
  /// Third and fourth derivatives (the implicit BEM derivative, controller.hpp).
  void eval_higher(double t, double& x3, double& x4) const noexcept {
    x3 = 0.0;
    x4 = 0.0;
    for (const SineTerm& s : terms) {
      const double arg = s.omega * t + s.phase, w2 = s.omega * s.omega;
      x3 -= s.amplitude * w2 * s.omega * std::cos(arg);
      x4 += s.amplitude * w2 * w2 * std::sin(arg);
    }
  }
};

/// Reference for the n actuated coordinates.
class Trajectory {
 public:
  Trajectory() = default;
  explicit Trajectory(std::vector<SumOfSines> coords) : coords_(std::move(coords)) {}

  int size() const { return static_cast<int>(coords_.size()); }
  const std::vector<SumOfSines>& coordinates() const { return coords_; }

  /// q^d, qdot^d, qddot^d at time t; outputs are resized to size() (no heap: VecN).
  void eval(double t, VecNd& q, VecNd& qd, VecNd& qdd) const noexcept {
    const int n = size();
    q.resize(n);
    qd.resize(n);
    qdd.resize(n);
    for (int i = 0; i < n; ++i) coords_[i].eval(t, q[i], qd[i], qdd[i]);
    if (ramp_s_ > 0.0 && t < ramp_s_) {
      double s = 0.0, sd = 0.0, sdd = 0.0;
      if (t > 0.0) {
        const double r = t / ramp_s_;  // s = 10 r^3 - 15 r^4 + 6 r^5
        s = r * r * r * (10.0 + r * (-15.0 + 6.0 * r));
        sd = 30.0 * r * r * (1.0 - r) * (1.0 - r) / ramp_s_;
        sdd = 60.0 * r * (1.0 - r) * (1.0 - 2.0 * r) / (ramp_s_ * ramp_s_);
      }
      for (int i = 0; i < n; ++i) {
        const double f = q[i], fd = qd[i], fdd = qdd[i];
        q[i] = s * f;
        qd[i] = sd * f + s * fd;
        qdd[i] = sdd * f + 2.0 * sd * fd + s * fdd;
      }
    }
  }

  /// The third and fourth derivatives of q^d at t (with the ramp: Leibniz on s f).
  void eval_higher(double t, VecNd& q3, VecNd& q4) const noexcept {
    const int n = size();
    q3.resize(n);
    q4.resize(n);
    for (int i = 0; i < n; ++i) coords_[i].eval_higher(t, q3[i], q4[i]);
    if (ramp_s_ > 0.0 && t < ramp_s_) {
      double s[5] = {0.0, 0.0, 0.0, 0.0, 0.0};  // s and its first four derivatives
      if (t > 0.0) {
        const double r = t / ramp_s_, T = ramp_s_;
        s[0] = r * r * r * (10.0 + r * (-15.0 + 6.0 * r));
        s[1] = 30.0 * r * r * (1.0 - r) * (1.0 - r) / T;
        s[2] = 60.0 * r * (1.0 - r) * (1.0 - 2.0 * r) / (T * T);
        s[3] = 60.0 * (1.0 - 6.0 * r + 6.0 * r * r) / (T * T * T);
        s[4] = 360.0 * (2.0 * r - 1.0) / (T * T * T * T);
      }
      for (int i = 0; i < n; ++i) {
        double f[5];
        coords_[i].eval(t, f[0], f[1], f[2]);
        f[3] = q3[i];
        f[4] = q4[i];
        q3[i] = s[3] * f[0] + 3.0 * s[2] * f[1] + 3.0 * s[1] * f[2] + s[0] * f[3];
        q4[i] = s[4] * f[0] + 4.0 * s[3] * f[1] + 6.0 * s[2] * f[2] + 4.0 * s[1] * f[3] + s[0] * f[4];
      }
    }
  }

  /// Ramp-in duration T_r [s] (0: none). Throws nothing; negative is treated as 0.
  void set_ramp(double seconds) { ramp_s_ = seconds > 0.0 ? seconds : 0.0; }
  double ramp() const { return ramp_s_; }

  /// A reference that stays at zero (n coordinates), e.g. for the pole analysis.
  static Trajectory zero(int n) { return Trajectory(std::vector<SumOfSines>(n)); }

 private:
  std::vector<SumOfSines> coords_;
  double ramp_s_ = 0.0;
};

}  // namespace peic::control
