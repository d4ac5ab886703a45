// Queries of a trained GpModel: mean and latent variance (without vartheta^2),
// eq. (14). Allocation-free and noexcept: every buffer lives in GpWorkspace.
// Inputs bind to Eigen::Ref without a copy when contiguous (VectorXd,
// fixed-size Matrix<double, n, 1>, Map, a column segment); a non-contiguous
// expression would make Ref allocate a temporary - pass contiguous storage.
// The kernels (portable Eigen, or AVX2 + FMA or AVX-512F chosen at run time) live in
// src/gp/, each compiled for its own ISA; the results differ between them by rounding only.
#pragma once

#include <Eigen/Core>

#include <cmath>

#include "peic/gp/gp_model.hpp"

namespace peic::gp {

/// The instruction set of the query kernels.
enum class KernelIsa { kPortable, kAvx2, kAvx512 };

/// The kernels the queries use: the widest this CPU has (AVX-512F, else AVX2 + FMA, else
/// portable Eigen), unless the environment variable PEIC_GP_KERNELS (portable | avx2 |
/// avx512) names another the CPU has. Chosen once, at the first call.
KernelIsa kernel_isa() noexcept;

/// Uses `isa` from now on (A/B comparisons, tests); false (nothing changed) if this CPU or
/// build lacks it. Not to be called while another thread queries.
bool set_kernel_isa(KernelIsa isa) noexcept;

/// "portable", "avx2", "avx512".
const char* kernel_isa_name(KernelIsa isa) noexcept;

namespace detail {
/// Mean of one channel at the scaled input in ws (ws.dx set): the basis exponentials into ws.e.
double channel_mean(const GpChannel& ch, GpWorkspace& ws) noexcept;
/// v = exp(s v), s v <= 0.
void exp_scaled(Eigen::Ref<Eigen::VectorXd> v, double s) noexcept;
}  // namespace detail

/// Mean of every channel at x (size input_dim) into mean (size num_outputs). eq. (14)
void predict_mean(const GpModel& model, GpWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
                  Eigen::Ref<Eigen::VectorXd> mean) noexcept;

/// Mean and latent variance Sigma = k* - k^T K^-1 k (>= 0, no vartheta^2) of every channel. eq. (14)
void predict(const GpModel& model, GpWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
             Eigen::Ref<Eigen::VectorXd> mean, Eigen::Ref<Eigen::VectorXd> var) noexcept;

/// Mean and latent variance of one channel.
void predict_channel(const GpModel& model, GpWorkspace& ws, int c, const Eigen::Ref<const Eigen::VectorXd>& x,
                     double& mean, double& var) noexcept;

/// Mean of channel c at x and its gradient d mean / dx (nx entries): with w_j = alpha_j e_j,
/// d mean / dx_i = sqrt(W_i) sum_j w_j (b_ji - u_i). eq. (14)
double predict_mean_grad(const GpModel& model, GpWorkspace& ws, int c,
                         const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> grad) noexcept;

/// Queries of channel c in which only the inputs free[0..k) change (the BEM: q_u, eq. (20); the
/// Newton row solve: qdd): the squared distances over the other inputs of x, once. The free set is
/// the workspace's (the last call sets it, the same for every channel prepared); x[free] unused.
void fix_inputs(const GpModel& model, GpWorkspace& ws, int c, const double* x, const int* free, int k) noexcept;

/// Mean of channel c (prepared by fix_inputs) with the free inputs at xf (k entries), and
/// d mean / d xf into grad: d mean / dx_i = sqrt(W_i) sum_j alpha_j e_j (b_ji - u_i). eq. (14)
double mean_free(const GpModel& model, GpWorkspace& ws, int c, const double* xf, double* grad) noexcept;

/// Mean of one channel, scalar-templated so Ceres can autodifferentiate through it
/// (T = double or ceres::Jet<double, N>; include <ceres/jet.h> for Jets). No allocation:
/// the scaled input lives in a stack array of kMaxInputDim entries. eq. (14)
template <class T>
T predict_mean_channel(const GpModel& model, int channel, const T* x) {
  using std::exp;
  const GpChannel& ch = model.channel(channel);
  const int nx = model.input_dim();
  const int M = ch.num_basis();
  T u[kMaxInputDim];
  for (int i = 0; i < nx; ++i) u[i] = (x[i] - model.x_offset()[i]) * ch.sqrt_w[i];
  T acc = T(ch.prior_mean);
  for (int j = 0; j < M; ++j) {
    T d = T(0.0);
    for (int i = 0; i < nx; ++i) {
      const T diff = u[i] - ch.basis(j, i);
      d += diff * diff;
    }
    acc += ch.alpha[j] * exp(-0.5 * d);
  }
  return acc;
}

}  // namespace peic::gp
