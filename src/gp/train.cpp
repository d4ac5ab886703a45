// Hyperparameter training (Section III-A): maximize the LML (or the VFE bound)
// with analytic gradients, Ceres GradientProblem + L-BFGS, log-space parameters.
#include "peic/gp/train.hpp"

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>

#include "peic/core/error.hpp"
#include "peic/gp/exact.hpp"
#include "peic/gp/sparse.hpp"

namespace peic::gp {

Eigen::VectorXd pack_log_params(const ChannelHyper& h) {
  const Eigen::Index nx = h.lengthscales.size();
  Eigen::VectorXd p(nx + 2);
  p.head(nx) = h.lengthscales.array().log();
  p[nx] = std::log(h.signal_var);
  p[nx + 1] = std::log(h.noise_var);
  return p;
}

ChannelHyper unpack_log_params(const Eigen::VectorXd& p) {
  const Eigen::Index nx = p.size() - 2;
  ChannelHyper h;
  h.lengthscales = p.head(nx).array().exp();
  h.signal_var = std::exp(p[nx]);
  h.noise_var = std::exp(p[nx + 1]);
  return h;
}

HyperBox hyper_box(Eigen::Index nx, const Eigen::VectorXd& y) {
  double s2 = y.size() ? y.squaredNorm() / static_cast<double>(y.size()) : 1.0;
  if (!(s2 > 1e-300) || !std::isfinite(s2)) s2 = 1.0;
  HyperBox b;
  b.lo = Eigen::VectorXd::Constant(nx + 2, -40.0);
  b.hi = Eigen::VectorXd::Constant(nx + 2, 40.0);
  for (Eigen::Index i = nx; i < nx + 2; ++i) {
    b.lo[i] = std::log(kMinVarRatio * s2);
    b.hi[i] = std::log(kMaxVarRatio * s2);
  }
  return b;
}

namespace {

/// -objective / n as a Ceres first-order function of p.
class NegObjective final : public ceres::FirstOrderFunction {
 public:
  using Fn = std::function<double(const ChannelHyper&, Eigen::VectorXd*)>;
  NegObjective(Fn fn, HyperBox box, double scale)
      : fn_(std::move(fn)), box_(std::move(box)), n_(static_cast<int>(box_.lo.size())), scale_(scale) {}
  bool Evaluate(const double* parameters, double* cost, double* gradient) const override {
    const Eigen::Map<const Eigen::VectorXd> p(parameters, n_);
    if (!p.allFinite() || !box_.contains(p)) return false;  // the line search backs off
    try {
      Eigen::VectorXd g;
      const double f = fn_(unpack_log_params(p), gradient ? &g : nullptr);
      if (!std::isfinite(f) || (gradient && !g.allFinite())) return false;
      *cost = -f * scale_;
      if (gradient) Eigen::Map<Eigen::VectorXd>(gradient, n_) = -scale_ * g;
      return true;
    } catch (const std::exception&) {
      return false;
    }
  }
  int NumParameters() const override { return n_; }

