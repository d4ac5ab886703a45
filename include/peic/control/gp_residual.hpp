// A peic::gp model as the learned part of S^gp, eq. (16): channel i is
// H^e_i (H_a^e channels first, then H_u^e), input x = (q, qd, qdd).
// Holds the model by reference; the query scratch is the caller's
// GpResidualWorkspace (make_workspace()).
//
// Beyond the data, linear in qdd. The model error H^e = (D - Dbar) qdd + ... is
// affine in qdd (eq. (16)), but a GP with a squared-exponential kernel decays
// back to its prior mean away from the data, and so loses the inertia correction
// where qdd is larger than anything it was trained on. Here each qdd entry is
// clamped to the range of the model's basis inputs (training points, or a subset
// or inducing points chosen from them), and the mean is extended linearly
// beyond that range with the GP's slope at the boundary:
//   mu(x) = mu(x_c) + sum_i dmu/dqdd_i(x_c) (qdd_i - qdd_c,i).
// q and qd are left as they are. The variance is taken at the unclamped x, so
// it still says how far outside the data the query is (the gain schedule,
// eqs. (19), (21)).
//
// Why: after a 50 ms host stall, the leg's commanded accelerations qdd* reach
// 100-900 rad/s^2, while the data reach 27. Without the extension, the hip row of
// S^gp falls back to the nominal inertia, which is 1.6-2.5 times the plant's. The
// real-time loop then chatters in saturation and falls (configs/README.md, "Leg:
// recovery from a host stall").
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "peic/control/residual_model.hpp"
#include "peic/gp/gp_model.hpp"
#include "peic/gp/predict.hpp"

namespace peic::control {

/// GpResidual's query scratch: the GP's workspace and the clamped input.
class GpResidualWorkspace final : public ResidualWorkspace {
 public:
  GpResidualWorkspace(const gp::GpModel& model, int dof) : query(model), x(3 * dof), xc(3 * dof), grad(3 * dof) {}
  gp::GpWorkspace query;                  // the GP queries' scratch
  Eigen::VectorXd x, xc, grad;            // the input, with qdd clamped to the data, a gradient
  int fixed_out[3 * kMaxDof] = {};        // fix_inputs: the fixed inputs beyond the data ...
  double fixed_xc[3 * kMaxDof] = {};      // ... their clamped values ...
  double fixed_delta[3 * kMaxDof] = {};   // ... and x - x_c along them
  int num_fixed_out = 0;
};

class GpResidual final : public ResidualModelImpl<GpResidual> {
 public:
  /// `model` must outlive this object; its sizes must fit `dof` coordinates.
  /// linear_qdd: extend the mean linearly in qdd beyond the data (above); false: the plain GP.
  GpResidual(const gp::GpModel& model, int dof, bool linear_qdd = true) : model_(model), dof_(dof) {
    if (model.input_dim() != 3 * dof || model.num_outputs() != dof)
      throw std::invalid_argument("GpResidual: the GP model has " + std::to_string(model.input_dim()) + " inputs and " +
                                  std::to_string(model.num_outputs()) + " outputs; x = (q, qd, qdd) needs " +
                                  std::to_string(3 * dof) + " and one output per coordinate (" +
                                  std::to_string(dof) + ")");
    const double inf = std::numeric_limits<double>::infinity();
    lo_.assign(3 * dof, -inf);
    hi_.assign(3 * dof, inf);
    if (linear_qdd) qdd_data_range(model, dof, lo_, hi_);
  }
  int dof() const override { return dof_; }
  std::unique_ptr<ResidualWorkspace> make_workspace() const override {
    return std::make_unique<GpResidualWorkspace>(model_, dof_);
  }
  const gp::GpModel& model() const { return model_; }
  /// The range of input i beyond which the mean is linear (+-inf: no limit; q and qd always).
  double input_lower(int i) const { return lo_[i]; }
  double input_upper(int i) const { return hi_[i]; }

  void predict(ResidualWorkspace& base, const double* x, VecNd& mean, VecNd& var) const noexcept override {
    GpResidualWorkspace& ws = own(base);
    const bool outside = clamp_into(ws, x);
    mean.resize(dof_);
    var.resize(dof_);
    gp::predict(model_, ws.query, ws.x, mean, var);  // the variance at the unclamped x
    if (outside)
      for (int c = 0; c < dof_; ++c) mean[c] = extended_mean(ws, c);
  }

