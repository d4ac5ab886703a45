// The GP queries of gp/predict.hpp: a portable Eigen path and, chosen once at run time
// (__builtin_cpu_supports), the AVX2 + FMA or AVX-512F kernels of simd_kernels.hpp, each
// compiled in its own file for its ISA -- never in a public header, so no program that
// includes the header compiles them with other flags than the library's.
#include "peic/gp/predict.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "kernels.hpp"

namespace peic::gp {

namespace {

#if defined(__GNUC__) && defined(__x86_64__) && !defined(PEIC_GP_NO_SIMD)
constexpr bool kBuiltWithSimd = true;
#else
constexpr bool kBuiltWithSimd = false;
#endif

bool cpu_has(KernelIsa isa) noexcept {
  if (isa == KernelIsa::kPortable) return true;
  if constexpr (!kBuiltWithSimd) {
    return false;
  } else {
    __builtin_cpu_init();
    const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    switch (isa) {
      case KernelIsa::kAvx2: return avx2;
      case KernelIsa::kAvx512: return avx2 && __builtin_cpu_supports("avx512f");
      case KernelIsa::kPortable: break;
    }
    return false;  // not an ISA of this enum
  }
}

/// The best the CPU has, or PEIC_GP_KERNELS (portable | avx2 | avx512) where it has that.
KernelIsa initial_isa() noexcept {
  if (const char* want = std::getenv("PEIC_GP_KERNELS"); want && *want)
    for (KernelIsa isa : {KernelIsa::kPortable, KernelIsa::kAvx2, KernelIsa::kAvx512})
      if (std::strcmp(want, kernel_isa_name(isa)) == 0 && cpu_has(isa)) return isa;
  return cpu_has(KernelIsa::kAvx512) ? KernelIsa::kAvx512 : cpu_has(KernelIsa::kAvx2) ? KernelIsa::kAvx2 : KernelIsa::kPortable;
}

std::atomic<KernelIsa>& active_isa() noexcept {
  static std::atomic<KernelIsa> isa{initial_isa()};
  return isa;
}

}  // namespace

KernelIsa kernel_isa() noexcept { return active_isa().load(std::memory_order_relaxed); }

bool set_kernel_isa(KernelIsa isa) noexcept {
  if (!cpu_has(isa)) return false;
  active_isa().store(isa, std::memory_order_relaxed);
  return true;
}

const char* kernel_isa_name(KernelIsa isa) noexcept {
  switch (isa) {
    case KernelIsa::kAvx2: return "avx2";
    case KernelIsa::kAvx512: return "avx512";
    case KernelIsa::kPortable: break;
  }
  return "portable";
}

namespace detail {

static_assert(kPanel == kVarPanel, "the kernels' panel size is GpChannel::var_panels'");

/// The SIMD kernels of the active ISA, or nullptr: the portable Eigen code below.
inline const KernelTable* simd() noexcept {
  if constexpr (kBuiltWithSimd) {
    switch (kernel_isa()) {
      case KernelIsa::kAvx512: return &avx512_kernels();
      case KernelIsa::kAvx2: return &avx2_kernels();
      case KernelIsa::kPortable: break;
    }
  }
  return nullptr;
}

/// v = exp(s v), s v <= 0 (Eigen's array exp on the portable path).
void exp_scaled(Eigen::Ref<Eigen::VectorXd> v, double s) noexcept {
  if (const KernelTable* k = simd()) return k->exp_scaled(v.data(), static_cast<int>(v.size()), s);
  v.array() = (s * v.array()).exp();
}

/// e_j = exp(-1/2 |u - b_j|^2) for the channel's basis (M entries of ws.e), ws.dx already set;
/// returns sum_j alpha_j e_j. Blocks of 8 basis points keep the squared distances in registers
/// across the nx inputs.
inline double basis_exp(const GpChannel& ch, GpWorkspace& ws) noexcept {
  constexpr int kBlock = 8;
  const int nx = static_cast<int>(ch.sqrt_w.size());
  const int M = ch.num_basis();
  const double* B = ch.basis.data();
  double* e = ws.e.data();
  ws.u = ch.sqrt_w.cwiseProduct(ws.dx);
  const double* u = ws.u.data();
  if (const KernelTable* k = simd()) return k->basis_exp(B, u, nx, M, ch.alpha.data(), e);
  int j = 0;
  for (; j + kBlock <= M; j += kBlock) {
    using Blk = Eigen::Array<double, kBlock, 1>;
    Blk acc = (Eigen::Map<const Blk>(B + j) - u[0]).square();
    for (int i = 1; i < nx; ++i) acc += (Eigen::Map<const Blk>(B + static_cast<long>(i) * M + j) - u[i]).square();
    Eigen::Map<Blk>(e + j) = acc;
  }
  for (; j < M; ++j) e[j] = sq_dist(B, u, nx, M, j);
  ws.e.head(M).array() = (-0.5 * ws.e.head(M).array()).exp();
  return ch.alpha.dot(ws.e.head(M));
}

/// |F e|^2 with F lower triangular M x M (triangular matrix-vector product into t, which
/// has padded_basis(M) entries; the SIMD kernels read F as ch.var_panels).
inline double quad_form(const GpChannel& ch, const double* e, Eigen::Ref<Eigen::VectorXd> t) noexcept {
  const int M = ch.num_basis();
  if (const KernelTable* k = simd()) return k->quad_form(ch.var_panels.data(), M, e, t.data());
  t.head(M).noalias() = ch.var_factor.triangularView<Eigen::Lower>() * Eigen::Map<const Eigen::VectorXd>(e, M);
  return t.head(M).squaredNorm();
}

/// Mean of one channel, ws.dx already set. eq. (14)
double channel_mean(const GpChannel& ch, GpWorkspace& ws) noexcept { return ch.prior_mean + basis_exp(ch, ws); }

}  // namespace detail

/// Mean of every channel at x (size input_dim) into mean (size num_outputs). eq. (14)
void predict_mean(const GpModel& model, GpWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
                         Eigen::Ref<Eigen::VectorXd> mean) noexcept {
  ws.dx = x - model.x_offset();
  for (int c = 0; c < model.num_outputs(); ++c) mean[c] = detail::channel_mean(model.channel(c), ws);
}

/// Mean and latent variance Sigma = k* - k^T K^-1 k (>= 0, no vartheta^2) of every channel. eq. (14)
void predict(const GpModel& model, GpWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
                    Eigen::Ref<Eigen::VectorXd> mean, Eigen::Ref<Eigen::VectorXd> var) noexcept {
  ws.dx = x - model.x_offset();
  for (int c = 0; c < model.num_outputs(); ++c) {
    const GpChannel& ch = model.channel(c);
    mean[c] = detail::channel_mean(ch, ws);
    const double q = detail::quad_form(ch, ws.e.data(), ws.t);
    const double v = ch.hyper.signal_var - q;
    var[c] = (v > 0.0) ? v : 0.0;  // also maps NaN to 0: never a NaN out
  }
}

/// Mean and latent variance of one channel.
void predict_channel(const GpModel& model, GpWorkspace& ws, int c, const Eigen::Ref<const Eigen::VectorXd>& x,
                            double& mean, double& var) noexcept {
  const GpChannel& ch = model.channel(c);
  ws.dx = x - model.x_offset();
  mean = detail::channel_mean(ch, ws);
  const double v = ch.hyper.signal_var - detail::quad_form(ch, ws.e.data(), ws.t);
  var = (v > 0.0) ? v : 0.0;
}

/// Mean of channel c at x and its gradient d mean / dx (nx entries): with w_j = alpha_j e_j,
/// d mean / dx_i = sqrt(W_i) sum_j w_j (b_ji - u_i). eq. (14)
double predict_mean_grad(const GpModel& model, GpWorkspace& ws, int c,
                                const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> grad) noexcept {
  const GpChannel& ch = model.channel(c);
  const int M = ch.num_basis();
  ws.dx = x - model.x_offset();
  detail::basis_exp(ch, ws);
  auto w = ws.t.head(M);
  w = ch.alpha.cwiseProduct(ws.e.head(M));
  for (int i = 0; i < model.input_dim(); ++i)
    grad[i] = ch.sqrt_w[i] * ((ch.basis.col(i).array() - ws.u[i]) * w.array()).sum();
  return ch.prior_mean + w.sum();
}

/// Queries of channel c in which only the inputs free[0..k) change (the BEM: q_u, eq. (20); the
/// Newton row solve: qdd): the squared distances over the other inputs of x, once. The free set is
/// the workspace's (the last call sets it, the same for every channel prepared); x[free] unused.
void fix_inputs(const GpModel& model, GpWorkspace& ws, int c, const double* x, const int* free, int k) noexcept {
  const GpChannel& ch = model.channel(c);
  const int nx = model.input_dim(), M = ch.num_basis();
  bool is_free[kMaxInputDim] = {};
  ws.num_free = k;
  for (int j = 0; j < k; ++j) {
    ws.free_idx[j] = free[j];
    is_free[free[j]] = true;
  }
  auto d = ws.d_fixed.col(c).head(M);
  d.setZero();
  for (int i = 0; i < nx; ++i)
    if (!is_free[i]) d.array() += (ch.basis.col(i).array() - ch.sqrt_w[i] * (x[i] - model.x_offset()[i])).square();
}

/// Mean of channel c (prepared by fix_inputs) with the free inputs at xf (k entries), and
/// d mean / d xf into grad: d mean / dx_i = sqrt(W_i) sum_j alpha_j e_j (b_ji - u_i). eq. (14)
double mean_free(const GpModel& model, GpWorkspace& ws, int c, const double* xf, double* grad) noexcept {
  const GpChannel& ch = model.channel(c);
  const int M = ch.num_basis(), k = ws.num_free;
  double uf[kMaxInputDim];
  const detail::KernelTable* simd = detail::simd();
  if (simd && (k == 1 || k == 2)) {
    const double* b[2];
    for (int j = 0; j < k; ++j) {
      const int i = ws.free_idx[j];
      uf[j] = ch.sqrt_w[i] * (xf[j] - model.x_offset()[i]);
      b[j] = ch.basis.col(i).data();
    }
    const double* d0 = ws.d_fixed.col(c).data();
    const double sw = (k == 1 ? simd->mean_free1 : simd->mean_free2)(d0, b, uf, ch.alpha.data(), M, grad);
    for (int j = 0; j < k; ++j) grad[j] *= ch.sqrt_w[ws.free_idx[j]];
    return ch.prior_mean + sw;
  }
  auto w = ws.t.head(M);
  w = ws.d_fixed.col(c).head(M);
  for (int j = 0; j < k; ++j) {
    const int i = ws.free_idx[j];
    uf[j] = ch.sqrt_w[i] * (xf[j] - model.x_offset()[i]);
    w.array() += (ch.basis.col(i).array() - uf[j]).square();
  }
  detail::exp_scaled(w, -0.5);
  w.array() *= ch.alpha.array();
  for (int j = 0; j < k; ++j) {
    const int i = ws.free_idx[j];
    grad[j] = ch.sqrt_w[i] * ((ch.basis.col(i).array() - uf[j]) * w.array()).sum();
  }
  return ch.prior_mean + w.sum();
}


}  // namespace peic::gp
