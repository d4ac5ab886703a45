// Training: hyperparameters (W, sigma_f, vartheta^2) of each channel by
// maximizing the log marginal likelihood of Section III-A (or the VFE bound),
// analytic gradients, Ceres GradientProblem + L-BFGS in log space, restarts.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "peic/gp/gp_model.hpp"

namespace peic::gp {

struct FitOptions {
  SparseMethod sparse = SparseMethod::kNone;
  int num_basis = 256;            ///< M for sod / vfe
  int restarts = 3;               ///< optimizer starts per channel (first one heuristic, others random)
  bool optimize = true;           ///< false: use initial_hyper as given (it must then be set)
  /// Per channel, raw units; empty: heuristic start. With optimize, the first start.
  std::vector<ChannelHyper> initial_hyper;
  bool normalize_inputs = false;  ///< optimize in x / std(x) units (reported back in raw units)
  bool normalize_targets = false; ///< prior mean = mean(y), optimize in y / std(y) units
  std::uint64_t seed = 1;
  int max_iterations = 300;       ///< L-BFGS iterations per start
  /// sod / vfe: hyperparameters are first trained as an exact GP on a random subset of this size
  int hyperopt_subset = 512;
  int vfe_max_iterations = 60;    ///< L-BFGS iterations on the full VFE bound
  /// vfe: the inducing inputs (M x nx, raw input units), e.g. fitted by another tool; M is
  /// their row count (num_basis unused). Empty: num_basis points chosen from the data
  /// (greedy variance selection).
  Eigen::MatrixXd inducing;
  std::vector<std::string> input_names;   ///< default x0, x1, ...
  std::vector<std::string> output_names;  ///< default y0, y1, ...
  std::function<void(const std::string&)> log;  ///< progress messages (optional)
};

/// Fit one model to rows X (N x nx) and targets Y (N x ny), each column of Y a channel.
/// Throws peic::Error on bad sizes or non-finite data.
GpModel fit(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const FitOptions& options);

/// p = [log l_1 .. log l_nx, log sf2, log vartheta^2]
Eigen::VectorXd pack_log_params(const ChannelHyper& h);
ChannelHyper unpack_log_params(const Eigen::VectorXd& p);

/// The box training keeps p in (log space), from the targets' scale s2 = mean(y^2)
/// (1 when y is all zero): sf2 and vartheta^2 in [1e-12 s2, 1e4 s2], lengthscales
/// in [e^-40, e^40]. It keeps degenerate data sets (constant targets, a 1e6
/// outlier, noise-free targets) at finite, bounded hyperparameters.
struct HyperBox {
  Eigen::VectorXd lo, hi;
  bool contains(const Eigen::VectorXd& p) const { return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all(); }
  Eigen::VectorXd clamp(const Eigen::VectorXd& p) const { return p.cwiseMax(lo).cwiseMin(hi); }
};
HyperBox hyper_box(Eigen::Index num_inputs, const Eigen::VectorXd& y);
inline constexpr double kMinVarRatio = 1e-12;  ///< sf2, vartheta^2 >= kMinVarRatio * mean(y^2)
inline constexpr double kMaxVarRatio = 1e4;    ///< sf2, vartheta^2 <= kMaxVarRatio * mean(y^2)

/// Maximize the exact LML over p from each start (L-BFGS, inside hyper_box(y));
/// returns the best hyper, its LML in *lml.
ChannelHyper optimize_exact_hyper(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                  const std::vector<ChannelHyper>& starts, int max_iterations, double* lml);
/// Maximize the VFE bound over p with Z fixed, from one start.
ChannelHyper optimize_vfe_hyper(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::MatrixXd& Z,
                                const ChannelHyper& start, int max_iterations, double* bound);

/// Heuristic start (l_i = std of column i, sf2 = mean y^2, vartheta^2 = sf2 / 100) and
/// restarts-1 random perturbations of it (deterministic in seed).
std::vector<ChannelHyper> start_points(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, int restarts,
                                       std::uint64_t seed);

}  // namespace peic::gp
