// Local GP experts: the gated blend and the k-means fit (local.hpp).
#include "peic/gp/local.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "peic/core/error.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/sparse.hpp"

namespace peic::gp {

LocalGpModel::LocalGpModel(Eigen::MatrixXd centers, Eigen::VectorXd gate_scale, std::vector<GpModel> experts,
                           int active)
    : centers_(std::move(centers)), gate_scale_(std::move(gate_scale)), experts_(std::move(experts)), active_(active) {
  const int K = static_cast<int>(experts_.size());
  if (K < 1 || K > kMaxExperts)
    throw Error("local GP: " + std::to_string(K) + " experts, expected 1.." + std::to_string(kMaxExperts));
  const GpModel& e0 = experts_[0];
  const int nx = e0.input_dim();
  for (int k = 0; k < K; ++k) {
    const GpModel& e = experts_[k];
    if (e.empty()) throw Error("local GP: expert " + std::to_string(k) + " is empty");
    if (e.input_names() != e0.input_names() || e.output_names() != e0.output_names())
      throw Error("local GP: expert " + std::to_string(k) + " has other inputs or outputs than expert 0");
  }
  if (centers_.rows() != K || centers_.cols() != nx || !centers_.allFinite())
    throw Error("local GP: the centers must be " + std::to_string(K) + " x " + std::to_string(nx) + " finite numbers");
  if (gate_scale_.size() != nx || !gate_scale_.allFinite() || (gate_scale_.array() < 0).any() ||
      !(gate_scale_.array() > 0).any())
    throw Error("local GP: the gate scale must be " + std::to_string(nx) +
                " finite numbers >= 0, at least one of them > 0");
  if (active_ < 1 || active_ > std::min(K, kMaxActiveExperts))
    throw Error("local GP: " + std::to_string(active_) + " active experts, expected 1.." +
                std::to_string(std::min(K, kMaxActiveExperts)));
}

int LocalGpModel::total_basis(int c) const {
  int s = 0;
  for (const GpModel& e : experts_) s += e.num_basis(c);
  return s;
}

int LocalGpModel::query_basis(int c) const {
  std::vector<int> m;
  for (const GpModel& e : experts_) m.push_back(e.num_basis(c));
  std::sort(m.rbegin(), m.rend());
  return std::accumulate(m.begin(), m.begin() + active_, 0);
}

LocalGpWorkspace::LocalGpWorkspace(const LocalGpModel& model) : mean(model.num_outputs()), var(model.num_outputs()) {
  experts.reserve(model.num_experts());
  for (const GpModel& e : model.experts()) experts.emplace_back(e);
}

void gate(const LocalGpModel& model, const double* x, ExpertGate& ws) noexcept {
  const int K = model.num_experts(), L = model.active_experts(), nx = model.input_dim();
  const Eigen::MatrixXd& C = model.centers();
  const double* G = model.gate_scale().data();
  int n = 0;
  for (int k = 0; k < K; ++k) {
    double d = 0.0;
    for (int i = 0; i < nx; ++i) {
      const double t = G[i] * (x[i] - C(k, i));
      d += t * t;
    }
    if (!(d == d)) d = std::numeric_limits<double>::infinity();  // a NaN input: ranked last, still a weight
    // insertion into the L nearest so far (ties: the lower index first)
    if (n < L || d < ws.dist2[n - 1]) {
      int j = n < L ? n++ : n - 1;
      while (j > 0 && ws.dist2[j - 1] > d) {
        ws.dist2[j] = ws.dist2[j - 1];
        ws.active[j] = ws.active[j - 1];
        --j;
      }
      ws.dist2[j] = d;
      ws.active[j] = k;
    }
  }
  ws.num_active = n;
  // weights relative to the nearest (no underflow far from every center)
  double sum = 0.0;
  for (int j = 0; j < n; ++j) {
    const double r = ws.dist2[j] - ws.dist2[0];
    ws.weight[j] = (r == r && std::isfinite(ws.dist2[0])) ? std::exp(-0.5 * r) : (j == 0 ? 1.0 : 0.0);
    sum += ws.weight[j];
  }
  for (int j = 0; j < n; ++j) ws.weight[j] /= sum;
}

void predict_mean(const LocalGpModel& model, LocalGpWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
                  Eigen::Ref<Eigen::VectorXd> mean) noexcept {
  gate(model, x.data(), ws.gate);
  mean.setZero();
  for (int j = 0; j < ws.gate.num_active; ++j) {
    const int k = ws.gate.active[j];
    predict_mean(model.expert(k), ws.experts[k], x, ws.mean);
    mean += ws.gate.weight[j] * ws.mean;
  }
}

void predict(const LocalGpModel& model, LocalGpWorkspace& ws, const Eigen::Ref<const Eigen::VectorXd>& x,
             Eigen::Ref<Eigen::VectorXd> mean, Eigen::Ref<Eigen::VectorXd> var) noexcept {
  gate(model, x.data(), ws.gate);
  mean.setZero();
  var.setZero();
  for (int j = 0; j < ws.gate.num_active; ++j) {
    const int k = ws.gate.active[j];
    predict(model.expert(k), ws.experts[k], x, ws.mean, ws.var);
    mean += ws.gate.weight[j] * ws.mean;
    var += ws.gate.weight[j] * ws.var;
  }
}

namespace {

double sq_dist_rows(const Eigen::MatrixXd& A, Eigen::Index a, const Eigen::MatrixXd& B, Eigen::Index b) {
  return (A.row(a) - B.row(b)).squaredNorm();
}

/// Lloyd's k-means with k-means++ seeding on the rows of Z; returns the K x nx centers.
Eigen::MatrixXd kmeans(const Eigen::MatrixXd& Z, int K, int iterations, std::uint64_t seed) {
  const Eigen::Index N = Z.rows();
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd C(K, Z.cols());
  Eigen::VectorXd d2 = Eigen::VectorXd::Constant(N, std::numeric_limits<double>::infinity());
  C.row(0) = Z.row(static_cast<Eigen::Index>(rng() % static_cast<std::uint64_t>(N)));
  for (int k = 1; k < K; ++k) {
    for (Eigen::Index r = 0; r < N; ++r) d2[r] = std::min(d2[r], sq_dist_rows(Z, r, C, k - 1));
    const double total = d2.sum();
    Eigen::Index pick = 0;
    if (total > 0) {
      double u = std::uniform_real_distribution<double>(0.0, total)(rng);
      for (pick = 0; pick < N - 1 && u >= d2[pick]; ++pick) u -= d2[pick];
    } else {
      pick = static_cast<Eigen::Index>(rng() % static_cast<std::uint64_t>(N));
    }
    C.row(k) = Z.row(pick);
  }
  std::vector<int> of(N, -1);
  for (int it = 0; it < iterations; ++it) {
    bool changed = false;
    for (Eigen::Index r = 0; r < N; ++r) {
      int best = 0;
      double bd = sq_dist_rows(Z, r, C, 0);
      for (int k = 1; k < K; ++k)
        if (const double d = sq_dist_rows(Z, r, C, k); d < bd) {
          bd = d;
          best = k;
        }
      changed |= of[r] != best;
      of[r] = best;
      d2[r] = bd;
    }
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(K, Z.cols());
    std::vector<int> count(K, 0);
    for (Eigen::Index r = 0; r < N; ++r) {
      sum.row(of[r]) += Z.row(r);
      ++count[of[r]];
    }
    for (int k = 0; k < K; ++k) {
      if (count[k] > 0) {
        C.row(k) = sum.row(k) / count[k];
        continue;
      }
      Eigen::Index far = 0;  // an empty region takes the row farthest from its center
      d2.maxCoeff(&far);
      C.row(k) = Z.row(far);
      d2[far] = 0.0;
      changed = true;
    }
    if (!changed) break;
  }
  return C;
}

}  // namespace

LocalGpModel fit_local(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const LocalFitOptions& o) {
  const Eigen::Index N = X.rows(), nx = X.cols();
  const int K = o.num_experts, L = o.active_experts;
  if (K < 1 || K > kMaxExperts) throw Error("local GP fit: num_experts must be 1.." + std::to_string(kMaxExperts));
  if (L < 1 || L > std::min(K, kMaxActiveExperts))
    throw Error("local GP fit: active_experts must be 1.." + std::to_string(std::min(K, kMaxActiveExperts)));
  if (N < K) throw Error("local GP fit: " + std::to_string(N) + " rows for " + std::to_string(K) + " experts");
  if (Y.rows() != N) throw Error("local GP fit: X has " + std::to_string(N) + " rows, Y has " + std::to_string(Y.rows()));
  if (!X.allFinite() || !Y.allFinite()) throw Error("local GP fit: training data contain NaN or Inf");
  std::vector<bool> gated(nx, o.gate_inputs.empty());
  for (int i : o.gate_inputs) {
    if (i < 0 || i >= nx) throw Error("local GP fit: gate input " + std::to_string(i) + " out of range");
    gated[i] = true;
  }
  const Eigen::VectorXd mu = X.colwise().mean().transpose();
  Eigen::VectorXd s = Eigen::VectorXd::Zero(nx);
  for (Eigen::Index i = 0; i < nx; ++i) {
    const double sd = std::sqrt((X.col(i).array() - mu[i]).square().mean());
    if (gated[i] && sd > 1e-12) s[i] = 1.0 / sd;
  }
  if (!(s.array() > 0).any()) throw Error("local GP fit: no gate input varies over the rows");
  const Eigen::MatrixXd Z = (X.rowwise() - mu.transpose()).array().rowwise() * s.transpose().array();
  const Eigen::MatrixXd Cz = kmeans(Z, K, std::max(1, o.kmeans_iterations), o.seed);

  // each row's L nearest centers: expert k learns the rows it is blended on
  std::vector<std::vector<int>> rows(K);
  double tau2 = 0.0;
  std::vector<std::pair<double, int>> d(K);
  for (Eigen::Index r = 0; r < N; ++r) {
    for (int k = 0; k < K; ++k) d[k] = {sq_dist_rows(Z, r, Cz, k), k};
    std::partial_sort(d.begin(), d.begin() + L, d.end());
    tau2 += d[0].first;
    for (int j = 0; j < L; ++j) rows[d[j].second].push_back(static_cast<int>(r));
  }
  tau2 /= static_cast<double>(N);
  if (!(tau2 > 0)) tau2 = 1.0;

  Eigen::MatrixXd centers(K, nx);
  for (int k = 0; k < K; ++k)
    for (Eigen::Index i = 0; i < nx; ++i) centers(k, i) = s[i] > 0 ? mu[i] + Cz(k, i) / s[i] : mu[i];
  std::vector<GpModel> experts;
  for (int k = 0; k < K; ++k) {
    const Eigen::MatrixXd Xk = select_rows(X, rows[k]);
    Eigen::MatrixXd Yk(static_cast<Eigen::Index>(rows[k].size()), Y.cols());
    for (std::size_t j = 0; j < rows[k].size(); ++j) Yk.row(static_cast<Eigen::Index>(j)) = Y.row(rows[k][j]);
    FitOptions fo = o.expert;
    if (fo.sparse != SparseMethod::kNone) fo.num_basis = std::min<int>(fo.num_basis, static_cast<int>(Xk.rows()));
    fo.seed = o.expert.seed + 104729u * static_cast<std::uint64_t>(k);
    if (fo.log) fo.log("local GP: expert " + std::to_string(k) + " of " + std::to_string(K) + ", " +
                       std::to_string(Xk.rows()) + " rows");
    experts.push_back(fit(Xk, Yk, fo));
  }
  return LocalGpModel(std::move(centers), s / std::sqrt(tau2), std::move(experts), L);
}

}  // namespace peic::gp
