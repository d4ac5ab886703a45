// Numerical robustness of GP training and prediction (hardening issue, part 5):
// degenerate data sets - duplicate inputs, near-collinear inputs, constant
// targets, a single outlier of 1e6, a 1e-12 noise floor (and all-identical
// inputs) - for the exact GP and the sparse (SoD, VFE) GPs, with and without
// normalization; and two data sets training must refuse (a NaN target, fewer
// rows than basis points). Each case states what it expects of each method:
// it trains, and then its hyperparameters are finite, positive and inside
// hyper_box (train.hpp) and its predictions are never NaN/Inf or a negative
// variance; or it refuses with exactly a peic::Error whose message says why.
// A case that should train can therefore not pass by throwing.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <typeinfo>

#include "peic/core/error.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

using namespace peic::gp;

namespace {

struct Data {
  Eigen::MatrixXd X, Y;
};

Eigen::VectorXd smooth(const Eigen::MatrixXd& X) {
  Eigen::VectorXd y(X.rows());
  for (Eigen::Index r = 0; r < X.rows(); ++r) y[r] = std::sin(X(r, 0)) + 0.5 * std::cos(X.row(r).sum());
  return y;
}

Eigen::MatrixXd uniform(int N, int nx, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::MatrixXd X(N, nx);
  for (int r = 0; r < N; ++r)
    for (int i = 0; i < nx; ++i) X(r, i) = u(rng);
  return X;
}

Eigen::VectorXd noise(int N, double sd, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, sd);
  Eigen::VectorXd e(N);
  for (int r = 0; r < N; ++r) e[r] = n(rng);
  return e;
}

// Every input 1..4 times, targets with and without their own noise.
Data duplicate_inputs() {
  const Eigen::MatrixXd base = uniform(30, 2, 1);
  Data d;
  d.X.resize(75, 2);
  for (int r = 0; r < 75; ++r) d.X.row(r) = base.row(r % 30);
  d.Y.resize(75, 2);
  d.Y.col(0) = smooth(d.X);                          // exact repeats
  d.Y.col(1) = smooth(d.X) + noise(75, 0.05, 2);     // noisy repeats
  return d;
}

// Second input = first input + 1e-9 noise: a rank-1 design in 2-D.
Data near_collinear() {
  Data d;
  d.X = uniform(60, 2, 3);
  d.X.col(1) = d.X.col(0) + noise(60, 1e-9, 4);
  d.Y.resize(60, 1);
  d.Y.col(0) = smooth(d.X) + noise(60, 0.01, 5);
  return d;
}

Data constant_targets() {
  Data d;
  d.X = uniform(50, 2, 6);
  d.Y = Eigen::MatrixXd::Constant(50, 2, 3.0);
  d.Y.col(1).setZero();  // all zero as well
  return d;
}

Data single_outlier() {
  Data d;
  d.X = uniform(60, 2, 7);
  d.Y.resize(60, 1);
  d.Y.col(0) = smooth(d.X) + noise(60, 0.01, 8);
  d.Y(17, 0) = 1e6;
  return d;
}

// Noise-free targets up to a 1e-12 floor: the likelihood pushes vartheta^2 to ~0.
Data noise_floor() {
  Data d;
  d.X = uniform(60, 2, 9);
  d.Y.resize(60, 1);
  d.Y.col(0) = smooth(d.X) + noise(60, 1e-12, 10);
  return d;
}

// The extreme of duplicates: every row the same input, noisy targets.
Data identical_inputs() {
  Data d;
  d.X = Eigen::MatrixXd::Constant(40, 2, 0.3);
  d.Y.resize(40, 1);
  d.Y.col(0) = Eigen::VectorXd::Constant(40, 1.0) + noise(40, 0.1, 11);
  return d;
}

// A NaN among the targets: refused before anything is trained.
Data non_finite_target() {
  Data d;
  d.X = uniform(30, 2, 12);
  d.Y.resize(30, 1);
  d.Y.col(0) = smooth(d.X);
  d.Y(4, 0) = std::nan("");
  return d;
}

