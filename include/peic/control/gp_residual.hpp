// A peic::gp model as the learned part of S^gp, eq. (16): channel i is
// H^e_i (H_a^e channels first, then H_u^e), input x = (q, qd, qdd).
// Holds the model by reference and its own query workspace.
#pragma once

#include <stdexcept>
#include <string>
#include <type_traits>

#include "peic/control/residual_model.hpp"
#include "peic/gp/gp_model.hpp"
#include "peic/gp/predict.hpp"

namespace peic::control {

class GpResidual final : public ResidualModelImpl<GpResidual> {
 public:
  /// `model` must outlive this object; its sizes must fit `dof` coordinates.
  GpResidual(const gp::GpModel& model, int dof) : model_(model), ws_(model), dof_(dof), x_(3 * dof), grad_(3 * dof) {
    if (model.input_dim() != 3 * dof || model.num_outputs() != dof)
      throw std::invalid_argument("GpResidual: the GP model has " + std::to_string(model.input_dim()) + " inputs and " +
                                  std::to_string(model.num_outputs()) + " outputs; x = (q, qd, qdd) needs " +
                                  std::to_string(3 * dof) + " and one output per coordinate (" +
                                  std::to_string(dof) + ")");
  }
  int dof() const override { return dof_; }
  const gp::GpModel& model() const { return model_; }

  void predict(const double* x, VecNd& mean, VecNd& var) noexcept override {
    for (int i = 0; i < 3 * dof_; ++i) x_[i] = x[i];
    mean.resize(dof_);
    var.resize(dof_);
    gp::predict(model_, ws_, x_, mean, var);
  }

  void predict_mean(const double* x, VecNd& mean) noexcept override {
    for (int i = 0; i < 3 * dof_; ++i) x_[i] = x[i];
    mean.resize(dof_);
    gp::predict_mean(model_, ws_, x_, mean);
  }

  /// Vectorized mean, and for Jets the analytic gradient (predict_mean_grad) by the chain rule.
  template <class T>
  T mean_channel_t(int channel, const T* x) const {
    for (int i = 0; i < 3 * dof_; ++i) x_[i] = value_of(x[i]);
    if constexpr (std::is_same_v<T, double>) {
      ws_.dx = x_ - model_.x_offset();
      return gp::detail::channel_mean(model_.channel(channel), ws_);
    } else {
      const double mu = gp::predict_mean_grad(model_, ws_, channel, x_, grad_);
      return with_gradient(mu, grad_.data(), x, 3 * dof_);
    }
  }

  void fix_inputs(const double* x, const int* free, int k, int c0, int c1) noexcept override {
    for (int c = c0; c < c1; ++c) gp::fix_inputs(model_, ws_, c, x, free, k);
  }
  double mean_free(int c, const double* xf, double* grad) noexcept override {
    return gp::mean_free(model_, ws_, c, xf, grad);
  }

 private:
  const gp::GpModel& model_;
  mutable gp::GpWorkspace ws_;  // query scratch: one GpResidual belongs to one controller (thread)
  int dof_;
  mutable Eigen::VectorXd x_, grad_;
};

}  // namespace peic::control
