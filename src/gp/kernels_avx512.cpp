// The kernels of simd_kernels.hpp for AVX-512F (compiled with -mavx512f -mfma, CMakeLists.txt;
// called only where the CPU has them): 8 lanes, the same operations lane by lane as AVX2.
#include <immintrin.h>

#include "simd_kernels.hpp"

namespace peic::gp::detail {
namespace {

struct Avx512 {
  using V = __m512d;
  static constexpr int W = 8;
  static V set1(double a) { return _mm512_set1_pd(a); }
  static V zero() { return _mm512_setzero_pd(); }
  static V load(const double* p) { return _mm512_loadu_pd(p); }
  static void store(double* p, V v) { _mm512_storeu_pd(p, v); }
  static V add(V a, V b) { return _mm512_add_pd(a, b); }
  static V sub(V a, V b) { return _mm512_sub_pd(a, b); }
  static V mul(V a, V b) { return _mm512_mul_pd(a, b); }
  static V fmadd(V a, V b, V c) { return _mm512_fmadd_pd(a, b, c); }
  static V fnmadd(V a, V b, V c) { return _mm512_fnmadd_pd(a, b, c); }
  static V max(V a, V b) { return _mm512_max_pd(a, b); }
  static V round(V a) { return _mm512_roundscale_pd(a, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC); }
  /// x 2^k for integral k in [-1022, 0] (exact: k through int32).
  static V scale2(V x, V k) {
    const __m512i bits =
        _mm512_slli_epi64(_mm512_add_epi64(_mm512_cvtepi32_epi64(_mm512_cvtpd_epi32(k)), _mm512_set1_epi64(1023)), 52);
    return _mm512_mul_pd(x, _mm512_castsi512_pd(bits));
  }
  static V zero_below(V x, V a, V lo) { return _mm512_maskz_mov_pd(~_mm512_cmp_pd_mask(a, lo, _CMP_LT_OQ), x); }
  static double hsum(V v) {
    alignas(64) double r[8];
    _mm512_store_pd(r, v);
    return ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
  }
};

// constant-initialized: no guard to check on each query
constexpr KernelTable kAvx512Kernels = kernel_table<Avx512>();

}  // namespace

const KernelTable& avx512_kernels() noexcept { return kAvx512Kernels; }

}  // namespace peic::gp::detail
