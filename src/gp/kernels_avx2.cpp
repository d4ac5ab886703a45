// The kernels of simd_kernels.hpp for AVX2 + FMA (compiled with -mavx2 -mfma, CMakeLists.txt;
// called only where the CPU has them).
#include <immintrin.h>

#include "simd_kernels.hpp"

namespace peic::gp::detail {
namespace {

struct Avx2 {
  using V = __m256d;
  static constexpr int W = 4;
  static V set1(double a) { return _mm256_set1_pd(a); }
  static V zero() { return _mm256_setzero_pd(); }
  static V load(const double* p) { return _mm256_loadu_pd(p); }
  static void store(double* p, V v) { _mm256_storeu_pd(p, v); }
  static V add(V a, V b) { return _mm256_add_pd(a, b); }
  static V sub(V a, V b) { return _mm256_sub_pd(a, b); }
  static V mul(V a, V b) { return _mm256_mul_pd(a, b); }
  static V fmadd(V a, V b, V c) { return _mm256_fmadd_pd(a, b, c); }
  static V fnmadd(V a, V b, V c) { return _mm256_fnmadd_pd(a, b, c); }
  static V max(V a, V b) { return _mm256_max_pd(a, b); }
  static V round(V a) { return _mm256_round_pd(a, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC); }
  /// x 2^k for integral k in [-1022, 0] (exact: k through int32).
  static V scale2(V x, V k) {
    const __m256i bits =
        _mm256_slli_epi64(_mm256_add_epi64(_mm256_cvtepi32_epi64(_mm256_cvtpd_epi32(k)), _mm256_set1_epi64x(1023)), 52);
    return _mm256_mul_pd(x, _mm256_castsi256_pd(bits));
  }
  static V zero_below(V x, V a, V lo) { return _mm256_andnot_pd(_mm256_cmp_pd(a, lo, _CMP_LT_OQ), x); }
  static double hsum(V v) {
    alignas(32) double r[4];
    _mm256_store_pd(r, v);
    return (r[0] + r[1]) + (r[2] + r[3]);
  }
};

// constant-initialized: no guard to check on each query
constexpr KernelTable kAvx2Kernels = kernel_table<Avx2>();

}  // namespace

const KernelTable& avx2_kernels() noexcept { return kAvx2Kernels; }

}  // namespace peic::gp::detail
