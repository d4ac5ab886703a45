// Local GP experts (gp/local.hpp) as the learned part of S^gp, eq. (16): each expert is a
// GpResidual (inputs x = (q, qd, qdd), one channel per coordinate, linear in qdd beyond
// its own data), blended by the model's distance gate,
//   mu(x) = sum_{k in S} g_k(x) mu_k(x),  Sigma(x) = sum_{k in S} g_k(x) Sigma_k(x),
//   g_k = exp(l_k) / sum_{m in S} exp(l_m),  l_k = -1/2 |G (x - c_k)|^2,
// S the L nearest experts. Derivatives (the BEM's Jets, mean_free) include the gate's:
//   d mu / dx_i = sum_k g_k (d mu_k / dx_i + mu_k (d l_k / dx_i - sum_m g_m d l_m / dx_i)),
//   d l_k / dx_i = -G_i^2 (x_i - c_ki).
// S is chosen at the query's value (a Jet's value part); fix_inputs chooses it once for the
// whole solve, so the BEM and the Newton row solve see one smooth function of their inputs.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "peic/control/gp_residual.hpp"
#include "peic/gp/local.hpp"

namespace peic::control {

/// LocalGpResidual's query scratch: one GpResidual workspace per expert and the gate.
class LocalGpResidualWorkspace final : public ResidualWorkspace {
 public:
  std::vector<std::unique_ptr<ResidualWorkspace>> experts;
  gp::ExpertGate gate;            // the last query's (fix_inputs: the solve's)
  double fixed_d2[gp::kMaxActiveExperts] = {};  // fix_inputs: |G (x - c_k)|^2 over the fixed inputs
  VecNd mean, var;                // one expert's query
};

class LocalGpResidual final : public ResidualModelImpl<LocalGpResidual> {
 public:
  /// `model` must outlive this object; its sizes must fit `dof` coordinates (as GpResidual).
  LocalGpResidual(const gp::LocalGpModel& model, int dof, bool linear_qdd = true) : model_(model), dof_(dof) {
    if (model.empty()) throw std::invalid_argument("LocalGpResidual: no expert");
    for (const gp::GpModel& e : model.experts()) experts_.push_back(std::make_unique<GpResidual>(e, dof, linear_qdd));
  }
  int dof() const override { return dof_; }
  std::unique_ptr<ResidualWorkspace> make_workspace() const override {
    auto ws = std::make_unique<LocalGpResidualWorkspace>();
    for (const auto& e : experts_) ws->experts.push_back(e->make_workspace());
    return ws;
  }
  const gp::LocalGpModel& model() const { return model_; }

  void predict(ResidualWorkspace& base, const double* x, VecNd& mean, VecNd& var) const noexcept override {
    LocalGpResidualWorkspace& ws = own(base);
    gp::gate(model_, x, ws.gate);
    mean.setZero(dof_);
    var.setZero(dof_);
    for (int j = 0; j < ws.gate.num_active; ++j) {
      const int k = ws.gate.active[j];
      experts_[k]->predict(*ws.experts[k], x, ws.mean, ws.var);
      mean += ws.gate.weight[j] * ws.mean;
      var += ws.gate.weight[j] * ws.var;
    }
  }

  void predict_mean(ResidualWorkspace& base, const double* x, VecNd& mean) const noexcept override {
    LocalGpResidualWorkspace& ws = own(base);
    gp::gate(model_, x, ws.gate);
    mean.setZero(dof_);
    for (int j = 0; j < ws.gate.num_active; ++j) {
      const int k = ws.gate.active[j];
      experts_[k]->predict_mean(*ws.experts[k], x, ws.mean);
      mean += ws.gate.weight[j] * ws.mean;
    }
  }

