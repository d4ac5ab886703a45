// The GP queries of gp/predict.hpp and their kernels: a portable Eigen path and,
// chosen once at run time (__builtin_cpu_supports), AVX2 + FMA kernels compiled
// here with __attribute__((target)) -- never in a public header, so no program
// that includes the header compiles them with other flags than the library's.
#include "peic/gp/predict.hpp"

#if defined(__GNUC__) && defined(__x86_64__) && !defined(PEIC_GP_NO_AVX2)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>

namespace peic::gp {


namespace detail {

/// |u - b_j|^2, B column-major M x nx (the remainder loops of the kernels below).
inline double sq_dist(const double* B, const double* u, int nx, int M, int j) noexcept {
  double d = 0.0;
  for (int i = 0; i < nx; ++i) {
    const double t = B[static_cast<long>(i) * M + j] - u[i];
    d += t * t;
  }
  return d;
}

#if defined(__GNUC__) && defined(__x86_64__) && !defined(PEIC_GP_NO_AVX2)  // -DPEIC_GP_NO_AVX2: portable path only
#define PEIC_GP_AVX2 1
#define PEIC_GP_TARGET_AVX2 __attribute__((target("avx2,fma")))
/// AVX2 + FMA available at run time: the kernels below then take the 4-wide path even in a
/// default (SSE2) build; results differ from the SSE2 path by rounding only (FMA, exp ~1 ulp).
inline bool use_avx2() noexcept {
  static const bool ok = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return ok;
}

/// exp(a) for a <= 0 (4 lanes): 2^k exp(r), |r| <= ln2/2, Taylor degree 13 (rel. error < 1e-16
/// + rounding); a < -708 gives 0 (no subnormals: they would take microcode-slow paths downstream).
PEIC_GP_TARGET_AVX2 inline __m256d exp_neg4(__m256d a) noexcept {
  const __m256d lo = _mm256_set1_pd(-708.0);
  const __m256d under = _mm256_cmp_pd(a, lo, _CMP_LT_OQ);
  a = _mm256_max_pd(lo, a);  // operand order: a NaN stays NaN
  const __m256d k = _mm256_round_pd(_mm256_mul_pd(a, _mm256_set1_pd(1.4426950408889634)),
                                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256d r = _mm256_fnmadd_pd(k, _mm256_set1_pd(6.93147180369123816490e-01), a);
  r = _mm256_fnmadd_pd(k, _mm256_set1_pd(1.90821492927058770002e-10), r);
  static constexpr double c[14] = {1.0 / 6227020800.0, 1.0 / 479001600.0, 1.0 / 39916800.0, 1.0 / 3628800.0,
                                   1.0 / 362880.0,     1.0 / 40320.0,     1.0 / 5040.0,       1.0 / 720.0,
                                   1.0 / 120.0,        1.0 / 24.0,        1.0 / 6.0,          0.5,
                                   1.0,                1.0};
  __m256d p = _mm256_set1_pd(c[0]);
  for (int i = 1; i < 14; ++i) p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(c[i]));
  const __m128i ki = _mm256_cvtpd_epi32(k);  // exact: k integral, -1022 <= k <= 0
  const __m256i bits = _mm256_slli_epi64(_mm256_add_epi64(_mm256_cvtepi32_epi64(ki), _mm256_set1_epi64x(1023)), 52);
  return _mm256_andnot_pd(under, _mm256_mul_pd(p, _mm256_castsi256_pd(bits)));
}

/// v_j = exp(s v_j) (s v_j <= 0), in place.
PEIC_GP_TARGET_AVX2 inline void exp_scaled_avx2(double* v, int M, double s) noexcept {
  const __m256d vs = _mm256_set1_pd(s);
  int j = 0;
  for (; j + 4 <= M; j += 4) _mm256_storeu_pd(v + j, exp_neg4(_mm256_mul_pd(_mm256_loadu_pd(v + j), vs)));
  if (j < M) {
    alignas(32) double t[4] = {0.0, 0.0, 0.0, 0.0};
    for (int i = j; i < M; ++i) t[i - j] = s * v[i];
    _mm256_store_pd(t, exp_neg4(_mm256_load_pd(t)));
    for (int i = j; i < M; ++i) v[i] = t[i - j];
  }
}

/// e_j = exp(-1/2 |u - b_j|^2), B column-major M x nx; blocks of 8 basis points.
PEIC_GP_TARGET_AVX2 inline void basis_exp_avx2(const double* B, const double* u, int nx, int M, double* e) noexcept {
  const __m256d mhalf = _mm256_set1_pd(-0.5);
  int j = 0;
  for (; j + 8 <= M; j += 8) {
    __m256d a0 = _mm256_setzero_pd(), a1 = _mm256_setzero_pd();
    for (int i = 0; i < nx; ++i) {
      const __m256d ui = _mm256_set1_pd(u[i]);
      const double* b = B + static_cast<long>(i) * M + j;
      const __m256d t0 = _mm256_sub_pd(_mm256_loadu_pd(b), ui), t1 = _mm256_sub_pd(_mm256_loadu_pd(b + 4), ui);
      a0 = _mm256_fmadd_pd(t0, t0, a0);
      a1 = _mm256_fmadd_pd(t1, t1, a1);
    }
    _mm256_storeu_pd(e + j, exp_neg4(_mm256_mul_pd(a0, mhalf)));
    _mm256_storeu_pd(e + j + 4, exp_neg4(_mm256_mul_pd(a1, mhalf)));
  }
  const int tail = j;
  for (; j < M; ++j) e[j] = sq_dist(B, u, nx, M, j);
  exp_scaled_avx2(e + tail, M - tail, -0.5);
}

/// One block of 4 basis points of mean_free_avx2.
template <int K>
PEIC_GP_TARGET_AVX2 inline void mean_free_block(const double* d0, const double* const* b, const __m256d* u,
                                                const double* alpha, int j, __m256d& s, __m256d* g) noexcept {
  __m256d d = _mm256_loadu_pd(d0 + j), t[K];
  for (int f = 0; f < K; ++f) {
    t[f] = _mm256_sub_pd(_mm256_loadu_pd(b[f] + j), u[f]);
    d = _mm256_fmadd_pd(t[f], t[f], d);
  }
  const __m256d w = _mm256_mul_pd(_mm256_loadu_pd(alpha + j), exp_neg4(_mm256_mul_pd(d, _mm256_set1_pd(-0.5))));
  s = _mm256_add_pd(s, w);
  for (int f = 0; f < K; ++f) g[f] = _mm256_fmadd_pd(w, t[f], g[f]);
}

/// sum_j w_j and gsum_f = sum_j w_j (b_j,f - u_f) for K free inputs, w_j = alpha_j exp(-1/2 (d0_j +
/// sum_f (b_j,f - u_f)^2)): one pass, nothing stored (mean_free).
template <int K>
PEIC_GP_TARGET_AVX2 inline double mean_free_avx2(const double* d0, const double* const* b, const double* uf,
                                                 const double* alpha, int M, double* gsum) noexcept {
  __m256d s = _mm256_setzero_pd(), g[K], u[K];
  for (int f = 0; f < K; ++f) {
    g[f] = _mm256_setzero_pd();
    u[f] = _mm256_set1_pd(uf[f]);
  }
  int j = 0;
  for (; j + 4 <= M; j += 4) mean_free_block<K>(d0, b, u, alpha, j, s, g);
  if (j < M) {  // tail, padded with alpha = 0
    double dt[4] = {}, at[4] = {}, bt[K][4] = {};
    const double* bp[K];
    for (int f = 0; f < K; ++f) bp[f] = bt[f];
    for (int i = j; i < M; ++i) {
      dt[i - j] = d0[i];
      at[i - j] = alpha[i];
      for (int f = 0; f < K; ++f) bt[f][i - j] = b[f][i];
    }
    mean_free_block<K>(dt, bp, u, at, 0, s, g);
  }
  alignas(32) double r[4];
  for (int f = 0; f < K; ++f) {
    _mm256_store_pd(r, g[f]);
    gsum[f] = (r[0] + r[1]) + (r[2] + r[3]);
  }
  _mm256_store_pd(r, s);
  return (r[0] + r[1]) + (r[2] + r[3]);
}

/// |F e|^2, F lower triangular column-major M x M: t = F e by 8-column panels (t stays in L1,
/// each F entry is read once: M^2 / 2 FMAs, eq. (14)).
PEIC_GP_TARGET_AVX2 inline double quad_form_avx2(const double* F, int M, const double* e, double* t) noexcept {
  constexpr int kP = 8;
  for (int i = 0; i < M; ++i) t[i] = 0.0;
  int j = 0;
  for (; j + kP <= M; j += kP) {
    const double* c = F + static_cast<long>(j) * M;
    for (int r = j; r < j + kP; ++r)  // the kP x kP triangle
      for (int k = j; k <= r; ++k) t[r] += c[static_cast<long>(k - j) * M + r] * e[k];
    __m256d v[kP];
    for (int k = 0; k < kP; ++k) v[k] = _mm256_set1_pd(e[j + k]);
    int i = j + kP;
    for (; i + 4 <= M; i += 4) {
      const double* ci = c + i;
      __m256d a = _mm256_fmadd_pd(_mm256_loadu_pd(ci), v[0], _mm256_loadu_pd(t + i));
      __m256d b = _mm256_mul_pd(_mm256_loadu_pd(ci + M), v[1]);
      a = _mm256_fmadd_pd(_mm256_loadu_pd(ci + 2 * M), v[2], a);
      b = _mm256_fmadd_pd(_mm256_loadu_pd(ci + 3 * M), v[3], b);
      a = _mm256_fmadd_pd(_mm256_loadu_pd(ci + 4 * M), v[4], a);
      b = _mm256_fmadd_pd(_mm256_loadu_pd(ci + 5 * M), v[5], b);
      a = _mm256_fmadd_pd(_mm256_loadu_pd(ci + 6 * M), v[6], a);
      b = _mm256_fmadd_pd(_mm256_loadu_pd(ci + 7 * M), v[7], b);
      _mm256_storeu_pd(t + i, _mm256_add_pd(a, b));
    }
    for (; i < M; ++i)
      for (int k = 0; k < kP; ++k) t[i] += c[static_cast<long>(k) * M + i] * e[j + k];
  }
  for (; j < M; ++j) {
    const double* c0 = F + static_cast<long>(j) * M;
    for (int i = j; i < M; ++i) t[i] += c0[i] * e[j];
  }
  __m256d s = _mm256_setzero_pd();
  int i = 0;
  for (; i + 4 <= M; i += 4) {
    const __m256d a = _mm256_loadu_pd(t + i);
    s = _mm256_fmadd_pd(a, a, s);
  }
  alignas(32) double r[4];
  _mm256_store_pd(r, s);
  double q = (r[0] + r[1]) + (r[2] + r[3]);
  for (; i < M; ++i) q += t[i] * t[i];
  return q;
}
#endif

/// v = exp(s v), s v <= 0 (Eigen's array exp without AVX2).
void exp_scaled(Eigen::Ref<Eigen::VectorXd> v, double s) noexcept {
#ifdef PEIC_GP_AVX2
  if (use_avx2()) return exp_scaled_avx2(v.data(), static_cast<int>(v.size()), s);
#endif
  v.array() = (s * v.array()).exp();
}

/// e_j = exp(-1/2 |u - b_j|^2) for the channel's basis (M entries of ws.e), ws.dx already set.
/// Blocks of 8 basis points keep the squared distances in registers across the nx inputs.
inline void basis_exp(const GpChannel& ch, GpWorkspace& ws) noexcept {
  constexpr int kBlock = 8;
  const int nx = static_cast<int>(ch.sqrt_w.size());
  const int M = ch.num_basis();
  const double* B = ch.basis.data();
  double* e = ws.e.data();
  ws.u = ch.sqrt_w.cwiseProduct(ws.dx);
  const double* u = ws.u.data();
#ifdef PEIC_GP_AVX2
  if (use_avx2()) return basis_exp_avx2(B, u, nx, M, e);
#endif
  int j = 0;
  for (; j + kBlock <= M; j += kBlock) {
    using Blk = Eigen::Array<double, kBlock, 1>;
    Blk acc = (Eigen::Map<const Blk>(B + j) - u[0]).square();
    for (int i = 1; i < nx; ++i) acc += (Eigen::Map<const Blk>(B + static_cast<long>(i) * M + j) - u[i]).square();
    Eigen::Map<Blk>(e + j) = acc;
  }
  for (; j < M; ++j) e[j] = sq_dist(B, u, nx, M, j);
  ws.e.head(M).array() = (-0.5 * ws.e.head(M).array()).exp();
}

/// |F e|^2 with F lower triangular M x M (triangular matrix-vector product into t).
inline double quad_form(const Eigen::MatrixXd& F, const Eigen::Ref<const Eigen::VectorXd>& e,
                        Eigen::Ref<Eigen::VectorXd> t) noexcept {
#ifdef PEIC_GP_AVX2
  if (use_avx2()) return quad_form_avx2(F.data(), static_cast<int>(F.rows()), e.data(), t.data());
#endif
  t.noalias() = F.triangularView<Eigen::Lower>() * e;
  return t.squaredNorm();
}

/// Mean of one channel, ws.dx already set. eq. (14)
double channel_mean(const GpChannel& ch, GpWorkspace& ws) noexcept {
  basis_exp(ch, ws);
  return ch.prior_mean + ch.alpha.dot(ws.e.head(ch.num_basis()));
}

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
    const int M = ch.num_basis();
    mean[c] = detail::channel_mean(ch, ws);
    const double q = detail::quad_form(ch.var_factor, ws.e.head(M), ws.t.head(M));
    const double v = ch.hyper.signal_var - q;
    var[c] = (v > 0.0) ? v : 0.0;  // also maps NaN to 0: never a NaN out
  }
}

