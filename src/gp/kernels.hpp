// The GP kernels behind predict.cpp's queries, one table per instruction set: chosen once
// at run time from what the CPU has (predict.hpp, kernel_isa()). Raw arrays only.
#pragma once

namespace peic::gp::detail {

/// gp::kVarPanel (gp_model.hpp, not included here: the ISA files include nothing with Eigen).
inline constexpr int kPanel = 8;

struct KernelTable {
  /// v_j = exp(s v_j), s v_j <= 0, in place.
  void (*exp_scaled)(double* v, int M, double s) noexcept;
  /// e_j = exp(-1/2 |u - b_j|^2), B column-major M x nx; returns sum_j alpha_j e_j.
  double (*basis_exp)(const double* B, const double* u, int nx, int M, const double* alpha, double* e) noexcept;
  /// sum_j w_j and gsum_f = sum_j w_j (b_j,f - u_f), w_j = alpha_j exp(-1/2 (d0_j + sum_f (b_j,f - u_f)^2)),
  /// for 1 or 2 free inputs.
  double (*mean_free1)(const double* d0, const double* const* b, const double* uf, const double* alpha, int M,
                       double* gsum) noexcept;
  double (*mean_free2)(const double* d0, const double* const* b, const double* uf, const double* alpha, int M,
                       double* gsum) noexcept;
  /// |F e|^2, F lower triangular M x M given as GpChannel::var_panels; e: M entries, t:
  /// padded_basis(M) doubles of scratch.
  double (*quad_form)(const double* panels, int M, const double* e, double* t) noexcept;
};

namespace {  // internal linkage: each ISA's file keeps its own copy, compiled with its flags
/// |u - b_j|^2, B column-major M x nx (the remainder loops).
inline double sq_dist(const double* B, const double* u, int nx, int M, int j) noexcept {
  double d = 0.0;
  for (int i = 0; i < nx; ++i) {
    const double t = B[static_cast<long>(i) * M + j] - u[i];
    d += t * t;
  }
  return d;
}
}  // namespace

/// The AVX2 + FMA and AVX-512F kernels (kernels_avx2.cpp, kernels_avx512.cpp): only to be
/// called where the CPU has the instructions.
const KernelTable& avx2_kernels() noexcept;
const KernelTable& avx512_kernels() noexcept;

}  // namespace peic::gp::detail
