// The in-run reference of the GP benchmarks: the query of gp/predict.hpp written the
// straightforward Eigen way and compiled for the host (-march=native) in its own shared
// library with hidden symbols, so its Eigen instantiations never mix with the library's.
// Plain pointers across the boundary: Eigen's object layout depends on the flags.
#pragma once

namespace peic::bench::native {

/// One GP channel as gp::GpChannel stores it (column-major arrays).
struct GpChannelView {
  int M = 0, nx = 0;
  const double* basis = nullptr;     ///< M x nx, row j = sqrt(W) (x_j - x_offset)
  const double* sqrt_w = nullptr;    ///< nx
  const double* x_offset = nullptr;  ///< nx
  const double* alpha = nullptr;     ///< M
  const double* var_factor = nullptr;  ///< M x M, lower triangular F
  double prior_mean = 0.0;
  double signal_var = 0.0;
};

/// Mean at x; e: M doubles of scratch. eq. (14)
[[gnu::visibility("default")]] double mean(const GpChannelView& ch, const double* x, double* e) noexcept;

/// Mean and latent variance sf2 - |F e|^2 (clamped at 0) at x; e, t: M doubles each. eq. (14)
[[gnu::visibility("default")]] double mean_var(const GpChannelView& ch, const double* x, double* e, double* t,
                                               double& var) noexcept;

/// The ISA the reference was compiled for ("avx512f", "avx2", "sse2").
[[gnu::visibility("default")]] const char* isa() noexcept;

}  // namespace peic::bench::native
