// peic_gp: train, query and inspect GP models (Section III-A) from CSV files.
//   peic_gp train   --data train.csv --x c1,c2 --y t1,t2 --out model.gpm [options]
//   peic_gp predict --model model.gpm --data query.csv --out pred.csv
//   peic_gp info    --model model.gpm
//   peic_gp export-header --model model.gpm --out model.hpp [--namespace ns]
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include "common/cli.hpp"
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
                [--hyper hyper.json [--no-optimize]] [--inducing Z.csv] [--normalize none|inputs|targets|both]
                [--seed S] [--max-iter K] [--hyperopt-subset N] [-v]
  peic_gp predict --model model.gpm --data query.csv --out pred.csv
  peic_gp info --model model.gpm
  peic_gp export-header --model model.gpm --out model.hpp [--namespace NAME]
  peic_gp --help | <command> --help)";

const char* kTrain =
    R"(fits one independent GP per target column t (squared-exponential ARD kernel,
zero prior mean, hyperparameters in raw input units), hyperparameters by
maximizing the log marginal likelihood (L-BFGS, --restarts starts), or taken
from hyper.json with --no-optimize. --sparse sod keeps M greedily selected
points, --sparse vfe uses M inducing points chosen from the data and all rows
(Titsias 2009); --inducing Z.csv gives vfe its inducing inputs instead (the --x
columns of Z.csv, one row per point, raw units: from scikit-learn, GPyTorch or an
earlier fit), with --hyper hyper.json --no-optimize a model fitted elsewhere, run here.
Defaults: --sparse none --basis 256 --restarts 3 --normalize none.
--normalize optimizes in standardized units (targets: prior mean = mean(t));
what is saved and reported is in raw units.)";
const char* kPredict =
    R"(writes, for each output t, columns t_mean and t_var (latent variance, without
the noise variance), one row per query row, in order. The query CSV must have
the model's input columns (others are ignored). A local-experts file (peic_learn
with excitation.experts) predicts the experts' gated blend.)";
const char* kInfo =
    R"(prints JSON: outputs (name, lengthscales, signal_var, noise_var,
log_marginal_likelihood, ...), n_train, n_basis, sparse; for local experts the
gate (experts, active_experts, gate_scale, centers) and each expert's.)";
const char* kExport = "writes the model as a C++ header of constexpr arrays (peic/gp/static_model.hpp).";

const char* kFooter =
    R"(hyper.json: {"outputs": [{"name": "t1", "lengthscales": [..], "signal_var": s, "noise_var": n}, ...]}
CSV: a header row of column names, then comma-separated numbers. Output files are written
atomically: on any error no output file is written. Exit status 0 on success, 1 on error,
2 on a usage error.)";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Args {
  std::string data, x, y, out, sparse = "none", hyper, normalize = "none", model, ns = "peic_gp_model", inducing;
  long basis = 256, restarts = 3, seed = 1, max_iter = 300, hyperopt_subset = 512;
  bool no_optimize = false;
};