 private:
  Fn fn_;
  HyperBox box_;
  int n_;
  double scale_;
};

/// L-BFGS from p0; returns the final p and objective in *f (NaN-free: -inf on failure).
Eigen::VectorXd run_lbfgs(const NegObjective::Fn& fn, const HyperBox& box, const Eigen::VectorXd& p_start,
                          double n_points, int max_iterations, double* f, std::string* why = nullptr) {
  const Eigen::VectorXd p0 = box.clamp(p_start);
  Eigen::VectorXd p = p0;
  const double scale = 1.0 / std::max(1.0, n_points);
  ceres::GradientProblem problem(new NegObjective(fn, box, scale));
  ceres::GradientProblemSolver::Options opts;
  opts.line_search_direction_type = ceres::LBFGS;
  opts.max_num_iterations = max_iterations;
  opts.function_tolerance = 1e-12;
  opts.gradient_tolerance = 1e-10;
  opts.parameter_tolerance = 1e-12;
  opts.logging_type = ceres::SILENT;
  opts.minimizer_progress_to_stdout = false;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(opts, problem, p.data(), &summary);
  double val = -std::numeric_limits<double>::infinity();
  try {
    val = fn(unpack_log_params(p), nullptr);
  } catch (const std::exception&) {
  }
  if (!std::isfinite(val) || !p.allFinite()) {
    p = p0;
    try {
      val = fn(unpack_log_params(p), nullptr);
    } catch (const std::exception& e) {
      if (why) *why = e.what();
      val = -std::numeric_limits<double>::infinity();
    }
  }
  *f = std::isfinite(val) ? val : -std::numeric_limits<double>::infinity();
  return p;
}

double stddev(const Eigen::VectorXd& v) {
  if (v.size() < 2) return 0.0;
  return std::sqrt((v.array() - v.mean()).square().sum() / static_cast<double>(v.size() - 1));
}

ChannelHyper to_normalized(const ChannelHyper& raw, const Eigen::VectorXd& xs, double ys) {
  ChannelHyper h;
  h.lengthscales = raw.lengthscales.cwiseQuotient(xs);
  h.signal_var = raw.signal_var / (ys * ys);
  h.noise_var = raw.noise_var / (ys * ys);
  return h;
}

std::vector<ChannelHyper> perturbed(const ChannelHyper& base, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<ChannelHyper> out;
  for (int r = 0; r < count; ++r) {
    ChannelHyper h = base;
    for (Eigen::Index i = 0; i < h.lengthscales.size(); ++i) h.lengthscales[i] *= std::exp(1.5 * u(rng));
    h.signal_var *= std::exp(u(rng));
    h.noise_var = h.signal_var * std::exp(-5.0 + 4.0 * u(rng));
    out.push_back(h);
  }
  return out;
}

}  // namespace

std::vector<ChannelHyper> start_points(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, int restarts,
                                       std::uint64_t seed) {
  ChannelHyper h;
  h.lengthscales.resize(X.cols());
  for (Eigen::Index i = 0; i < X.cols(); ++i) {
    const double s = stddev(X.col(i));
    h.lengthscales[i] = (s > 1e-12) ? s : 1.0;
  }
  const double m2 = y.size() ? y.squaredNorm() / static_cast<double>(y.size()) : 1.0;
  h.signal_var = (m2 > 1e-300) ? m2 : 1.0;
  h.noise_var = h.signal_var / 100.0;
  std::vector<ChannelHyper> starts{h};
  const auto more = perturbed(h, std::max(0, restarts - 1), seed);
  starts.insert(starts.end(), more.begin(), more.end());
  return starts;
}

ChannelHyper optimize_exact_hyper(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                  const std::vector<ChannelHyper>& starts, int max_iterations, double* lml) {
  NegObjective::Fn fn = [&](const ChannelHyper& h, Eigen::VectorXd* g) {
    return exact_log_marginal_likelihood(X, y, h, g, nullptr);
  };
  const HyperBox box = hyper_box(X.cols(), y);
  double best = -std::numeric_limits<double>::infinity();
  Eigen::VectorXd best_p;
  for (const ChannelHyper& s : starts) {
    double f = 0;
    const Eigen::VectorXd p = run_lbfgs(fn, box, pack_log_params(s), static_cast<double>(X.rows()), max_iterations, &f);
    if (best_p.size() == 0 || f > best) {
      best = f;
      best_p = p;
    }
  }
  if (!std::isfinite(best)) throw Error("GP training: the log marginal likelihood could not be evaluated at any start");
  if (lml) *lml = best;
  return unpack_log_params(best_p);
}

ChannelHyper optimize_vfe_hyper(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::MatrixXd& Z,
                                const ChannelHyper& start, int max_iterations, double* bound) {
  NegObjective::Fn fn = [&](const ChannelHyper& h, Eigen::VectorXd* g) { return vfe_bound(X, y, Z, h, g, nullptr); };
  double f = 0;
  std::string why;
  const Eigen::VectorXd p =
      run_lbfgs(fn, hyper_box(X.cols(), y), pack_log_params(start), static_cast<double>(X.rows()), max_iterations, &f, &why);
  if (!std::isfinite(f)) throw Error("GP training: the VFE bound could not be evaluated (" + why + ")");
  if (bound) *bound = f;
  return unpack_log_params(p);
}

GpModel fit(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const FitOptions& opt) {
  const Eigen::Index N = X.rows(), nx = X.cols(), ny = Y.cols();
  if (N < 1) throw Error("GP fit: no training data");
  if (Y.rows() != N) throw Error("GP fit: X has " + std::to_string(N) + " rows, Y has " + std::to_string(Y.rows()));
  if (nx < 1 || nx > kMaxInputDim) throw Error("GP fit: input dimension must be 1.." + std::to_string(kMaxInputDim));
  if (ny < 1) throw Error("GP fit: no output");
  if (!X.allFinite() || !Y.allFinite()) throw Error("GP fit: training data contain NaN or Inf");
  const bool sparse = opt.sparse != SparseMethod::kNone;
  if (opt.inducing.size() > 0) {
    if (opt.sparse != SparseMethod::kVfe) throw Error("GP fit: inducing inputs are for the vfe sparse GP");
    if (opt.inducing.cols() != nx)
      throw Error("GP fit: inducing inputs have " + std::to_string(opt.inducing.cols()) + " columns, the data " +
                  std::to_string(nx) + " inputs");
    if (!opt.inducing.allFinite()) throw Error("GP fit: inducing inputs contain NaN or Inf");
  }
  if (sparse && opt.num_basis < 1) throw Error("GP fit: number of basis points must be >= 1");
  if (sparse && opt.inducing.size() == 0 && N < opt.num_basis)
    throw Error("GP fit: " + std::to_string(N) + " training rows, fewer than the " + std::to_string(opt.num_basis) +
                " basis points asked for");
  if (!opt.optimize && static_cast<Eigen::Index>(opt.initial_hyper.size()) != ny)
    throw Error("GP fit: without optimization, hyperparameters must be given for every output");
  if (!opt.initial_hyper.empty() && static_cast<Eigen::Index>(opt.initial_hyper.size()) != ny)
    throw Error("GP fit: " + std::to_string(opt.initial_hyper.size()) + " hyperparameter sets for " +
                std::to_string(ny) + " outputs");
  for (const ChannelHyper& h : opt.initial_hyper) {
    if (h.lengthscales.size() != nx) throw Error("GP fit: lengthscales must have one entry per input");
    if (!(h.lengthscales.array() > 0).all() || !h.lengthscales.allFinite() || !(h.signal_var > 0) ||
        !(h.noise_var > 0) || !std::isfinite(h.signal_var) || !std::isfinite(h.noise_var))
      throw Error("GP fit: hyperparameters must be finite and > 0");
  }
  auto log = [&](const std::string& s) {
    if (opt.log) opt.log(s);
  };

  GpModelMeta meta;
  for (Eigen::Index i = 0; i < nx; ++i)
    meta.input_names.push_back(static_cast<Eigen::Index>(opt.input_names.size()) == nx ? opt.input_names[i]
                                                                                    : "x" + std::to_string(i));
  for (Eigen::Index c = 0; c < ny; ++c)
    meta.output_names.push_back(static_cast<Eigen::Index>(opt.output_names.size()) == ny ? opt.output_names[c]
                                                                                     : "y" + std::to_string(c));
  meta.x_offset = X.colwise().mean().transpose();
  meta.x_scale = Eigen::VectorXd::Ones(nx);
  if (opt.normalize_inputs)
    for (Eigen::Index i = 0; i < nx; ++i) {
      const double s = stddev(X.col(i));
      meta.x_scale[i] = (s > 1e-12) ? s : 1.0;
    }
  meta.normalized_inputs = opt.normalize_inputs;
  meta.normalized_targets = opt.normalize_targets;
  meta.sparse = opt.sparse;
  meta.n_train = N;
  // Normalized (or only centered) inputs; hyperparameters are optimized in these units.
  const Eigen::MatrixXd Xn = (X.rowwise() - meta.x_offset.transpose()).array().rowwise() /
                             meta.x_scale.transpose().array();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(nx);

  std::vector<GpChannel> channels;
  for (Eigen::Index c = 0; c < ny; ++c) {
    const Eigen::VectorXd y = Y.col(c);
    const double m0 = opt.normalize_targets ? y.mean() : 0.0;
    double ys = opt.normalize_targets ? stddev(y) : 1.0;
    if (!(ys > 1e-300)) ys = 1.0;
    const Eigen::VectorXd yn = (y.array() - m0) / ys;
    const std::uint64_t seed = opt.seed + 7919u * static_cast<std::uint64_t>(c);
    std::vector<ChannelHyper> starts;
    if (!opt.initial_hyper.empty()) {
      starts.push_back(to_normalized(opt.initial_hyper[c], meta.x_scale, ys));
      const auto more = perturbed(starts[0], std::max(0, opt.restarts - 1), seed);
      starts.insert(starts.end(), more.begin(), more.end());
    }
    const std::string& name = meta.output_names[c];
    GpChannel ch;
    double n_lik = static_cast<double>(N);
    if (!sparse) {
      if (starts.empty()) starts = start_points(Xn, yn, opt.restarts, seed);
      ChannelHyper h = starts[0];
      if (opt.optimize) h = optimize_exact_hyper(Xn, yn, starts, opt.max_iterations, nullptr);
      ch = build_exact_channel(Xn, yn, h, zero);
    } else {
      const int M = opt.num_basis;
      ChannelHyper h0 = starts.empty() ? ChannelHyper{} : starts[0];
      if (opt.optimize) {
        // First hyperparameters from an exact GP on a random subset.
        std::vector<int> perm(N);
        std::iota(perm.begin(), perm.end(), 0);
        std::mt19937_64 rng(seed);
        std::shuffle(perm.begin(), perm.end(), rng);
        perm.resize(std::min<Eigen::Index>(N, std::max(opt.hyperopt_subset, 2)));
        const Eigen::MatrixXd Xs = select_rows(Xn, perm);
        const Eigen::VectorXd ysub = select_rows(yn, perm);
        if (starts.empty()) starts = start_points(Xs, ysub, opt.restarts, seed);
        double lml = 0;
        h0 = optimize_exact_hyper(Xs, ysub, starts, opt.max_iterations, &lml);
        std::ostringstream os;
        os << "channel " << name << ": subset (" << Xs.rows() << " points) LML " << lml;
        log(os.str());
      }
      const bool given_z = opt.inducing.size() > 0;
      const std::vector<int> idx = given_z ? std::vector<int>{} : greedy_variance_selection(Xn, h0, M);
      const Eigen::MatrixXd Z =
          given_z ? Eigen::MatrixXd((opt.inducing.rowwise() - meta.x_offset.transpose()).array().rowwise() /
                                    meta.x_scale.transpose().array())
                  : select_rows(Xn, idx);
      if (opt.sparse == SparseMethod::kSoD) {
        const Eigen::VectorXd yz = select_rows(yn, idx);
        ChannelHyper h = h0;
        if (opt.optimize) h = optimize_exact_hyper(Z, yz, {h0}, opt.max_iterations, nullptr);
        ch = build_exact_channel(Z, yz, h, zero);
        n_lik = static_cast<double>(Z.rows());
      } else {
        ChannelHyper h = h0;
        if (opt.optimize) h = optimize_vfe_hyper(Xn, yn, Z, h0, opt.vfe_max_iterations, nullptr);
        ch = build_vfe_channel(Xn, yn, Z, h, zero);
      }
      std::ostringstream os;
      os << "channel " << name << ": " << to_string(opt.sparse) << " with " << Z.rows()
         << (given_z ? " given inducing points, " : " basis points, ")
         << (opt.sparse == SparseMethod::kVfe ? "bound " : "LML ") << ch.log_marginal_likelihood;
      log(os.str());
    }
    // Back to raw units: basis rows sqrt(W_n) (x - off) / xs = sqrt(W_raw) (x - off) are unchanged.
    ch.name = name;
    ch.hyper.lengthscales = ch.hyper.lengthscales.cwiseProduct(meta.x_scale);
    ch.hyper.signal_var *= ys * ys;
    ch.hyper.noise_var *= ys * ys;
    ch.sqrt_w = ch.sqrt_w.cwiseQuotient(meta.x_scale);
    ch.alpha *= ys;
    ch.var_factor *= ys;
    ch.jitter *= ys * ys;
    ch.prior_mean = m0;
    ch.log_marginal_likelihood -= n_lik * std::log(ys);
    channels.push_back(std::move(ch));
  }
  return GpModel(std::move(meta), std::move(channels));
}

}  // namespace peic::gp