/// Mean and latent variance of one channel.
void predict_channel(const GpModel& model, GpWorkspace& ws, int c, const Eigen::Ref<const Eigen::VectorXd>& x,
                            double& mean, double& var) noexcept {
  const GpChannel& ch = model.channel(c);
  const int M = ch.num_basis();
  ws.dx = x - model.x_offset();
  mean = detail::channel_mean(ch, ws);
  const double v = ch.hyper.signal_var - detail::quad_form(ch.var_factor, ws.e.head(M), ws.t.head(M));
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
#ifdef PEIC_GP_AVX2
  if (detail::use_avx2() && (k == 1 || k == 2)) {
    const double* b[2];
    for (int j = 0; j < k; ++j) {
      const int i = ws.free_idx[j];
      uf[j] = ch.sqrt_w[i] * (xf[j] - model.x_offset()[i]);
      b[j] = ch.basis.col(i).data();
    }
    const double* d0 = ws.d_fixed.col(c).data();
    const double sw = k == 1 ? detail::mean_free_avx2<1>(d0, b, uf, ch.alpha.data(), M, grad)
                             : detail::mean_free_avx2<2>(d0, b, uf, ch.alpha.data(), M, grad);
    for (int j = 0; j < k; ++j) grad[j] *= ch.sqrt_w[ws.free_idx[j]];
    return ch.prior_mean + sw;
  }
#endif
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
