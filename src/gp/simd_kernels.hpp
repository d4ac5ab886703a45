// The GP kernels of predict.cpp written once over a SIMD type S (kernels_avx2.cpp,
// kernels_avx512.cpp): S::V holds S::W doubles, and S provides set1, zero, load, store (both
// unaligned), add, sub, mul, fmadd(a, b, c) = a b + c, fnmadd(a, b, c) = c - a b, max,
// round (to nearest), scale2 (x 2^k, k integral), zero_below (0 where a < lo) and hsum.
// Each including file is compiled for its ISA and includes nothing else with external
// linkage: every function here has internal linkage, so no instantiation for one ISA can
// stand in for another's (or for the library's default-flag code) at link time.
#pragma once

#include "kernels.hpp"

namespace peic::gp::detail {
namespace {

/// exp(a) for a <= 0 (W lanes): 2^k exp(r), |r| <= ln2/2, Taylor degree 13 (rel. error < 1e-16
/// + rounding); a < -708 gives 0 (no subnormals: they would take microcode-slow paths downstream).
template <class S>
inline typename S::V exp_neg(typename S::V a) noexcept {
  using V = typename S::V;
  const V lo = S::set1(-708.0);
  const V a0 = a;
  a = S::max(lo, a);  // operand order: a NaN stays NaN
  const V k = S::round(S::mul(a, S::set1(1.4426950408889634)));
  V r = S::fnmadd(k, S::set1(6.93147180369123816490e-01), a);
  r = S::fnmadd(k, S::set1(1.90821492927058770002e-10), r);
  static constexpr double c[14] = {1.0 / 6227020800.0, 1.0 / 479001600.0, 1.0 / 39916800.0, 1.0 / 3628800.0,
                                   1.0 / 362880.0,     1.0 / 40320.0,     1.0 / 5040.0,       1.0 / 720.0,
                                   1.0 / 120.0,        1.0 / 24.0,        1.0 / 6.0,          0.5,
                                   1.0,                1.0};
  V p = S::set1(c[0]);
  for (int i = 1; i < 14; ++i) p = S::fmadd(p, r, S::set1(c[i]));
  return S::zero_below(S::scale2(p, k), a0, lo);
}

/// v_j = exp(s v_j) (s v_j <= 0), in place.
template <class S>
inline void exp_scaled_simd(double* v, int M, double s) noexcept {
  constexpr int W = S::W;
  const typename S::V vs = S::set1(s);
  int j = 0;
  for (; j + W <= M; j += W) S::store(v + j, exp_neg<S>(S::mul(S::load(v + j), vs)));
  if (j < M) {
    double t[W] = {};
    for (int i = j; i < M; ++i) t[i - j] = s * v[i];
    S::store(t, exp_neg<S>(S::load(t)));
    for (int i = j; i < M; ++i) v[i] = t[i - j];
  }
}

/// K W basis points of basis_exp_simd from j: K independent chains of squared distances keep
/// the FMA units busy (4 chains: 0.58x of the Eigen reference at M = 256, 2 chains: 0.72x).
template <class S, int K>
inline void basis_exp_block(const double* B, const double* u, int nx, int M, const double* alpha, int j, double* e,
                            typename S::V& dot) noexcept {
  using V = typename S::V;
  constexpr int W = S::W;
  V a[K];
  for (int h = 0; h < K; ++h) a[h] = S::zero();
  for (int i = 0; i < nx; ++i) {
    const V ui = S::set1(u[i]);
    const double* b = B + static_cast<long>(i) * M + j;
    for (int h = 0; h < K; ++h) {
      const V t = S::sub(S::load(b + h * W), ui);
      a[h] = S::fmadd(t, t, a[h]);
    }
  }
  for (int h = 0; h < K; ++h) {
    const V eh = exp_neg<S>(S::mul(a[h], S::set1(-0.5)));
    S::store(e + j + h * W, eh);
    dot = S::fmadd(S::load(alpha + j + h * W), eh, dot);
  }
}

/// e_j = exp(-1/2 |u - b_j|^2), B column-major M x nx, and sum_j alpha_j e_j in the same pass.
template <class S>
inline double basis_exp_simd(const double* B, const double* u, int nx, int M, const double* alpha,
                             double* e) noexcept {
  constexpr int W = S::W;
  typename S::V dot = S::zero();
  int j = 0;
  for (; j + 4 * W <= M; j += 4 * W) basis_exp_block<S, 4>(B, u, nx, M, alpha, j, e, dot);
  for (; j + W <= M; j += W) basis_exp_block<S, 1>(B, u, nx, M, alpha, j, e, dot);
  const int tail = j;
  for (; j < M; ++j) e[j] = sq_dist(B, u, nx, M, j);
  exp_scaled_simd<S>(e + tail, M - tail, -0.5);
  double sum = S::hsum(dot);
  for (j = tail; j < M; ++j) sum += alpha[j] * e[j];
  return sum;
}

/// One block of W basis points of mean_free_simd.
template <class S, int K>
inline void mean_free_block(const double* d0, const double* const* b, const typename S::V* u, const double* alpha,
                            int j, typename S::V& s, typename S::V* g) noexcept {
  using V = typename S::V;
  V d = S::load(d0 + j), t[K];
  for (int f = 0; f < K; ++f) {
    t[f] = S::sub(S::load(b[f] + j), u[f]);
    d = S::fmadd(t[f], t[f], d);
  }
  const V w = S::mul(S::load(alpha + j), exp_neg<S>(S::mul(d, S::set1(-0.5))));
  s = S::add(s, w);
  for (int f = 0; f < K; ++f) g[f] = S::fmadd(w, t[f], g[f]);
}

/// sum_j w_j and gsum_f = sum_j w_j (b_j,f - u_f) for K free inputs, w_j = alpha_j exp(-1/2 (d0_j +
/// sum_f (b_j,f - u_f)^2)): one pass, nothing stored.
template <class S, int K>
inline double mean_free_simd(const double* d0, const double* const* b, const double* uf, const double* alpha,
                             int M, double* gsum) noexcept {
  using V = typename S::V;
  constexpr int W = S::W;
  V s = S::zero(), g[K], u[K];
  for (int f = 0; f < K; ++f) {
    g[f] = S::zero();
    u[f] = S::set1(uf[f]);
  }
  int j = 0;
  for (; j + W <= M; j += W) mean_free_block<S, K>(d0, b, u, alpha, j, s, g);
  if (j < M) {  // tail, padded with alpha = 0
    double dt[W] = {}, at[W] = {}, bt[K][W] = {};
    const double* bp[K];
    for (int f = 0; f < K; ++f) bp[f] = bt[f];
    for (int i = j; i < M; ++i) {
      dt[i - j] = d0[i];
      at[i - j] = alpha[i];
      for (int f = 0; f < K; ++f) bt[f][i - j] = b[f][i];
    }
    mean_free_block<S, K>(dt, bp, u, at, 0, s, g);
  }
  for (int f = 0; f < K; ++f) gsum[f] = S::hsum(g[f]);
  return S::hsum(s);
}

/// |F e|^2, F lower triangular M x M read as GpChannel::var_panels (blocks of R x R, one
/// contiguous stream: the hardware prefetcher keeps up, where 8 column streams of F did not):
/// t = F e panel by panel, each F entry read once, M^2 / 2 FMAs. eq. (14)
template <class S>
inline double quad_form_simd(const double* P, int M, const double* e, double* t) noexcept {
  using V = typename S::V;
  constexpr int W = S::W, R = kPanel;
  static_assert(R == 8 && R % W == 0, "the unrolled panel below has 8 columns");
  const int Mp = (M + R - 1) / R * R;
  for (int i = 0; i < Mp; ++i) t[i] = 0.0;
  for (int j = 0; j < Mp; j += R) {
    V v[R];
    for (int k = 0; k < R; ++k) v[k] = S::set1(j + k < M ? e[j + k] : 0.0);
    for (int i = j; i < Mp; i += R, P += R * R)
      for (int h = 0; h < R; h += W) {
        const double* p = P + h;
        V a = S::fmadd(S::load(p), v[0], S::load(t + i + h));
        V b = S::mul(S::load(p + R), v[1]);
        a = S::fmadd(S::load(p + 2 * R), v[2], a);
        b = S::fmadd(S::load(p + 3 * R), v[3], b);
        a = S::fmadd(S::load(p + 4 * R), v[4], a);
        b = S::fmadd(S::load(p + 5 * R), v[5], b);
        a = S::fmadd(S::load(p + 6 * R), v[6], a);
        b = S::fmadd(S::load(p + 7 * R), v[7], b);
        S::store(t + i + h, S::add(a, b));
      }
  }
  V s = S::zero();
  for (int i = 0; i < Mp; i += W) {  // t is 0 beyond M
    const V a = S::load(t + i);
    s = S::fmadd(a, a, s);
  }
  return S::hsum(s);
}

template <class S>
constexpr KernelTable kernel_table() noexcept {
  KernelTable k{};
  k.exp_scaled = [](double* v, int M, double s) noexcept { exp_scaled_simd<S>(v, M, s); };
  k.basis_exp = [](const double* B, const double* u, int nx, int M, const double* alpha, double* e) noexcept {
    return basis_exp_simd<S>(B, u, nx, M, alpha, e);
  };
  k.mean_free1 = [](const double* d0, const double* const* b, const double* uf, const double* alpha, int M,
                    double* gsum) noexcept { return mean_free_simd<S, 1>(d0, b, uf, alpha, M, gsum); };
  k.mean_free2 = [](const double* d0, const double* const* b, const double* uf, const double* alpha, int M,
                    double* gsum) noexcept { return mean_free_simd<S, 2>(d0, b, uf, alpha, M, gsum); };
  k.quad_form = [](const double* panels, int M, const double* e, double* t) noexcept {
    return quad_form_simd<S>(panels, M, e, t);
  };
  return k;
}

}  // namespace
}  // namespace peic::gp::detail