// 12 rows: the exact GP trains, the sparse ones cannot pick options().num_basis = 20 basis points.
Data fewer_rows_than_basis() {
  Data d;
  d.X = uniform(12, 2, 13);
  d.Y.resize(12, 1);
  d.Y.col(0) = smooth(d.X) + noise(12, 0.01, 14);
  return d;
}

// What fit() is expected to do: train, or throw exactly error_type with a
// message containing message.
struct Outcome {
  bool trains;
  const std::type_info* error_type;
  const char* message;
};
constexpr Outcome kTrains{true, nullptr, nullptr};
constexpr Outcome refuses(const char* message) { return {false, &typeid(peic::Error), message}; }
constexpr Outcome kRefusesNonFinite = refuses("GP fit: training data contain NaN or Inf");
constexpr Outcome kRefusesTooFewRows = refuses("training rows, fewer than the 20 basis points asked for");

struct Case {
  const char* name;
  Data (*make)();
  Outcome none, sod, vfe;  // per method; the same with and without normalization
};
// Established by running every case against the current code (all degenerate
// data sets train with every method, in both tests).
const Case kCases[] = {{"duplicate_inputs", duplicate_inputs, kTrains, kTrains, kTrains},
                       {"near_collinear", near_collinear, kTrains, kTrains, kTrains},
                       {"constant_targets", constant_targets, kTrains, kTrains, kTrains},
                       {"single_outlier", single_outlier, kTrains, kTrains, kTrains},
                       {"noise_floor", noise_floor, kTrains, kTrains, kTrains},
                       {"identical_inputs", identical_inputs, kTrains, kTrains, kTrains},
                       {"non_finite_target", non_finite_target, kRefusesNonFinite, kRefusesNonFinite,
                        kRefusesNonFinite},
                       {"fewer_rows_than_basis", fewer_rows_than_basis, kTrains, kRefusesTooFewRows,
                        kRefusesTooFewRows}};

struct Param {
  Case data;
  SparseMethod method;
  bool normalize;
  const Outcome& expected() const {
    return method == SparseMethod::kNone ? data.none : method == SparseMethod::kSoD ? data.sod : data.vfe;
  }
};

std::string param_name(const ::testing::TestParamInfo<Param>& p) {
  return std::string(p.param.data.name) + "_" + to_string(p.param.method) + (p.param.normalize ? "_normalized" : "_raw");
}

// gtest prints a parameter in the test's description (and ctest's name): its name, not its bytes.
void PrintTo(const Param& p, std::ostream* os) { *os << param_name(::testing::TestParamInfo<Param>(p, 0)); }

std::vector<Param> all_params() {
  std::vector<Param> out;
  for (const Case& c : kCases)
    for (SparseMethod m : {SparseMethod::kNone, SparseMethod::kSoD, SparseMethod::kVfe})
      for (bool n : {false, true}) out.push_back({c, m, n});
  return out;
}

void expect_sane_hyper(const GpModel& model) {
  for (int c = 0; c < model.num_outputs(); ++c) {
    const ChannelHyper& h = model.hyper(c);
    SCOPED_TRACE("channel " + std::to_string(c));
    EXPECT_TRUE(h.lengthscales.allFinite());
    EXPECT_TRUE((h.lengthscales.array() > 0).all());
    EXPECT_TRUE(std::isfinite(h.signal_var) && h.signal_var > 0) << h.signal_var;
    EXPECT_TRUE(std::isfinite(h.noise_var) && h.noise_var > 0) << h.noise_var;
    EXPECT_TRUE(model.channel(c).alpha.allFinite());
    EXPECT_TRUE(model.channel(c).var_factor.allFinite());
    EXPECT_TRUE(std::isfinite(model.channel(c).jitter) && model.channel(c).jitter >= 0);
  }
}

