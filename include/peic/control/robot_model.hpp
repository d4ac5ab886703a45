// The model a controller uses, S^gp of eq. (16):
//   Dbar qdd + H^gp = B u,   H^gp = Hbar + mu(x),   x = (q, qd, qdd)
// with Dbar, Hbar from a DynamicsModel and mu, Sigma from an optional
// ResidualModel. Without a residual model this is the plain model (the
// physical model for the "model-based" EIC, or a nominal model with zero GP
// error).
#pragma once

#include <stdexcept>

#include "peic/control/residual_model.hpp"

namespace peic::control {

class RobotModel {
 public:
  /// `model` (and `residual`, may be null) must outlive this object.
  explicit RobotModel(const DynamicsModel& model, const ResidualModel* residual = nullptr)
      : model_(&model), residual_(residual) {
    if (model.dof() > kMaxDof || model.num_actuated() <= 0 || model.num_unactuated() <= 0)
      throw std::invalid_argument("RobotModel: model '" + model.name() + "' needs 0 < n, 0 < m, n + m <= kMaxDof");
    if (residual && residual->dof() != model.dof())
      throw std::invalid_argument("RobotModel: residual model dof does not match model '" + model.name() + "'");
  }

  const DynamicsModel& model() const { return *model_; }
  const ResidualModel* residual() const { return residual_; }
  bool has_residual() const { return residual_ != nullptr; }
  int dof() const { return model_->dof(); }
  int n() const { return model_->num_actuated(); }
  int m() const { return model_->num_unactuated(); }

  /// Dbar(q), H^gp(q, qd, qdd) and the variances Sigma (all channels; zero
  /// without a residual model). `x` is scratch of 3 dof entries; `ws` the residual's workspace
  /// (residual()->make_workspace(); unused without a residual model).
  void evaluate(const VecNd& q, const VecNd& qd, const VecNd& qdd, MatNd& D, VecNd& H, VecNd& var, double* x,
                ResidualWorkspace* ws) const noexcept {
    const int N = dof();
    model_->mass(q, D);
    model_->bias(q, qd, H);
    var.setZero(N);
    if (!residual_) return;
    fill_input(q, qd, qdd, x);
    VecNd mean(N);
    residual_->predict(*ws, x, mean, var);
    H += mean;
  }
  /// The same without the variances (means only), for re-evaluations at x*.
  void evaluate_mean(const VecNd& q, const VecNd& qd, const VecNd& qdd, MatNd& D, VecNd& H, double* x,
                     ResidualWorkspace* ws) const noexcept {
    const int N = dof();
    model_->mass(q, D);
    model_->bias(q, qd, H);
    if (!residual_) return;
    fill_input(q, qd, qdd, x);
    VecNd mean(N);
    residual_->predict_mean(*ws, x, mean);
    H += mean;
  }


 private:
  /// The GP input x = (q, qd, qdd), 3 dof entries (Sec. III-A).
  void fill_input(const VecNd& q, const VecNd& qd, const VecNd& qdd, double* x) const noexcept {
    const int N = dof();
    for (int i = 0; i < N; ++i) {
      x[i] = q[i];
      x[N + i] = qd[i];
      x[2 * N + i] = qdd[i];
    }
  }

  const DynamicsModel* model_;
  const ResidualModel* residual_;
};

}  // namespace peic::control