int cmd_train(const Args& a) {
  const std::string& data = a.data;
  const std::string& out = a.out;
  const std::vector<std::string> xs = split_list(a.x), ys = split_list(a.y);
  std::set<std::string> seen;
  for (const auto& n : xs) if (!seen.insert(n).second) throw UsageError("column '" + n + "' given twice");
  for (const auto& n : ys) if (!seen.insert(n).second) throw UsageError("column '" + n + "' given twice (or as both input and target)");
  FitOptions opt;
  opt.sparse = sparse_method_from_string(a.sparse);
  opt.num_basis = static_cast<int>(a.basis);
  opt.restarts = static_cast<int>(a.restarts);
  opt.seed = static_cast<std::uint64_t>(a.seed);
  opt.max_iterations = static_cast<int>(a.max_iter);
  opt.hyperopt_subset = static_cast<int>(a.hyperopt_subset);
  opt.normalize_inputs = a.normalize == "inputs" || a.normalize == "both";
  opt.normalize_targets = a.normalize == "targets" || a.normalize == "both";
  opt.optimize = !a.no_optimize;  // --no-optimize needs --hyper (parser)
  opt.input_names = xs;
  opt.output_names = ys;
  if (peic::cli::verbosity() >= 2) opt.log = [](const std::string& s) { std::cerr << "peic_gp: " << s << "\n"; };
  if (!a.hyper.empty()) {
    const std::string& hp = a.hyper;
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
  if (opt.sparse != SparseMethod::kNone && a.inducing.empty() && D.rows() < opt.num_basis)
    throw peic::FileError(data, std::to_string(D.rows()) + " data rows, fewer than the " +
                                    std::to_string(opt.num_basis) + " basis points (--basis)");
  if (!a.inducing.empty()) {
    if (opt.sparse != SparseMethod::kVfe) throw UsageError("--inducing needs --sparse vfe");
    opt.inducing = read_csv_columns(a.inducing, xs);  // names the file and a missing column; fit() takes M from it
    if (opt.inducing.rows() < 1) throw peic::FileError(a.inducing, "no inducing points (no data rows)");
  }
  const Eigen::MatrixXd X = D.leftCols(static_cast<Eigen::Index>(xs.size()));
  const Eigen::MatrixXd Y = D.rightCols(static_cast<Eigen::Index>(ys.size()));
  const GpModel model = fit(X, Y, opt);
  save_model(model, out);
  if (opt.log) std::cerr << model_info_json(model);
  return 0;
}

/// Predicts every row of the CSV with a single GP or local experts.
template <class Model, class Workspace>
int predict_rows(const Model& model, const Args& a) {
  const std::string& data = a.data;
  const std::string& out = a.out;
  const Eigen::MatrixXd X = read_csv_columns(data, model.input_names());
  Workspace ws(model);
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

int cmd_predict(const Args& a) {
  if (model_file_kind(a.model) == ModelKind::kLocal) return predict_rows<LocalGpModel, LocalGpWorkspace>(load_local_model(a.model), a);
  return predict_rows<GpModel, GpWorkspace>(load_model(a.model), a);
}

int cmd_info(const Args& a) {
  if (model_file_kind(a.model) == ModelKind::kLocal)
    std::cout << model_info_json(load_local_model(a.model));
  else
    std::cout << model_info_json(load_model(a.model));
  return 0;
}

int cmd_export(const Args& a) {
  const GpModel model = load_model(a.model);
  export_header(model, a.out, a.ns);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_gp", kUsage, kFooter);
  app.require_subcommand(1);
  Args a;
  using peic::cli::in_range;
  CLI::App* train = app.add_subcommand("train", kTrain);
  train->add_option("--data", a.data, "training CSV")->required()->option_text("train.csv");
  train->add_option("--x", a.x, "input columns")->required()->option_text("c1,c2,...");
  train->add_option("--y", a.y, "target columns")->required()->option_text("t1,t2,...");
  train->add_option("--out", a.out, "model file to write")->required()->option_text("model.gpm");
  train->add_option("--sparse", a.sparse, "none (default), sod or vfe")
      ->option_text("none|sod|vfe")
      ->check(peic::cli::one_of({"none", "sod", "vfe"}));
  train->add_option("--basis", a.basis, "basis points M of a sparse GP (default 256)")
      ->option_text("M")
      ->check(in_range(1, 100000));
  train->add_option("--restarts", a.restarts, "optimizer starts (default 3)")->option_text("R")->check(in_range(1, 1000));
  CLI::Option* hyper = train->add_option("--hyper", a.hyper, "initial (or, with --no-optimize, fixed) hyperparameters")
                           ->option_text("hyper.json");
  train->add_flag("--no-optimize", a.no_optimize, "take the hyperparameters of --hyper as they are")->needs(hyper);
  train->add_option("--inducing", a.inducing, "vfe: the inducing inputs (the --x columns of this CSV)")
      ->option_text("Z.csv");
  train->add_option("--normalize", a.normalize, "none (default), inputs, targets or both")
      ->option_text("MODE")
      ->check(peic::cli::one_of({"none", "inputs", "targets", "both"}));
  train->add_option("--seed", a.seed, "random seed (default 1)")->option_text("S")->check(in_range(0, 4611686018427387904.0));
  train->add_option("--max-iter", a.max_iter, "optimizer iterations (default 300)")
      ->option_text("K")
      ->check(in_range(1, 100000));
  train->add_option("--hyperopt-subset", a.hyperopt_subset, "rows the hyperparameters are fitted on (default 512)")
      ->option_text("N")
      ->check(in_range(2, 100000));
  CLI::App* predict = app.add_subcommand("predict", kPredict);
  predict->add_option("--model", a.model, "model file")->required()->option_text("model.gpm");
  predict->add_option("--data", a.data, "query CSV")->required()->option_text("query.csv");
  predict->add_option("--out", a.out, "predictions CSV to write")->required()->option_text("pred.csv");
  CLI::App* info = app.add_subcommand("info", kInfo);
  info->add_option("--model", a.model, "model file")->required()->option_text("model.gpm");
  CLI::App* exp = app.add_subcommand("export-header", kExport);
  exp->add_option("--model", a.model, "model file")->required()->option_text("model.gpm");
  exp->add_option("--out", a.out, "header to write")->required()->option_text("model.hpp");
  exp->add_option("--namespace", a.ns, "namespace of the arrays (default peic_gp_model)")->option_text("NAME");
  CLI::App* help = app.add_subcommand("help", "this text")->group("");
  app.parse_or_exit(argc, argv);
  if (help->parsed()) {  // `peic_gp help`: the top level's help, not the subcommand's
    std::cout << app.get_formatter()->make_help(&app, app.get_name(), CLI::AppFormatMode::Normal);
    return 0;
  }
  try {
    if (train->parsed()) return cmd_train(a);
    if (predict->parsed()) return cmd_predict(a);
    if (info->parsed()) return cmd_info(a);
    return cmd_export(a);
  } catch (const UsageError& e) {
    app.fail(e.what());
  } catch (const std::exception& e) {
    std::cerr << "peic_gp " << app.get_subcommands().front()->get_name() << ": error: " << e.what() << "\n";
    return 1;
  }
}
