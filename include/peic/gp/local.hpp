// Local GP experts: the paper's "distributed GP agents" (Sec. VI, "a large size of training
// data can be used with distributed GP agents"). K sparse GPs, each trained on one region of
// the input space, blended by a distance gate; a query evaluates only the L experts whose
// centers are nearest, so its cost is L experts' whatever K and the data are:
//   S   = the L experts with the smallest |G (x - c_k)|,  G = diag(gate_scale)
//   g_k = exp(-1/2 |G (x - c_k)|^2) / sum_{l in S} exp(-1/2 |G (x - c_l)|^2),   k in S
//   mean(x) = sum_{k in S} g_k mean_k(x),   var(x) = sum_{k in S} g_k var_k(x)   (eq. (14) each)
// G is zero on the inputs the gate ignores. The blend is smooth inside a region of fixed S;
// where S changes (the L-th and (L+1)-th nearest swap) it steps by g_L (mean_L - mean_L+1),
// small where the dropped expert's weight is small or the neighbours agree (they share the
// data there, fit_local below).
//
// LocalGpModel is immutable (like GpModel), LocalGpWorkspace holds one query thread's buffers;
// the queries are allocation-free and noexcept.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "peic/gp/gp_model.hpp"
#include "peic/gp/train.hpp"

namespace peic::gp {

/// Most experts a model may have, and most blended per query.
inline constexpr int kMaxExperts = 1024;
inline constexpr int kMaxActiveExperts = 8;

class LocalGpModel {
 public:
  LocalGpModel() = default;
  /// centers: K x nx, raw input units; gate_scale: nx entries, finite, >= 0, one at least > 0;
  /// experts: K models with the same input and output names; 1 <= active <= min(K,
  /// kMaxActiveExperts). Throws peic::Error naming what is wrong.
  LocalGpModel(Eigen::MatrixXd centers, Eigen::VectorXd gate_scale, std::vector<GpModel> experts, int active);

  int num_experts() const { return static_cast<int>(experts_.size()); }
  int active_experts() const { return active_; }
  int input_dim() const { return experts_.empty() ? 0 : experts_[0].input_dim(); }
  int num_outputs() const { return experts_.empty() ? 0 : experts_[0].num_outputs(); }
  const std::vector<std::string>& input_names() const { return experts_.at(0).input_names(); }
  const std::vector<std::string>& output_names() const { return experts_.at(0).output_names(); }
  const GpModel& expert(int k) const { return experts_[k]; }
  const std::vector<GpModel>& experts() const { return experts_; }
  const Eigen::MatrixXd& centers() const { return centers_; }
  const Eigen::VectorXd& gate_scale() const { return gate_scale_; }
  /// Basis points of channel c summed over the experts (what the model stores) ...
  int total_basis(int c) const;
  /// ... and the most a query touches: the L largest experts' (what a query costs).
  int query_basis(int c) const;
  bool empty() const { return experts_.empty(); }

 private:
  Eigen::MatrixXd centers_;
  Eigen::VectorXd gate_scale_;
  std::vector<GpModel> experts_;
  int active_ = 0;
};

/// The gate at one input: the L nearest experts, nearest first, and their weights.
struct ExpertGate {
  int active[kMaxActiveExperts] = {};
  double weight[kMaxActiveExperts] = {};  ///< g_k, sum 1
  double dist2[kMaxActiveExperts] = {};   ///< |G (x - c_k)|^2
  int num_active = 0;
};

/// The gate at x (input_dim entries). A NaN distance ranks last.
void gate(const LocalGpModel& model, const double* x, ExpertGate& out) noexcept;

/// Preallocated buffers for one query thread (sized for one model).
class LocalGpWorkspace {
 public:
  explicit LocalGpWorkspace(const LocalGpModel& model);
  std::vector<GpWorkspace> experts;  ///< one per expert
  Eigen::VectorXd mean, var;         ///< one expert's query (num_outputs)
  ExpertGate gate;                   ///< the last query's
};

/// Blended mean of every channel at x into mean (num_outputs). eq. (14) per expert
void predict_mean(const LocalGpModel& model, LocalGpWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
                  Eigen::Ref<Eigen::VectorXd> mean) noexcept;

/// Blended mean and latent variance (>= 0, no vartheta^2) of every channel. eq. (14) per expert
void predict(const LocalGpModel& model, LocalGpWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
             Eigen::Ref<Eigen::VectorXd> mean, Eigen::Ref<Eigen::VectorXd> var) noexcept;

struct LocalFitOptions {
  int num_experts = 4;            ///< K
  int active_experts = 2;         ///< L, experts blended per query (1..kMaxActiveExperts)
  /// Inputs the gate sees (empty: all); each scaled by 1 / its standard deviation over the rows.
  std::vector<int> gate_inputs;
  int kmeans_iterations = 100;    ///< Lloyd iterations at most
  std::uint64_t seed = 1;         ///< k-means++ seeding
  /// Each expert's fit (sparse method, num_basis = M per expert, hyperparameters: with
  /// optimize = false and initial_hyper set, every expert shares them). An expert with fewer
  /// rows than num_basis gets one basis point per row.
  FitOptions expert;
};

/// Fits K experts to rows X (N x nx), targets Y (N x ny). Regions: k-means on the gate's
/// scaled inputs; the gate's width is the RMS distance of the rows to their nearest center
/// (gate_scale = 1 / (std_i * that)); expert k is fit on the rows whose L nearest centers include
/// k. Deterministic in seed. Throws peic::Error on bad options or data (as gp::fit).
LocalGpModel fit_local(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const LocalFitOptions& options);

}  // namespace peic::gp
