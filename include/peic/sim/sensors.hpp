// Sensor model between the plant and a controller: what a real robot gets.
//  * encoder quantization: q_meas = round((q + noise) / delta) delta,
//    delta = 2 pi / counts per revolution (Furuta: 4096 counts/rev, Quanser;
//    the leg's configs: 16384, a 14-bit encoder) or 1 / counts per metre (a
//    prismatic joint's linear encoder); delta 0 = not quantized;
//  * velocity: a filtered difference of the quantized angles, the discrete
//    form of Quanser's derivative filter w s / (s + w), w = 2 pi f_c:
//      v_k = a v_{k-1} + (1 - a)(q_k - q_{k-1}) / dt,  a = exp(-w dt);
//  * optional white noise on the angles (std in rad, seeded).
// No MuJoCo here: the plant feeds the true angles in, the sensors hand out
// only measured ones.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

namespace peic::sim {

struct SensorOptions {
  std::vector<double> resolution;      ///< quantization step delta per coordinate [rad or m]; 0 = none
  double velocity_cutoff_hz = 50.0;    ///< derivative filter cutoff f_c
  double noise_std = 0.0;              ///< angle noise before quantization [rad]
  std::uint64_t seed = 1;
  double dt = 0.0025;                  ///< sample period (the control period) [s]
};

class SensorModel {
 public:
  explicit SensorModel(SensorOptions opt) : opt_(std::move(opt)), rng_(opt_.seed) {
    if (opt_.dt <= 0 || opt_.velocity_cutoff_hz <= 0) throw std::invalid_argument("SensorModel: dt and cutoff must be > 0");
    n_ = static_cast<int>(opt_.resolution.size());
    for (double d : opt_.resolution)
      if (!(d >= 0) || !std::isfinite(d)) throw std::invalid_argument("SensorModel: resolutions must be finite and >= 0");
    alpha_ = std::exp(-2.0 * M_PI * opt_.velocity_cutoff_hz * opt_.dt);
    q_prev_.setZero(n_);
    v_.setZero(n_);
  }

  int size() const { return n_; }
  const SensorOptions& options() const { return opt_; }
  double filter_pole() const { return alpha_; }

  /// Start at rest at the true angles q (the first velocity estimate is 0).
  void reset(const Eigen::VectorXd& q_true) {
    if (q_true.size() != n_) throw std::invalid_argument("SensorModel::reset: wrong size");
    for (int i = 0; i < n_; ++i) q_prev_[i] = measure_angle(i, q_true[i]);
    v_.setZero(n_);
  }

  /// One sample: measured angles and velocity estimates from the true angles.
  void sample(const Eigen::VectorXd& q_true, Eigen::VectorXd& q, Eigen::VectorXd& qd) {
    q.resize(n_);
    qd.resize(n_);
    for (int i = 0; i < n_; ++i) {
      q[i] = measure_angle(i, q_true[i]);
      v_[i] = alpha_ * v_[i] + (1.0 - alpha_) * (q[i] - q_prev_[i]) / opt_.dt;
      q_prev_[i] = q[i];
      qd[i] = v_[i];
    }
  }

  /// Quantization step of coordinate i [rad or m] (0 if not quantized).
  double resolution(int i) const { return opt_.resolution[i]; }

 private:
  double measure_angle(int i, double q) {
    if (opt_.noise_std > 0) q += opt_.noise_std * normal_(rng_);
    const double d = resolution(i);
    return d > 0 ? std::round(q / d) * d : q;
  }

  SensorOptions opt_;
  int n_ = 0;
  double alpha_ = 0.0;
  Eigen::VectorXd q_prev_, v_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace peic::sim
