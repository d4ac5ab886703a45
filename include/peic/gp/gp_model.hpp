// The trained GP model (immutable) and its query workspace, in the style of
// mjModel/mjData: GpModel holds everything a query needs, computed once at
// fit time; GpWorkspace holds the preallocated buffers of one query thread.
//
// Each output is an independent channel with its own hyperparameters and
// basis set (training points, a selected subset, or inducing inputs). A
// channel predicts, for e_j = exp(-1/2 |u - b_j|^2), u = sqrt(W)(x - x_offset):
//   mean = m0 + sum_j alpha_j e_j               (alpha = sf2 K^-1 Y, eq. (14))
//   var  = sf2 - |F e|^2,  clamped >= 0          (F = sf2 L^-1, K = L L^T: k^T K^-1 k = |L^-1 k|^2, eq. (14))
// with F lower triangular (for sparse models alpha and F are the corresponding
// M-vector and M x M factor of K_mm^-1 - P^-1, see sparse.hpp).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "peic/gp/kernel.hpp"

namespace peic::gp {

/// Largest input dimension a model may have (fixed-size stack buffers in predict_mean_channel).
inline constexpr int kMaxInputDim = 64;
/// Block size of GpChannel::var_panels; basis counts are padded to a multiple of it there.
inline constexpr int kVarPanel = 8;
/// M rounded up to a multiple of kVarPanel.
constexpr int padded_basis(int M) { return (M + kVarPanel - 1) / kVarPanel * kVarPanel; }

enum class SparseMethod : std::uint32_t { kNone = 0, kSoD = 1, kVfe = 2 };
const char* to_string(SparseMethod m);
/// "none" | "sod" | "vfe"; throws peic::Error otherwise.
SparseMethod sparse_method_from_string(const std::string& s);

/// One output channel, in the pre-scaled form the query uses.
struct GpChannel {
  std::string name;
  ChannelHyper hyper;            ///< raw units (what `info` reports)
  double prior_mean = 0.0;       ///< m0: 0 (the paper's zero prior mean) unless targets were normalized
  Eigen::VectorXd sqrt_w;        ///< nx, sqrt(W_i) = 1/l_i
  Eigen::MatrixXd basis;         ///< M x nx, row j = sqrt(W) (x_j - x_offset); column-major
  Eigen::VectorXd alpha;         ///< M, sf2 * (K^-1 Y)                         eq. (14)
  Eigen::MatrixXd var_factor;    ///< M x M lower triangular F, sf2 L^-1; var = sf2 - |F e|^2   eq. (14)
  /// F's lower triangle in kVarPanel x kVarPanel blocks, the order the SIMD variance kernels
  /// read it (one contiguous stream). Derived from var_factor by GpModel's constructor,
  /// never stored in a model file; a value given here is replaced.
  Eigen::VectorXd var_panels;
  double jitter = 0.0;           ///< diagonal jitter added to make K positive definite
  double log_marginal_likelihood = 0.0;  ///< LML (exact, SoD subset) or VFE bound, raw units
  int num_basis() const { return static_cast<int>(alpha.size()); }
};

/// Model-wide information.
struct GpModelMeta {
  std::vector<std::string> input_names;
  std::vector<std::string> output_names;
  Eigen::VectorXd x_offset;      ///< nx, subtracted before scaling (conditioning only)
  Eigen::VectorXd x_scale;       ///< nx, input normalization divisor (1 when not normalized)
  bool normalized_inputs = false;
  bool normalized_targets = false;
  SparseMethod sparse = SparseMethod::kNone;
  std::int64_t n_train = 0;
};

class GpModel {
 public:
  GpModel() = default;
  /// Checks consistency of every size and value; throws peic::Error.
  GpModel(GpModelMeta meta, std::vector<GpChannel> channels);

  int input_dim() const { return static_cast<int>(meta_.x_offset.size()); }
  int num_outputs() const { return static_cast<int>(channels_.size()); }
  const std::vector<std::string>& input_names() const { return meta_.input_names; }
  const std::vector<std::string>& output_names() const { return meta_.output_names; }
  int num_basis(int channel) const { return channels_[channel].num_basis(); }
  int max_basis() const { return max_basis_; }
  const ChannelHyper& hyper(int channel) const { return channels_[channel].hyper; }
  const GpChannel& channel(int channel) const { return channels_[channel]; }
  const std::vector<GpChannel>& channels() const { return channels_; }
  const Eigen::VectorXd& x_offset() const { return meta_.x_offset; }
  const GpModelMeta& meta() const { return meta_; }
  SparseMethod sparse() const { return meta_.sparse; }
  std::int64_t n_train() const { return meta_.n_train; }
  bool empty() const { return channels_.empty(); }

 private:
  GpModelMeta meta_;
  std::vector<GpChannel> channels_;
  int max_basis_ = 0;
};

/// Preallocated buffers for one query thread (sized for one model).
class GpWorkspace {
 public:
  explicit GpWorkspace(const GpModel& model)
      : dx(model.input_dim()),
        u(model.input_dim()),
        e(model.max_basis()),
        t(padded_basis(model.max_basis())),
        d_fixed(model.max_basis(), model.num_outputs()) {}
  Eigen::VectorXd dx;  ///< x - x_offset
  Eigen::VectorXd u;   ///< sqrt(W)(x - x_offset)
  Eigen::VectorXd e;   ///< exp(-1/2 |u - b_j|^2)
  Eigen::VectorXd t;   ///< scratch, padded_basis(M) entries
  // fix_inputs / mean_free (predict.hpp): queries in which only a few inputs change
  Eigen::MatrixXd d_fixed;      ///< M x channels: |u - b_j|^2 over the fixed inputs
  int free_idx[kMaxInputDim] = {};  ///< the inputs that change
  int num_free = 0;
};

}  // namespace peic::gp