  template <class T>
  T mean_channel_t(ResidualWorkspace& base, int channel, const T* x) const {
    LocalGpResidualWorkspace& ws = own(base);
    double xv[3 * kMaxDof];
    for (int i = 0; i < 3 * dof_; ++i) xv[i] = value_of(x[i]);
    gp::gate(model_, xv, ws.gate);
    const int n = ws.gate.num_active;
    if constexpr (std::is_same_v<T, double>) {
      double mu = 0.0;
      for (int j = 0; j < n; ++j) {
        const int k = ws.gate.active[j];
        mu += ws.gate.weight[j] * experts_[k]->mean_channel(*ws.experts[k], channel, x);
      }
      return mu;
    } else {
      // the weights as Jets, relative to the nearest expert's value (no underflow)
      const double* G = model_.gate_scale().data();
      T w[gp::kMaxActiveExperts], sum(0.0);
      for (int j = 0; j < n; ++j) {
        const int k = ws.gate.active[j];
        T l(0.0);
        for (int i = 0; i < 3 * dof_; ++i)
          if (G[i] != 0.0) {
            const T t = G[i] * (x[i] - model_.centers()(k, i));
            l += t * t;
          }
        using std::exp;
        w[j] = exp(-0.5 * (l - ws.gate.dist2[0]));
        sum += w[j];
      }
      T mu(0.0);
      for (int j = 0; j < n; ++j) {
        const int k = ws.gate.active[j];
        mu += (w[j] / sum) * experts_[k]->mean_channel(*ws.experts[k], channel, x);
      }
      return mu;
    }
  }

  void fix_inputs(ResidualWorkspace& base, const double* x, const int* free, int k, int c0,
                  int c1) const noexcept override {
    LocalGpResidualWorkspace& ws = own(base);
    gp::gate(model_, x, ws.gate);
    ws.num_free = k;
    bool is_free[3 * kMaxDof] = {};
    for (int j = 0; j < k; ++j) {
      ws.free[j] = free[j];
      is_free[free[j]] = true;
    }
    const double* G = model_.gate_scale().data();
    for (int j = 0; j < ws.gate.num_active; ++j) {
      const int e = ws.gate.active[j];
      experts_[e]->fix_inputs(*ws.experts[e], x, free, k, c0, c1);
      double d = 0.0;
      for (int i = 0; i < 3 * dof_; ++i)
        if (!is_free[i]) {
          const double t = G[i] * (x[i] - model_.centers()(e, i));
          d += t * t;
        }
      ws.fixed_d2[j] = d;
    }
  }

  /// The prepared query (fix_inputs; its experts and gate) with the free inputs at xf.
  double mean_free(ResidualWorkspace& base, int c, const double* xf, double* grad) const noexcept override {
    LocalGpResidualWorkspace& ws = own(base);
    const int n = ws.gate.num_active, k = ws.num_free;
    const double* G = model_.gate_scale().data();
    double mu[gp::kMaxActiveExperts], l[gp::kMaxActiveExperts], g[gp::kMaxActiveExperts];
    double gk[gp::kMaxActiveExperts][kMaxDof], dl[gp::kMaxActiveExperts][kMaxDof];
    double lmax = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < n; ++j) {
      const int e = ws.gate.active[j];
      mu[j] = experts_[e]->mean_free(*ws.experts[e], c, xf, gk[j]);
      double d = ws.fixed_d2[j];
      for (int f = 0; f < k; ++f) {
        const int i = ws.free[f];
        const double t = xf[f] - model_.centers()(e, i);
        d += G[i] * G[i] * t * t;
        dl[j][f] = -G[i] * G[i] * t;
      }
      l[j] = -0.5 * d;
      lmax = std::max(lmax, l[j]);
    }
    double sum = 0.0;
    for (int j = 0; j < n; ++j) {
      g[j] = std::exp(l[j] - lmax);
      sum += g[j];
    }
    double mean = 0.0;
    for (int j = 0; j < n; ++j) {
      g[j] /= sum;
      mean += g[j] * mu[j];
    }
    for (int f = 0; f < k; ++f) {
      double dbar = 0.0;
      for (int j = 0; j < n; ++j) dbar += g[j] * dl[j][f];
      double s = 0.0;
      for (int j = 0; j < n; ++j) s += g[j] * (gk[j][f] + mu[j] * (dl[j][f] - dbar));
      grad[f] = s;
    }
    return mean;
  }

 private:
  static LocalGpResidualWorkspace& own(ResidualWorkspace& ws) noexcept {
    return static_cast<LocalGpResidualWorkspace&>(ws);
  }
  const gp::LocalGpModel& model_;
  int dof_;
  std::vector<std::unique_ptr<GpResidual>> experts_;
};

}  // namespace peic::control
