// Helpers shared by the GP tests.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "peic/gp/gp_model.hpp"

namespace peic::gp::testing {

inline std::string data_dir() { return std::string(PEIC_SOURCE_DIR) + "/test/data/gp/"; }

/// Smooth 2-output test function of x (nx >= 2) with noise.
inline void make_data(int N, int nx, unsigned seed, Eigen::MatrixXd& X, Eigen::MatrixXd& Y, double noise = 0.05) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::normal_distribution<double> n(0.0, noise);
  X.resize(N, nx);
  Y.resize(N, 2);
  for (int r = 0; r < N; ++r) {
    for (int i = 0; i < nx; ++i) X(r, i) = u(rng) * (1.0 + i);
    double s = 0;
    for (int i = 0; i < nx; ++i) s += std::sin(X(r, i) / (1.0 + i));
    Y(r, 0) = s + n(rng);
    Y(r, 1) = 0.3 * X(r, 0) * X(r, 0) - X(r, 1) / (nx > 1 ? 2.0 : 1.0) + n(rng);
  }
}

struct SkOutput {
  std::string name;
  ChannelHyper hyper;
  double lml;
  std::vector<double> mean, var;
};

inline std::vector<SkOutput> read_sklearn(const std::string& name) {
  const YAML::Node root = YAML::LoadFile(data_dir() + name + "_sklearn.json");
  std::vector<SkOutput> out;
  for (const auto& o : root["outputs"]) {
    SkOutput s;
    s.name = o["name"].as<std::string>();
    const auto ls = o["lengthscales"].as<std::vector<double>>();
    s.hyper.lengthscales = Eigen::Map<const Eigen::VectorXd>(ls.data(), static_cast<Eigen::Index>(ls.size()));
    s.hyper.signal_var = o["signal_var"].as<double>();
    s.hyper.noise_var = o["noise_var"].as<double>();
    s.lml = o["log_marginal_likelihood"].as<double>();
    s.mean = o["mean"].as<std::vector<double>>();
    s.var = o["var"].as<std::vector<double>>();
    out.push_back(s);
  }
  return out;
}

inline std::vector<std::string> read_sklearn_inputs(const std::string& name) {
  return YAML::LoadFile(data_dir() + name + "_sklearn.json")["inputs"].as<std::vector<std::string>>();
}

}  // namespace peic::gp::testing