// At the training inputs, between them, far away and at the origin.
void expect_sane_predictions(const GpModel& model, const Eigen::MatrixXd& X) {
  Eigen::MatrixXd Q(X.rows() + 4, X.cols());
  Q.topRows(X.rows()) = X;
  Q.row(X.rows()).setZero();
  Q.row(X.rows() + 1) = 0.5 * (X.row(0) + X.row(1));
  Q.row(X.rows() + 2).setConstant(1e3);
  Q.row(X.rows() + 3).setConstant(-1e8);
  GpWorkspace ws(model);
  Eigen::VectorXd mean(model.num_outputs()), var(model.num_outputs());
  for (Eigen::Index r = 0; r < Q.rows(); ++r) {
    predict(model, ws, Q.row(r).transpose(), mean, var);
    for (int c = 0; c < model.num_outputs(); ++c) {
      ASSERT_TRUE(std::isfinite(mean[c])) << "query " << r << " channel " << c;
      ASSERT_TRUE(std::isfinite(var[c]) && var[c] >= 0.0) << "query " << r << " channel " << c << ": " << var[c];
      ASSERT_LE(var[c], model.hyper(c).signal_var * (1.0 + 1e-9));  // never above the prior variance
      double m1 = 0, v1 = 0;
      predict_channel(model, ws, c, Q.row(r).transpose(), m1, v1);
      ASSERT_TRUE(std::isfinite(m1) && std::isfinite(v1) && v1 >= 0.0);
    }
  }
}

// Trained hyperparameters are inside hyper_box (train.hpp), which training
// keeps in the normalized units it optimizes in: lengthscales / x_scale in
// [e^-40, e^40]; sf2 and vartheta^2 in [kMinVarRatio, kMaxVarRatio] times
// the mean square of the (normalized) targets, which in raw units is that of
// the centered (normalize_targets) or raw targets, 1 when those are all zero.
// SoD sets its box from the basis points' targets only: there, the upper bound
// with the largest squared target. A 1e6 outlier, constant or noise-free
// targets do not run them off to 1e20 or 1e-18.
void expect_hyper_within_box(const GpModel& model, const Data& d, const Param& p) {
  const double rel = 1e-9;  // exp/log round trips and the change of units
  const Eigen::VectorXd& xs = model.meta().x_scale;
  for (int c = 0; c < model.num_outputs(); ++c) {
    SCOPED_TRACE("channel " + std::to_string(c));
    const ChannelHyper& h = model.hyper(c);
    for (Eigen::Index i = 0; i < h.lengthscales.size(); ++i) {
      const double l = h.lengthscales[i] / xs[i];
      EXPECT_GE(l, std::exp(-40.0) * (1 - rel)) << "input " << i;
      EXPECT_LE(l, std::exp(40.0) * (1 + rel)) << "input " << i;
    }
    const Eigen::VectorXd y = d.Y.col(c);
    const Eigen::ArrayXd centered = y.array() - (p.normalize ? y.mean() : 0.0);
    double largest = centered.square().maxCoeff(), mean_sq = centered.square().mean();
    if (!(mean_sq > 1e-300)) largest = mean_sq = 1.0;  // all-zero (centered) targets: unit scale
    if (p.method == SparseMethod::kSoD) {
      const double hi = kMaxVarRatio * largest * (1 + rel);
      EXPECT_LE(h.signal_var, hi);
      EXPECT_LE(h.noise_var, hi);
    } else {
      const double lo = kMinVarRatio * mean_sq * (1 - rel), hi = kMaxVarRatio * mean_sq * (1 + rel);
      EXPECT_GE(h.signal_var, lo);
      EXPECT_LE(h.signal_var, hi);
      EXPECT_GE(h.noise_var, lo);
      EXPECT_LE(h.noise_var, hi);
    }
  }
}

