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
