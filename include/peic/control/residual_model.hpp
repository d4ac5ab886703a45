// The learned part of S^gp, eq. (16): a model of the residual
//   H^e = u - Dbar qdd - Hbar                                  (Sec. III-A)
// on the input x = (q, qd, qdd) (3 dof entries), one output channel per
// coordinate (H_a^e channels first, then H_u^e). peic::gp models plug in
// through GpResidual (gp_residual.hpp); tests may use their own.
//
// A ResidualModel owns its evaluation workspace, so one instance belongs to one
// controller (not shared between threads). Every call is allocation-free.
#pragma once

#include "peic/dynamics/model.hpp"

namespace peic::control {

class ResidualModel {
 public:
  virtual ~ResidualModel() = default;
  /// Number of generalized coordinates; the input has 3 dof() entries.
  virtual int dof() const = 0;
  /// Means mu(x) and latent variances Sigma(x) of all dof() channels, eq. (14).
  virtual void predict(const double* x, VecNd& mean, VecNd& var) noexcept = 0;
  /// Means only (no variance work): for re-evaluations whose variances nobody uses.
  virtual void predict_mean(const double* x, VecNd& mean) noexcept {
    VecNd unused;
    predict(x, mean, unused);
  }
  /// Mean of one channel, differentiable (the BEM solve, eq. (20)).
  virtual double mean_channel(int channel, const double* x) const noexcept = 0;
  virtual Jet1 mean_channel(int channel, const Jet1* x) const noexcept = 0;
  virtual Jet2 mean_channel(int channel, const Jet2* x) const noexcept = 0;
};

/// CRTP helper: implements the three mean_channel overloads with Derived's
/// template <class T> T mean_channel_t(int channel, const T* x) const.
template <class Derived>
class ResidualModelImpl : public ResidualModel {
 public:
  double mean_channel(int c, const double* x) const noexcept override { return self().mean_channel_t(c, x); }
  Jet1 mean_channel(int c, const Jet1* x) const noexcept override { return self().mean_channel_t(c, x); }
  Jet2 mean_channel(int c, const Jet2* x) const noexcept override { return self().mean_channel_t(c, x); }

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

}  // namespace peic::control
