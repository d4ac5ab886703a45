// peic_gp: train, query and inspect GP models (Section III-A) from CSV files.
//   peic_gp train   --data train.csv --x c1,c2 --y t1,t2 --out model.gpm [options]
//   peic_gp predict --model model.gpm --data query.csv --out pred.csv
//   peic_gp info    --model model.gpm
//   peic_gp export-header --model model.gpm --out model.hpp [--namespace ns]
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "peic/core/error.hpp"
#include "peic/gp/csv.hpp"
#include "peic/gp/export_header.hpp"
#include "peic/gp/hyper_json.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

namespace {

using namespace peic::gp;

const char* kUsage =
    R"(peic_gp - Gaussian-process models of robot dynamics (Han & Yi, Section III-A)

Usage:
  peic_gp train --data train.csv --x c1,c2,... --y t1,t2,... --out model.gpm
                [--sparse none|sod|vfe] [--basis M] [--restarts R]
                [--hyper hyper.json [--no-optimize]] [--normalize none|inputs|targets|both]
                [--seed S] [--max-iter K] [--hyperopt-subset N] [--verbose]
  peic_gp predict --model model.gpm --data query.csv --out pred.csv
  peic_gp info --model model.gpm
  peic_gp export-header --model model.gpm --out model.hpp [--namespace NAME]
  peic_gp --help | <command> --help

train     fits one independent GP per target column t (squared-exponential ARD kernel,
          zero prior mean, hyperparameters in raw input units), hyperparameters by
          maximizing the log marginal likelihood (L-BFGS, --restarts starts), or taken
          from hyper.json with --no-optimize. --sparse sod keeps M greedily selected
          points, --sparse vfe uses M inducing points chosen from the data and all rows
          (Titsias 2009). Defaults: --sparse none --basis 256 --restarts 3 --normalize none.
          --normalize optimizes in standardized units (targets: prior mean = mean(t));
          what is saved and reported is in raw units.
predict   writes, for each output t, columns t_mean and t_var (latent variance, without
          the noise variance), one row per query row, in order. The query CSV must have
          the model's input columns (others are ignored).
info      prints JSON: outputs (name, lengthscales, signal_var, noise_var,
          log_marginal_likelihood, ...), n_train, n_basis, sparse.
export-header  writes the model as a C++ header of constexpr arrays (peic/gp/static_model.hpp).

hyper.json: {"outputs": [{"name": "t1", "lengthscales": [..], "signal_var": s, "noise_var": n}, ...]}
CSV: a header row of column names, then comma-separated numbers. Output files are written
atomically: on any error no output file is written. Exit status 0 on success, 1 on error,
2 on a usage error.
)";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Args {
  std::map<std::string, std::string> opts;
  std::set<std::string> flags;
  bool has(const std::string& k) const { return opts.count(k) || flags.count(k); }
  std::string get(const std::string& k, const std::string& def = "") const {
    const auto it = opts.find(k);
    return it == opts.end() ? def : it->second;
  }
  std::string need(const std::string& k) const {
    const auto it = opts.find(k);
    if (it == opts.end()) throw UsageError("missing --" + k);
    return it->second;
  }
};

Args parse(int argc, char** argv, const std::set<std::string>& valued, const std::set<std::string>& flags) {
  Args a;
  for (int i = 2; i < argc; ++i) {
    std::string s = argv[i];
    if (s.rfind("--", 0) != 0) throw UsageError("unexpected argument '" + s + "'");
    s = s.substr(2);
    std::string val;
    bool inline_val = false;
    if (const auto eq = s.find('='); eq != std::string::npos) {
      val = s.substr(eq + 1);
      s = s.substr(0, eq);
      inline_val = true;
    }
    if (flags.count(s)) {
      if (inline_val) throw UsageError("--" + s + " takes no value");
      a.flags.insert(s);
    } else if (valued.count(s)) {
      if (!inline_val) {
        if (i + 1 >= argc) throw UsageError("--" + s + " needs a value");
        val = argv[++i];
      }
      if (a.opts.count(s)) throw UsageError("--" + s + " given twice");
      a.opts[s] = val;
    } else {
      throw UsageError("unknown option --" + s);
    }
  }
  return a;
}

long parse_int(const std::string& s, const std::string& what, long lo, long hi) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || v < lo || v > hi)
    throw UsageError(what + " must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got '" +
                     s + "'");
  return v;
}