  void predict_mean(ResidualWorkspace& base, const double* x, VecNd& mean) const noexcept override {
    GpResidualWorkspace& ws = own(base);
    mean.resize(dof_);
    if (!clamp_into(ws, x)) {
      gp::predict_mean(model_, ws.query, ws.x, mean);
      return;
    }
    for (int c = 0; c < dof_; ++c) mean[c] = extended_mean(ws, c);
  }

  /// Vectorized mean, and for Jets the analytic gradient (predict_mean_grad) by the chain rule.
  template <class T>
  T mean_channel_t(ResidualWorkspace& base, int channel, const T* x) const {
    GpResidualWorkspace& ws = own(base);
    double xv[3 * kMaxDof];
    for (int i = 0; i < 3 * dof_; ++i) xv[i] = value_of(x[i]);
    const bool outside = clamp_into(ws, xv);
    if constexpr (std::is_same_v<T, double>) {
      if (outside) return extended_mean(ws, channel);
      ws.query.dx = ws.x - model_.x_offset();
      return gp::detail::channel_mean(model_.channel(channel), ws.query);
    } else {
      const double mu =
          outside ? extended_mean(ws, channel) : gp::predict_mean_grad(model_, ws.query, channel, ws.x, ws.grad);
      return with_gradient(mu, ws.grad.data(), x, 3 * dof_);
    }
  }

  void fix_inputs(ResidualWorkspace& base, const double* x, const int* free, int k, int c0,
                  int c1) const noexcept override {
    GpResidualWorkspace& ws = own(base);
    clamp_into(ws, x);  // the fixed inputs' part of the kernel at their clamped values
    ws.num_free = k;
    bool is_free[3 * kMaxDof] = {};
    for (int j = 0; j < k; ++j) {
      ws.free[j] = free[j];
      is_free[free[j]] = true;
    }
    ws.num_fixed_out = 0;
    for (int i = 0; i < 3 * dof_; ++i)
      if (!is_free[i] && ws.xc[i] != ws.x[i]) {
        ws.fixed_out[ws.num_fixed_out] = i;
        ws.fixed_xc[ws.num_fixed_out] = ws.xc[i];
        ws.fixed_delta[ws.num_fixed_out++] = ws.x[i] - ws.xc[i];
      }
    for (int c = c0; c < c1; ++c) gp::fix_inputs(model_, ws.query, c, ws.xc.data(), free, k);
  }
  /// The prepared query (fix_inputs) with the free inputs at xf; beyond the data the extended
  /// mean, its exact gradient along the free inputs in O(M (k + clamped inputs)).
  double mean_free(ResidualWorkspace& base, int c, const double* xf, double* grad) const noexcept override {
    GpResidualWorkspace& ws = own(base);
    const int k = ws.num_free;
    double xfc[kMaxDof];
    bool outside = ws.num_fixed_out > 0;
    for (int j = 0; j < k; ++j) {
      xfc[j] = std::clamp(xf[j], lo_[ws.free[j]], hi_[ws.free[j]]);
      outside |= xfc[j] != xf[j];
    }
    if (!outside) return gp::mean_free(model_, ws.query, c, xf, grad);
    const gp::GpChannel& ch = model_.channel(c);
    const int M = ch.num_basis();
    // the GP at the clamped point: w = alpha e, mean and gradient along the free inputs
    double uf[kMaxDof];
    auto w = ws.query.t.head(M);
    w = ws.query.d_fixed.col(c).head(M);
    for (int j = 0; j < k; ++j) {
      const int i = ws.free[j];
      uf[j] = ch.sqrt_w[i] * (xfc[j] - model_.x_offset()[i]);
      w.array() += (ch.basis.col(i).array() - uf[j]).square();
    }
    gp::detail::exp_scaled(w, -0.5);
    w.array() *= ch.alpha.array();
    double mu = ch.prior_mean + w.sum();
    for (int j = 0; j < k; ++j) grad[j] = slope(ch, w, ws.free[j], uf[j]);
    auto r = ws.query.e.head(M);
    r.setZero();
    for (int j = 0; j < ws.num_fixed_out; ++j) {
      const int i = ws.fixed_out[j];
      const double u = ch.sqrt_w[i] * (ws.fixed_xc[j] - model_.x_offset()[i]);
      mu += slope(ch, w, i, u) * ws.fixed_delta[j];
      add_cross(ch, w, i, u, ws.fixed_delta[j], r);
    }
    for (int j = 0; j < k; ++j)
      if (xfc[j] != xf[j]) {
        mu += grad[j] * (xf[j] - xfc[j]);
        add_cross(ch, w, ws.free[j], uf[j], xf[j] - xfc[j], r);
      }
    for (int j = 0; j < k; ++j)  // cross terms for the free inputs inside the data
      if (xfc[j] == xf[j]) grad[j] += slope(ch, r, ws.free[j], uf[j]);
    return mu;
  }