// Runs fit and holds the result to the case's expected outcome; on success,
// check(model) tests the model further.
template <class Check>
void expect_outcome(const Data& d, const FitOptions& o, const Outcome& expected, Check check) {
  try {
    const GpModel model = fit(d.X, d.Y, o);
    if (!expected.trains) {
      ADD_FAILURE() << "trained, but should have refused with " << expected.message;
      return;
    }
    check(model);
  } catch (const peic::Error& e) {
    if (expected.trains) {
      ADD_FAILURE() << "refused (" << typeid(e).name() << "), but should have trained: " << e.what();
      return;
    }
    EXPECT_TRUE(typeid(e) == *expected.error_type)
        << "threw " << typeid(e).name() << ", expected " << expected.error_type->name() << ": " << e.what();
    EXPECT_NE(std::string(e.what()).find(expected.message), std::string::npos)
        << "message '" << e.what() << "' does not contain '" << expected.message << "'";
    ::testing::Test::RecordProperty("refused", e.what());
  }
}

FitOptions options(const Param& p) {
  FitOptions o;
  o.sparse = p.method;
  o.num_basis = 20;
  o.restarts = 2;
  o.max_iterations = 60;
  o.vfe_max_iterations = 30;
  o.normalize_inputs = o.normalize_targets = p.normalize;
  return o;
}

class GpRobustness : public ::testing::TestWithParam<Param> {};

TEST_P(GpRobustness, TrainsSanelyOrRefusesAsExpected) {
  const Param& p = GetParam();
  const Data d = p.data.make();
  expect_outcome(d, options(p), p.expected(), [&](const GpModel& model) {
    for (int c = 0; c < model.num_outputs(); ++c)
      std::printf("channel %d: M %d, sf2 %.3g, noise %.3g, jitter %.3g, min lengthscale %.3g, max %.3g\n", c,
                  model.num_basis(c), model.hyper(c).signal_var, model.hyper(c).noise_var, model.channel(c).jitter,
                  model.hyper(c).lengthscales.minCoeff(), model.hyper(c).lengthscales.maxCoeff());
    expect_sane_hyper(model);
    expect_hyper_within_box(model, d, p);
    expect_sane_predictions(model, d.X);
    if (std::string(p.data.name) == "constant_targets") {  // the constant is what it learns
      GpWorkspace ws(model);
      Eigen::VectorXd mean(model.num_outputs()), var(model.num_outputs());
      for (Eigen::Index r = 0; r < d.X.rows(); ++r) {
        predict(model, ws, d.X.row(r).transpose(), mean, var);
        for (int c = 0; c < model.num_outputs(); ++c) ASSERT_NEAR(mean[c], d.Y(r, c), 1e-3) << "row " << r;
      }
    }
  });
}

// The same data with given (not optimized) hyperparameters at the extremes:
// a 1e-12 noise variance, and a signal variance tiny against the targets. The
// expected outcome is the case's (the refusals do not depend on optimizing);
// a model keeps the hyperparameters it was given.
TEST_P(GpRobustness, FixedExtremeHyperparameters) {
  const Param& p = GetParam();
  const Data d = p.data.make();
  for (double noise_var : {1e-12, 1e-30}) {
    FitOptions o = options(p);
    o.optimize = false;
    ChannelHyper h;
    h.lengthscales = Eigen::VectorXd::Constant(d.X.cols(), 0.7);
    h.signal_var = 1.0;
    h.noise_var = noise_var;
    o.initial_hyper.assign(static_cast<std::size_t>(d.Y.cols()), h);
    SCOPED_TRACE("noise_var " + std::to_string(noise_var));
    expect_outcome(d, o, p.expected(), [&](const GpModel& model) {
      expect_sane_hyper(model);
      for (int c = 0; c < model.num_outputs(); ++c) {
        EXPECT_TRUE(model.hyper(c).lengthscales.isApprox(h.lengthscales, 1e-12)) << "channel " << c;
        EXPECT_NEAR(model.hyper(c).signal_var, 1.0, 1e-12) << "channel " << c;
        EXPECT_NEAR(model.hyper(c).noise_var / noise_var, 1.0, 1e-12) << "channel " << c;
      }
      expect_sane_predictions(model, d.X);
    });
  }
}

INSTANTIATE_TEST_SUITE_P(Degenerate, GpRobustness, ::testing::ValuesIn(all_params()), param_name);

}  // namespace
