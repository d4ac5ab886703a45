// The learned part of S^gp, eq. (16): a model of the residual
//   H^e = u - Dbar qdd - Hbar                                  (Sec. III-A)
// on the input x = (q, qd, qdd) (3 dof entries), one output channel per
// coordinate (H_a^e channels first, then H_u^e). peic::gp models plug in
// through GpResidual (gp_residual.hpp); tests may use their own.
//
// Model and data apart, as gp::GpModel / gp::GpWorkspace: a ResidualModel is
// immutable once built (every query is const) and any number of controllers may
// share it; each query takes the caller's ResidualWorkspace (make_workspace(),
// one per controller / thread; ControllerData holds it). Every query is
// allocation-free.
#pragma once

#include <memory>

#include "peic/dynamics/model.hpp"

namespace peic::control {

/// The query scratch of one ResidualModel for one caller. Concrete models derive their own.
class ResidualWorkspace {
 public:
  virtual ~ResidualWorkspace() = default;
  // fix_inputs / mean_free of the default implementation below
  double fixed_x[3 * kMaxDof] = {};
  int free[3 * kMaxDof] = {};
  int num_free = 0;
};

class ResidualModel {
 public:
  virtual ~ResidualModel() = default;
  /// Number of generalized coordinates; the input has 3 dof() entries.
  virtual int dof() const = 0;
  /// A workspace for this model's queries (setup: allocates).
  virtual std::unique_ptr<ResidualWorkspace> make_workspace() const { return std::make_unique<ResidualWorkspace>(); }
  /// Means mu(x) and latent variances Sigma(x) of all dof() channels, eq. (14).
  virtual void predict(ResidualWorkspace& ws, const double* x, VecNd& mean, VecNd& var) const noexcept = 0;
  /// Means only (no variance work): for re-evaluations whose variances nobody uses.
  virtual void predict_mean(ResidualWorkspace& ws, const double* x, VecNd& mean) const noexcept {
    VecNd unused;
    predict(ws, x, mean, unused);
  }
  /// Mean of one channel, differentiable (the BEM solve, eq. (20)).
  virtual double mean_channel(ResidualWorkspace& ws, int channel, const double* x) const noexcept = 0;
  virtual Jet1 mean_channel(ResidualWorkspace& ws, int channel, const Jet1* x) const noexcept = 0;
  virtual Jet2 mean_channel(ResidualWorkspace& ws, int channel, const Jet2* x) const noexcept = 0;

  /// Queries of channels [c0, c1) in which only the inputs x[free[0..k)] change (the BEM: q_u,
  /// eq. (20); the Newton row solve: qdd_z); the other inputs keep their values in x (k <= kMaxDof).
  /// The default keeps a copy of x in ws for mean_free; GpResidual precomputes their part of the kernel.
  virtual void fix_inputs(ResidualWorkspace& ws, const double* x, const int* free, int k, int c0,
                          int c1) const noexcept {
    (void)c0;
    (void)c1;
    for (int i = 0; i < 3 * dof(); ++i) ws.fixed_x[i] = x[i];
    for (int j = 0; j < k; ++j) ws.free[j] = free[j];
    ws.num_free = k;
  }
  /// Mean of channel c (prepared by fix_inputs on ws) with the free inputs at xf, and d mean / d xf
  /// into grad (k entries). The default: one Jet1 evaluation per free input.
  virtual double mean_free(ResidualWorkspace& ws, int c, const double* xf, double* grad) const noexcept {
    Jet1 xj[3 * kMaxDof];
    for (int i = 0; i < 3 * dof(); ++i) xj[i] = Jet1(ws.fixed_x[i]);
    for (int j = 0; j < ws.num_free; ++j) xj[ws.free[j]] = Jet1(xf[j]);
    double mean = 0.0;
    for (int j = 0; j < ws.num_free; ++j) {
      xj[ws.free[j]].v[0] = 1.0;
      const Jet1 mu = mean_channel(ws, c, xj);
      xj[ws.free[j]].v[0] = 0.0;
      mean = mu.a;
      grad[j] = mu.v[0];
    }
    return ws.num_free > 0 ? mean : mean_channel(ws, c, ws.fixed_x);
  }
};

/// Value part of a double or a Jet.
inline double value_of(double x) noexcept { return x; }
template <int N>
double value_of(const ceres::Jet<double, N>& x) noexcept {
  return x.a;
}

/// The double or Jet with value `val` and derivative sum_j grad[j] d xf[j] (chain rule).
inline double with_gradient(double val, const double*, const double*, int) noexcept { return val; }
template <int N>
ceres::Jet<double, N> with_gradient(double val, const double* grad, const ceres::Jet<double, N>* xf, int k) noexcept {
  ceres::Jet<double, N> r(val);
  for (int j = 0; j < k; ++j) r.v += grad[j] * xf[j].v;
  return r;
}

/// CRTP helper: implements the three mean_channel overloads with Derived's
/// `template <class T> T mean_channel_t(ResidualWorkspace& ws, int channel, const T* x) const`.
template <class Derived>
class ResidualModelImpl : public ResidualModel {
 public:
  double mean_channel(ResidualWorkspace& ws, int c, const double* x) const noexcept override {
    return self().mean_channel_t(ws, c, x);
  }
  Jet1 mean_channel(ResidualWorkspace& ws, int c, const Jet1* x) const noexcept override {
    return self().mean_channel_t(ws, c, x);
  }
  Jet2 mean_channel(ResidualWorkspace& ws, int c, const Jet2* x) const noexcept override {
    return self().mean_channel_t(ws, c, x);
  }

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

}  // namespace peic::control