 private:
  /// Per qdd input, the range of the basis inputs over all channels (a channel with
  /// sqrt(W_i) = 0 does not depend on input i and says nothing about it).
  static void qdd_data_range(const gp::GpModel& model, int dof, std::vector<double>& lo, std::vector<double>& hi) {
    for (int i = 2 * dof; i < 3 * dof; ++i) {
      double a = std::numeric_limits<double>::infinity(), b = -a;
      for (const gp::GpChannel& ch : model.channels()) {
        const double s = ch.sqrt_w[i];
        if (!(s > 0.0) || !std::isfinite(s)) continue;
        for (int j = 0; j < ch.num_basis(); ++j) {
          const double v = ch.basis(j, i) / s + model.x_offset()[i];
          a = std::min(a, v);
          b = std::max(b, v);
        }
      }
      if (a <= b) {
        lo[i] = a;
        hi[i] = b;
      }
    }
  }
  /// The workspace as this model's (make_workspace() made it: a static cast, no check).
  static GpResidualWorkspace& own(ResidualWorkspace& ws) noexcept { return static_cast<GpResidualWorkspace&>(ws); }
  /// ws.x = x, ws.xc = x with qdd clamped to the data range; true if any entry was clamped.
  bool clamp_into(GpResidualWorkspace& ws, const double* x) const noexcept {
    bool any = false;
    for (int i = 0; i < 3 * dof_; ++i) {
      ws.x[i] = x[i];
      ws.xc[i] = std::clamp(x[i], lo_[i], hi_[i]);
      any |= ws.xc[i] != x[i];
    }
    return any;
  }
  /// Mean of channel c at ws.x: the GP at ws.xc plus the linear extension along the
  /// clamped entries B, with its exact gradient in ws.grad:
  ///   d/dx_b = dmu/dx_b(xc) (b in B),
  ///   d/dx_a = dmu/dx_a(xc) + sum_{b in B} d2mu/dx_a dx_b(xc) (x_b - xc_b) (a not in B),
  /// d2mu/dx_a dx_b = s_a s_b sum_j alpha_j e_j (b_ja - u_a)(b_jb - u_b) for a != b.
  double extended_mean(GpResidualWorkspace& ws, int c) const noexcept {
    const gp::GpChannel& ch = model_.channel(c);
    const int M = ch.num_basis(), nx = 3 * dof_;
    double mu = gp::predict_mean_grad(model_, ws.query, c, ws.xc, ws.grad);  // leaves w = alpha e in query.t, u in query.u
    auto w = ws.query.t.head(M);
    auto r = ws.query.e.head(M);
    r.setZero();
    bool any = false;
    for (int b = 0; b < nx; ++b)
      if (ws.x[b] != ws.xc[b]) {
        mu += ws.grad[b] * (ws.x[b] - ws.xc[b]);
        add_cross(ch, w, b, ws.query.u[b], ws.x[b] - ws.xc[b], r);
        any = true;
      }
    if (any)
      for (int a = 0; a < nx; ++a)
        if (ws.x[a] == ws.xc[a]) ws.grad[a] += slope(ch, r, a, ws.query.u[a]);
    return mu;
  }
  /// s_i sum_j v_j (b_ji - u_i): with v = w = alpha e, dmu/dx_i; with v = r, the cross term
  /// sum_{b in B} d2mu/dx_i dx_b (x_b - xc_b) of extended_mean.
  static double slope(const gp::GpChannel& ch, const Eigen::Ref<const Eigen::VectorXd>& v, int i, double u) noexcept {
    return ch.sqrt_w[i] * ((ch.basis.col(i).array() - u) * v.array()).sum();
  }
  /// r_j += s_b (b_jb - u_b) w_j (x_b - xc_b): the clamped input b's part of the cross terms.
  static void add_cross(const gp::GpChannel& ch, const Eigen::Ref<const Eigen::VectorXd>& w, int b, double u,
                        double delta, Eigen::Ref<Eigen::VectorXd> r) noexcept {
    r.array() += (ch.sqrt_w[b] * delta) * (ch.basis.col(b).array() - u) * w.array();
  }

  const gp::GpModel& model_;
  int dof_;
  std::vector<double> lo_, hi_;
};

}  // namespace peic::control