int cmd_train(const Args& a) {
  const std::string data = a.need("data"), out = a.need("out");
  const std::vector<std::string> xs = split_list(a.need("x")), ys = split_list(a.need("y"));
  std::set<std::string> seen;
  for (const auto& n : xs) if (!seen.insert(n).second) throw UsageError("column '" + n + "' given twice");
  for (const auto& n : ys) if (!seen.insert(n).second) throw UsageError("column '" + n + "' given twice (or as both input and target)");
  FitOptions opt;
  opt.sparse = sparse_method_from_string(a.get("sparse", "none"));
  opt.num_basis = static_cast<int>(parse_int(a.get("basis", "256"), "--basis", 1, 100000));
  opt.restarts = static_cast<int>(parse_int(a.get("restarts", "3"), "--restarts", 1, 1000));
  opt.seed = static_cast<std::uint64_t>(parse_int(a.get("seed", "1"), "--seed", 0, 1L << 62));
  opt.max_iterations = static_cast<int>(parse_int(a.get("max-iter", "300"), "--max-iter", 1, 100000));
  opt.hyperopt_subset = static_cast<int>(parse_int(a.get("hyperopt-subset", "512"), "--hyperopt-subset", 2, 100000));
  const std::string norm = a.get("normalize", "none");
  if (norm != "none" && norm != "inputs" && norm != "targets" && norm != "both")
    throw UsageError("--normalize must be none, inputs, targets or both");
  opt.normalize_inputs = norm == "inputs" || norm == "both";
  opt.normalize_targets = norm == "targets" || norm == "both";
  opt.optimize = !a.flags.count("no-optimize");
  if (!opt.optimize && !a.has("hyper")) throw UsageError("--no-optimize needs --hyper hyper.json");
  opt.input_names = xs;
  opt.output_names = ys;
  if (a.flags.count("verbose")) opt.log = [](const std::string& s) { std::cerr << "peic_gp: " << s << "\n"; };
  if (a.has("hyper")) {
    const std::string hp = a.need("hyper");
    const std::vector<NamedHyper> hs = read_hyper_json(hp);
    for (const auto& y : ys) {
      const NamedHyper* found = nullptr;
      for (const auto& h : hs) if (h.name == y) found = &h;
      if (!found) throw peic::FileError(hp, "no entry for output '" + y + "'");
      if (found->hyper.lengthscales.size() != static_cast<Eigen::Index>(xs.size()))
        throw peic::FileError(hp, "output '" + y + "': " + std::to_string(found->hyper.lengthscales.size()) +
                                      " lengthscales for " + std::to_string(xs.size()) + " inputs");
      opt.initial_hyper.push_back(found->hyper);
    }
  }
  std::vector<std::string> cols = xs;
  cols.insert(cols.end(), ys.begin(), ys.end());
  const Eigen::MatrixXd D = read_csv_columns(data, cols);
  if (opt.sparse != SparseMethod::kNone && D.rows() < opt.num_basis)
    throw peic::FileError(data, std::to_string(D.rows()) + " data rows, fewer than the " +
                                    std::to_string(opt.num_basis) + " basis points (--basis)");
  const Eigen::MatrixXd X = D.leftCols(static_cast<Eigen::Index>(xs.size()));
  const Eigen::MatrixXd Y = D.rightCols(static_cast<Eigen::Index>(ys.size()));
  const GpModel model = fit(X, Y, opt);
  save_model(model, out);
  if (opt.log) std::cerr << model_info_json(model);
  return 0;
}

int cmd_predict(const Args& a) {
  const GpModel model = load_model(a.need("model"));
  const std::string data = a.need("data"), out = a.need("out");
  const Eigen::MatrixXd X = read_csv_columns(data, model.input_names());
  GpWorkspace ws(model);
  const int ny = model.num_outputs();
  Eigen::MatrixXd P(X.rows(), 2 * ny);
  Eigen::VectorXd x(model.input_dim()), mean(ny), var(ny);
  for (Eigen::Index r = 0; r < X.rows(); ++r) {
    x = X.row(r).transpose();
    predict(model, ws, x, mean, var);
    for (int c = 0; c < ny; ++c) {
      P(r, 2 * c) = mean[c];
      P(r, 2 * c + 1) = var[c];
    }
  }
  std::vector<std::string> header;
  for (const auto& n : model.output_names()) {
    header.push_back(n + "_mean");
    header.push_back(n + "_var");
  }
  write_csv(out, header, P);
  return 0;
}

int cmd_info(const Args& a) {
  const GpModel model = load_model(a.need("model"));
  std::cout << model_info_json(model);
  return 0;
}

int cmd_export(const Args& a) {
  const GpModel model = load_model(a.need("model"));
  export_header(model, a.need("out"), a.get("namespace", "peic_gp_model"));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "peic_gp: missing command (train, predict, info, export-header); see peic_gp --help\n";
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::cout << kUsage;
    return 0;
  }
  for (int i = 2; i < argc; ++i)
    if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
      std::cout << kUsage;
      return 0;
    }
  try {
    if (cmd == "train")
      return cmd_train(parse(argc, argv,
                             {"data", "x", "y", "out", "sparse", "basis", "restarts", "hyper", "normalize", "seed",
                              "max-iter", "hyperopt-subset"},
                             {"no-optimize", "verbose"}));
    if (cmd == "predict") return cmd_predict(parse(argc, argv, {"model", "data", "out"}, {}));
    if (cmd == "info") return cmd_info(parse(argc, argv, {"model"}, {}));
    if (cmd == "export-header") return cmd_export(parse(argc, argv, {"model", "out", "namespace"}, {}));
    std::cerr << "peic_gp: unknown command '" << cmd << "' (train, predict, info, export-header); see peic_gp --help\n";
    return 2;
  } catch (const UsageError& e) {
    std::cerr << "peic_gp " << cmd << ": " << e.what() << " (see peic_gp --help)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "peic_gp " << cmd << ": error: " << e.what() << "\n";
    return 1;
  }
}
