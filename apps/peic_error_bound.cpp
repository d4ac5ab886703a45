// peic_error_bound: the ultimate bound of a run's external tracking error,
// eq. (26), fitted on one window of the run and checked on another
// (peic/control/error_bound.hpp). Writes the bound, its inputs and its method
// as JSON, and the perturbation O_a(t) with the containment per sample as CSV.
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/summary_json.hpp"
#include "peic/control/analysis.hpp"
#include "peic/core/error.hpp"
#include "peic/control/config.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/control/error_bound.hpp"
#include "peic/core/error.hpp"
#include "peic/gp/csv.hpp"

namespace {

using peic::cli::json_vector;

const char* kUsage =
    "usage: peic_error_bound --config CONFIG.yaml --run RUN.csv [options]\n"
    "\n"
    "The ultimate bound of the external error e_a = q_a - q_a^d of a run (Fig. 4(f)).\n"
    "From the run's true states (RUN.csv as peic_experiment writes it: t, q*, qd*, ref*,\n"
    "var*) and the config's reference and gains it measures the perturbation of eq. (26),\n"
    "O_a = e_a'' + k_p e_a + k_d e_a' (e_a'' from central differences of the true\n"
    "velocities), fits |O_i| <= a_i ||x|| + b_i on the fit window (default: the first half\n"
    "after the reference ramp), derives the bound from the L1 norm of the PD loops' impulse\n"
    "responses and by the paper's Lyapunov route (with and without Lemma 1's GP term,\n"
    "kappa from eq. (18) with the GP's RKHS-norm plug-in, sigma^max from eq. (22)), and\n"
    "counts the samples of the check window (default: the second half) inside it.";
const char* kFooter = "Exit status: 0 done, 1 file, model or data error, 2 usage.";

std::vector<double> window_arg(const std::string& s, const char* option) {
  const std::vector<double> v = peic::cli::split_numbers(s);
  if (v.size() != 2 || !(v[1] > v[0]))
    throw peic::Error(std::string(option) + ": give FROM,UNTIL seconds with UNTIL > FROM, got '" + s + "'");
  return v;
}


}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_error_bound", kUsage, kFooter);
  std::string config, run_csv, gp_model, repo_arg, fit_arg, check_arg, out_json, out_csv;
  double settle = -1.0, until = -1.0, eta = 0.95;
  app.add_option("--config", config, "the experiment config the run was made with")->required()->option_text("FILE");
  app.add_option("--run", run_csv, "the run's time series (peic_experiment's LABEL.csv)")->required()->option_text("FILE");
  app.add_option("--gp-model", gp_model, "the run's GP model (default: the config's)")->option_text("FILE.gpm");
  app.add_option("--settle", settle, "start of the windows (default: the end of the reference ramp)")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  app.add_option("--until", until, "end of the windows (default: the last sample; a diverged run: where it diverged)")
      ->option_text("S")
      ->check(peic::cli::positive());
  app.add_option("--fit", fit_arg, "fit window FROM,UNTIL in s (default: the first half of [settle, until))")
      ->option_text("FROM,UNTIL");
  app.add_option("--check", check_arg, "check window FROM,UNTIL in s (default: the second half)")
      ->option_text("FROM,UNTIL");
  app.add_option("--eta", eta, "Lemma 1's probability eta_a (default 0.95)")->option_text("P")->check(
      peic::cli::in_range(1e-9, 1.0 - 1e-9));
  app.add_option("--out", out_json, "the bound as JSON (default: RUN.bound.json)")->option_text("FILE");
  app.add_option("--out-csv", out_csv, "t, ||e_a||, ||e_a'||, ||x||, O_a per coordinate, inside (default: RUN.bound.csv)")
      ->option_text("FILE");
  app.add_option("--repo", repo_arg, "where the config's relative paths start (default: the source tree)")
      ->option_text("DIR");
  app.parse_or_exit(argc, argv);
  const std::string stem = run_csv.size() > 4 && run_csv.compare(run_csv.size() - 4, 4, ".csv") == 0
                               ? run_csv.substr(0, run_csv.size() - 4)
                               : run_csv;
  if (out_json.empty()) out_json = stem + ".bound.json";
  if (out_csv.empty()) out_csv = stem + ".bound.csv";

  try {
    peic::control::ControllerSetup cfg = peic::control::load_controller_setup(config);
    if (!gp_model.empty()) cfg.gp_model = peic::cli::absolute(gp_model);
    if (cfg.law == peic::control::ControlLaw::kLqr)
      throw peic::FileError(config, "controller.law: the bound of eq. (26) is the EIC/PEIC external loop's "
                                    "(its PD gains k_p1, k_d1); law lqr has none");
    const peic::control::ControllerStack stack = peic::control::make_controller(cfg, peic::cli::data_root(repo_arg));
    const int N = stack.model->dof(), n = stack.model->num_actuated();
    const peic::control::ControllerConfig cc = cfg.controller_config();

    // the run: true states and the reference the controller tracked
    std::vector<std::string> cols{"t"};
    for (int i = 0; i < N; ++i) cols.push_back("q" + std::to_string(i + 1));
    for (int i = 0; i < N; ++i) cols.push_back("qd" + std::to_string(i + 1));
    for (int i = 0; i < n; ++i) cols.push_back("ref" + std::to_string(i + 1));
    const Eigen::MatrixXd D = peic::gp::read_csv_columns(run_csv, cols);
    const Eigen::Index rows = D.rows();
    if (rows < 3) throw peic::FileError(run_csv, "fewer than 3 samples");
    const Eigen::VectorXd t = D.col(0);
    Eigen::Index end = rows;  // samples used: [1, end - 1), central differences need both neighbours
    if (until > 0) end = std::upper_bound(t.data(), t.data() + rows, until) - t.data();
    if (end < 3) throw peic::FileError(run_csv, "fewer than 3 samples before --until");

    peic::control::ExternalErrorSeries s;
    const Eigen::Index S = end - 2;
    s.t = t.segment(1, S);
    s.e.resize(S, n);
    s.edot.resize(S, n);
    s.eddot.resize(S, n);
    peic::VecNd r, rd, rdd;
    double ref_mismatch = 0.0, ref_mismatch_t = 0.0;
    for (Eigen::Index k = 1; k < end - 1; ++k) {
      cc.reference.eval(t[k], r, rd, rdd);
      for (int i = 0; i < n; ++i) {
        const double logged = D(k, 1 + 2 * N + i);
        if (std::abs(logged - r[i]) > ref_mismatch) {
          ref_mismatch = std::abs(logged - r[i]);
          ref_mismatch_t = t[k];
        }
        const double qdd = (D(k + 1, 1 + N + i) - D(k - 1, 1 + N + i)) / (t[k + 1] - t[k - 1]);
        s.e(k - 1, i) = D(k, 1 + i) - logged;
        s.edot(k - 1, i) = D(k, 1 + N + i) - rd[i];
        s.eddot(k - 1, i) = qdd - rdd[i];
      }
    }
    if (ref_mismatch > 1e-6) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "%.3g rad at t = %.3f s", ref_mismatch, ref_mismatch_t);
      throw peic::FileError(run_csv, std::string("its reference (ref columns) is not the config's trajectory: ") + buf +
                                         "; give the config the run was made with");
    }

    // windows: after the ramp, halves unless given
    const double from = settle >= 0 ? settle : cc.reference.ramp();
    const double to = s.t[S - 1] + 1e-9;
    if (!(to > from)) throw peic::FileError(run_csv, "the run ends before the windows start (--settle)");
    peic::control::ErrorBoundOptions opt;
    const std::vector<double> fw = fit_arg.empty() ? std::vector<double>{from, 0.5 * (from + to)}
                                                   : window_arg(fit_arg, "--fit");
    const std::vector<double> cw = check_arg.empty() ? std::vector<double>{0.5 * (from + to), to}
                                                     : window_arg(check_arg, "--check");
    opt.fit_from_s = fw[0];
    opt.fit_until_s = fw[1];
    opt.check_from_s = cw[0];
    opt.check_until_s = cw[1];

    // Lemma 1's GP term of ||O_a||: ||kappa_a|| sigma_a^max / d_a1 (eqs. (18), (22))
    peic::cli::Json lemma1;
    if (stack.gp) {
      const peic::gp::GpModel& gp = *stack.gp;
      std::vector<double> kappa, rkhs;
      double sigma_max = 0.0, kappa2 = 0.0;
      for (int c = 0; c < n; ++c) {
        const peic::gp::ChannelHyper& h = gp.hyper(c);
        rkhs.push_back(peic::control::posterior_mean_rkhs_norm(gp.channel(c)));
        kappa.push_back(peic::control::lemma1_kappa(rkhs.back(), h.signal_var, h.noise_var, gp.n_train(), eta));
        kappa2 += kappa.back() * kappa.back();
        sigma_max = std::max(sigma_max, std::sqrt(h.signal_var + h.noise_var));
      }
      double d_a1 = INFINITY;  // min over the run's states of sigma_min(Dbar_aa)
      peic::MatNd Dm;
      for (Eigen::Index k = 1; k < end - 1; ++k) {
        peic::VecNd q(N);
        for (int i = 0; i < N; ++i) q[i] = D(k, 1 + i);
        stack.model->mass(q, Dm);
        const Eigen::MatrixXd Daa = Dm.topLeftCorner(n, n);
        d_a1 = std::min(d_a1, Eigen::JacobiSVD<Eigen::MatrixXd>(Daa).singularValues().minCoeff());
      }
      opt.lemma1_term = std::sqrt(kappa2) * sigma_max / d_a1;
      lemma1 = {{"eta", eta},
                {"rkhs_norm", json_vector(rkhs)},
                {"kappa", json_vector(kappa)},
                {"sigma_max", sigma_max},
                {"d_a1", d_a1},
                {"n_train", gp.n_train()},
                {"term", opt.lemma1_term},
                {"note", "RKHS norm: the posterior mean's (a plug-in for the bound Lemma 1 assumes known)"}};
    }

    std::vector<double> kp0, kd0;
    for (int i = 0; i < n; ++i) {
      kp0.push_back(cc.gains.kp1[i](0.0));
      kd0.push_back(cc.gains.kd1[i](0.0));
    }
    const peic::control::ErrorBoundReport b = peic::control::external_error_bound(s, kp0, kd0, opt);

    peic::cli::Json l1 = peic::cli::Json::array();
    for (const auto& x : b.l1) l1.push_back({{"h", x.h}, {"hdot", x.hdot}});
    peic::cli::Json j = {
        {"method", b.method},
        {"e_bound", b.e_bound},
        {"edot_bound", b.edot_bound},
        {"x_bound", b.x_bound},
        {"e_bound_each", json_vector(b.e_bound_each)},
        {"edot_bound_each", json_vector(b.edot_bound_each)},
        {"fit_window_s", {opt.fit_from_s, opt.fit_until_s}},
        {"check_window_s", {opt.check_from_s, opt.check_until_s}},
        {"fit_samples", b.fit_samples},
        {"check_samples", b.check_samples},
        {"inside_fit", b.inside_fit},
        {"inside_check", b.inside_check},
        {"kp0", json_vector(kp0)},
        {"kd0", json_vector(kd0)},
        {"impulse_l1", l1},
        {"slope", json_vector(b.slope)},
        {"offset", json_vector(b.offset)},
        {"sup_perturbation_fit", b.sup_perturbation_fit},
        {"lyapunov",
         {{"pb", b.lyapunov_pb},
          {"c1", b.lyapunov_c1},
          {"c2", b.lyapunov_c2},
          {"condition", b.lyapunov_condition},
          {"x_bound", b.lyapunov_x_bound},
          {"x_bound_with_lemma1", b.lyapunov_lemma1_x_bound}}},
        {"lemma1", stack.gp ? lemma1 : peic::cli::Json(nullptr)},
        {"e_u", "left out: the actual BEM q_u^e is not in a log, only its estimate"},
        {"config", config},
        {"run", run_csv}};
    peic::cli::write_json_file(out_json, j);

    std::vector<std::string> header{"t", "e_norm", "edot_norm", "x_norm"};
    for (int i = 0; i < n; ++i) header.push_back("O" + std::to_string(i + 1));
    header.push_back("inside");
    Eigen::MatrixXd out(S, 5 + n);
    for (Eigen::Index k = 0; k < S; ++k) {
      const double en = s.e.row(k).norm(), edn = s.edot.row(k).norm();
      out(k, 0) = s.t[k];
      out(k, 1) = en;
      out(k, 2) = edn;
      out(k, 3) = b.x_norm[k];
      for (int i = 0; i < n; ++i) out(k, 4 + i) = b.perturbation(k, i);
      out(k, 4 + n) = en <= b.e_bound && edn <= b.edot_bound;
    }
    peic::gp::write_csv(out_csv, header, out);
    if (peic::cli::verbosity() >= 1)
      std::printf("peic_error_bound: ||e_a|| <= %.4g, ||e_a'|| <= %.4g (L1 route); %.1f %% of %d samples inside on "
                "the check window, %.1f %% on the fit window; Lyapunov ||x|| <= %.4g (%.4g with Lemma 1); wrote %s\n",
                b.e_bound, b.edot_bound, 100.0 * b.inside_check, b.check_samples, 100.0 * b.inside_fit,
                b.lyapunov_x_bound, b.lyapunov_lemma1_x_bound, out_json.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_error_bound: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
