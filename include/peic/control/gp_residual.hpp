// A peic::gp model as the learned part of S^gp, eq. (16): channel i is
// H^e_i (H_a^e channels first, then H_u^e), input x = (q, qd, qdd).
// Holds the model by reference and its own query workspace.
#pragma once

#include <stdexcept>
#include <string>

#include "peic/control/residual_model.hpp"
#include "peic/gp/gp_model.hpp"
#include "peic/gp/predict.hpp"

namespace peic::control {

class GpResidual final : public ResidualModelImpl<GpResidual> {
 public:
  /// `model` must outlive this object; its sizes must fit `dof` coordinates.
  GpResidual(const gp::GpModel& model, int dof) : model_(model), ws_(model), dof_(dof), x_(3 * dof) {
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

  template <class T>
  T mean_channel_t(int channel, const T* x) const {
    return gp::predict_mean_channel(model_, channel, x);
  }

 private:
  const gp::GpModel& model_;
  gp::GpWorkspace ws_;
  int dof_;
  Eigen::VectorXd x_;
};

}  // namespace peic::control
