// peic_design: gains designed from the model for an EIC / PEIC experiment file, or the weights
// of the LQR baseline (include/peic/control/design.hpp).
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/cli.hpp"
#include "common/gains_json.hpp"
#include "common/summary_json.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/control/design.hpp"
#include "peic/core/error.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "peic/experiment/config.hpp"

namespace {

const char* kUsage =
    "usage: peic_design CONFIG.yaml [--out DESIGNED.yaml] [options]\n"
    "\n"
    "Designs the gain schedules k = clamp(k0 + k1 Sigma, min, max) (eqs. (19), (21), (22)) of an EIC\n"
    "or PEIC experiment file from its model (physical, nominal, or nominal + GP), or with --law lqr\n"
    "the weights of the LQR baseline on the same model, sensors, rate and limits. The closed loop\n"
    "is linearized about points of the reference and its BEM with the controller's own step, a\n"
    "zero-order hold at the rate, the input's delay (--delay-periods), the sensors' velocity filter\n"
    "and the encoders' quantization as noise. The external bandwidths are made as fast as the\n"
    "limits allow: spectral radius <= exp(-min_decay / rate) on the model and on every plant\n"
    "variant (--variants: robust design, the worst case counts), gain and delay margins, the RMS\n"
    "input from encoder noise, time-scale separation, the rate, and the predicted peak input along\n"
    "the reference with a disturbance margin. It reports the spectral radius, the gain and delay\n"
    "margins and the predicted peak input, and writes the gains into a copy of the experiment file\n"
    "(--out). A design that cannot meet the limits names the limit and by how much, and writes\n"
    "nothing.";
const char* kFooter =
    "Exit status: 0 a design meets every limit (written with --out), 1 none does or an error, 2 usage.";

using peic::cli::Json;

double round_sig(double v, int digits = 10) {
  if (v == 0 || !std::isfinite(v)) return v;
  const double p = std::pow(10.0, digits - 1 - static_cast<int>(std::floor(std::log10(std::abs(v)))));
  return std::round(v * p) / p;
}

/// A number as the file shows it: 10 significant digits, as round_sig (a YAML node keeps a scalar as text).
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

YAML::Node gain_node(const std::vector<peic::control::ScheduledGain>& g) {
  YAML::Node list(YAML::NodeType::Sequence);
  for (const auto& k : g) {
    YAML::Node m;
    m["k0"] = num(k.k0);
    m["k1"] = num(k.k1);
    m["min"] = num(k.min);
    m["max"] = num(k.max);
    m.SetStyle(YAML::EmitterStyle::Flow);
    list.push_back(m);
  }
  list.SetStyle(YAML::EmitterStyle::Flow);
  return list;
}

YAML::Node number_list(const Eigen::VectorXd& v) {
  YAML::Node l(YAML::NodeType::Sequence);
  for (Eigen::Index i = 0; i < v.size(); ++i) l.push_back(num(v[i]));
  l.SetStyle(YAML::EmitterStyle::Flow);
  return l;
}

Json checks_json(const peic::control::DesignEvaluation& e) {
  Json a = Json::array();
  for (const auto& c : e.checks)
    a.push_back({{"limit", c.name},
                 {"value", std::isfinite(c.value) ? Json(c.value) : Json(nullptr)},
                 {"bound", c.bound},
                 {"excess", std::isfinite(c.excess) ? Json(c.excess) : Json(nullptr)},
                 {"met", c.excess <= 0}});
  return a;
}

Json json_finite(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json vec(const Eigen::VectorXd& v) {
  Json a = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(json_finite(v[i]));
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_design", kUsage, kFooter);
  std::string config, out, report, repo_arg, gp_model, law;
  long variants = 0, variant_seed = 1, points = 8;
  double spread = 0.25, delay_periods = 1.0, sim_duration = -1.0;
  bool check_only = false;
  peic::control::DesignLimits lim;
  double delay_margin_ms = -1.0;
  app.add_option("CONFIG.yaml", config, "the experiment file (law eic or peic; or any, with --law lqr)")->required();
  app.add_option("--out", out, "write a copy of the experiment file with the designed gains (or LQR weights)")
      ->option_text("FILE.yaml");
  app.add_option("--report", report, "write the design, every limit as measured and the margins as JSON")
      ->option_text("FILE.json");
  app.add_option("--law", law, "lqr: design the LQR baseline's weights instead (the copy gets law: lqr)")
      ->option_text("LAW")
      ->check(peic::cli::one_of({"lqr"}));
  app.add_flag("--check", check_only, "evaluate the file's own gains (or weights) against the limits; no search");
  app.add_option("--gp-model", gp_model, "GP model of a GP-based controller (default: the config's)")->option_text("FILE");
  app.add_option("--variants", variants,
                 "also check every limit on this many variants of the physical model (robust design)")
      ->option_text("N")
      ->check(peic::cli::in_range(0, 200));
  app.add_option("--spread", spread, "the variants' parameters within +-SPREAD of the URDF's (default 0.25)")
      ->option_text("S")
      ->check(peic::cli::in_range(0.0, 0.9));
  app.add_option("--variant-seed", variant_seed, "the variants' random draw (default 1)")
      ->option_text("K")
      ->check(peic::cli::non_negative());
  app.add_option("--delay-periods", delay_periods,
                 "the input acts this many control periods after its sample (default 1: a real-time loop)")
      ->option_text("D")
      ->check(peic::cli::in_range(0.0, 10.0));
  app.add_option("--points", points, "operating points along one period of the reference (default 8)")
      ->option_text("K")
      ->check(peic::cli::in_range(1, 64));
  app.add_option("--sim-duration", sim_duration,
                 "the model simulation for the peak input [s] (default: the ramp and one period, <= 20 s)")
      ->option_text("S")
      ->check(peic::cli::positive());
  app.add_option("--disturbance-margin", lim.disturbance_margin,
                 "predicted peak |u| <= (1 - this) of the input limit (default 0.25)")
      ->option_text("F")
      ->check(peic::cli::in_range(0.0, 0.95));
  app.add_option("--noise-fraction", lim.noise_fraction,
                 "RMS input from encoder quantization <= this of the input limit (default 0.1)")
      ->option_text("F")
      ->check(peic::cli::in_range(1e-6, 1.0));
  app.add_option("--separation", lim.separation, "internal bandwidth >= this x the external ones (default 3)")
      ->option_text("R")
      ->check(peic::cli::in_range(1.0, 100.0));
  app.add_option("--rate-fraction", lim.rate_fraction,
                 "internal bandwidth <= this x 2 pi rate (default 0.05)")
      ->option_text("F")
      ->check(peic::cli::in_range(1e-3, 0.5));
  app.add_option("--min-decay", lim.min_decay_rate, "spectral radius <= exp(-this / rate) [1/s] (default 0.5)")
      ->option_text("S")
      ->check(peic::cli::non_negative());
  app.add_option("--gain-margin", lim.gain_margin, "stable for the loop gain in [1/G, G] (default 1.5)")
      ->option_text("G")
      ->check(peic::cli::in_range(1.0, 100.0));
  app.add_option("--delay-margin-ms", delay_margin_ms, "stable with this much more delay (default: half a period)")
      ->option_text("MS")
      ->check(peic::cli::non_negative());
  app.add_option("--repo", repo_arg, "where the config's relative paths start (default: the source tree)")
      ->option_text("DIR");
  app.parse_or_exit(argc, argv);
  const std::string repo = peic::cli::data_root(repo_arg);
  try {
    using namespace peic;
    ExperimentConfig cfg = load_experiment_config(config);
    control::ControllerSetup& setup = cfg.controller;
    if (!gp_model.empty()) setup.gp_model = cli::absolute(gp_model);
    if (law == "lqr") setup.law = control::ControlLaw::kLqr;
    if (setup.law == control::ControlLaw::kLqr && setup.lqr_q.size() == 0)
      control::bryson_weights(setup, 1.0, setup.lqr_q, setup.lqr_r);
    if (setup.bem_derivative == control::BemDerivative::kFiltered)
      throw FileError(config, "controller.bem.derivative: filtered carries state from step to step; the design "
                              "linearizes a static law (neglect, reference or implicit)");
    const control::ControllerStack stack = control::make_controller(setup, repo);
    const RobotDescription& rd = cfg.run().description;
    const int N = rd.dof();
    control::DesignProblem p{setup, control::RobotModel(*stack.model, stack.residual.get()), {}, {}, {}, {}, {}, 0.3,
                             static_cast<int>(points), sim_duration, lim};
    p.plants.push_back(p.controller_model);
    // the variants are of the physical model (the URDF), whatever model the controller uses
    std::unique_ptr<PhysicalModel> physical = make_physical_model(rd, resolve_data_path(repo, setup.urdf));
    std::vector<std::vector<std::pair<std::string, double>>> factors;
    const auto variant_models =
        control::physical_variants(*physical, static_cast<int>(variants), spread, static_cast<unsigned>(variant_seed), &factors);
    for (const auto& v : variant_models) p.plants.emplace_back(*v);
    p.loop.rate_hz = cfg.run().rate_hz;
    p.loop.velocity_cutoff_hz = cfg.plant.sensors.velocity_cutoff_hz;
    p.loop.delay_s = delay_periods / cfg.run().rate_hz;
    p.limits.delay_margin_s = delay_margin_ms < 0 ? -1.0 : delay_margin_ms * 1e-3;
    p.balance_loss_limit = cfg.run().balance_loss_limit;
    p.joint_from_model = rd.joint_from_model;
    p.encoder_step = cfg.plant.sensors.resolution;
    {  // quantization noise delta^2 / 12 per joint, in model coordinates J^-1 W J^-T
      Eigen::MatrixXd W = Eigen::MatrixXd::Zero(N, N);
      for (int i = 0; i < N && i < static_cast<int>(p.encoder_step.size()); ++i)
        W(i, i) = p.encoder_step[i] * p.encoder_step[i] / 12.0;
      const Eigen::MatrixXd Ji = rd.model_from_joint.size() > 0 ? rd.model_from_joint : Eigen::MatrixXd::Identity(N, N);
      p.noise_cov = Ji * W * Ji.transpose();
    }
    p.limits.validate();
    auto say = [&](const std::string& s) {
      if (peic::cli::verbosity() >= 1) std::fprintf(stderr, "peic_design: %s\n", s.c_str());
    };
    control::GainDesign d;
    if (check_only) {
      d.gains = setup.gains;
      d.lqr_q = setup.lqr_q;
      d.lqr_r = setup.lqr_r;
      if (setup.law != control::ControlLaw::kLqr) d.bandwidths = control::bandwidths_of(setup.gains);
      d.evaluation = control::evaluate_design(p, setup, true);
      d.margins = control::measure_margins(p, setup);
    } else {
      d = control::design_gains(p, say);
      // the file gets 10 significant digits (a design at a limit's edge may not survive fewer: the
      // encoders' counts make the predicted peak input jump): evaluate what is written
      control::ControllerSetup w = setup;
      for (auto* v : {&d.gains.kp1, &d.gains.kd1, &d.gains.kp2, &d.gains.kd2})
        for (auto& g : *v) g = {round_sig(g.k0), round_sig(g.k1), round_sig(g.min), round_sig(g.max)};
      for (Eigen::Index i = 0; i < d.lqr_q.size(); ++i) d.lqr_q[i] = round_sig(d.lqr_q[i]);
      for (Eigen::Index i = 0; i < d.lqr_r.size(); ++i) d.lqr_r[i] = round_sig(d.lqr_r[i]);
      w.gains = d.gains;
      w.lqr_q = d.lqr_q;
      w.lqr_r = d.lqr_r;
      d.evaluation = control::evaluate_design(p, w, true);
      d.margins = control::measure_margins(p, w);
    }
    const control::DesignEvaluation& e = d.evaluation;
    const bool lqr = setup.law == control::ControlLaw::kLqr;
    // the summary
    std::printf("%s: %s design on %s, %zu plant%s (the model%s), rate %g Hz, delay %g period%s\n", cfg.run().name.c_str(),
                to_string(setup.law), stack.model->name().c_str(), p.plants.size(), p.plants.size() == 1 ? "" : "s",
                variants > 0 ? (" and " + std::to_string(variants) + " variants within +-" + std::to_string(int(std::lround(100 * spread))) + " %").c_str() : "",
                p.loop.rate_hz, delay_periods, delay_periods == 1.0 ? "" : "s");
    if (lqr) {
      std::printf("  LQR weights q = [");
      for (Eigen::Index i = 0; i < d.lqr_q.size(); ++i) std::printf("%s%.4g", i ? ", " : "", d.lqr_q[i]);
      std::printf("], r = [");
      for (Eigen::Index i = 0; i < d.lqr_r.size(); ++i) std::printf("%s%.4g", i ? ", " : "", d.lqr_r[i]);
      std::printf("]\n");
    } else {
      auto line = [](const char* name, const std::vector<control::ScheduledGain>& g) {
        std::printf("  %s:", name);
        for (const auto& k : g) std::printf(" {k0 %.4g, k1 %.4g, min %.4g, max %.4g}", k.k0, k.k1, k.min, k.max);
        std::printf("\n");
      };
      line("kp1", d.gains.kp1);
      line("kd1", d.gains.kd1);
      line("kp2", d.gains.kp2);
      line("kd2", d.gains.kd2);
      std::printf("  bandwidths: external");
      for (Eigen::Index i = 0; i < d.bandwidths.w_ext.size(); ++i)
        std::printf(" %.3g rad/s (zeta %.2f)", d.bandwidths.w_ext[i], d.bandwidths.z_ext[i]);
      std::printf(", internal");
      for (Eigen::Index i = 0; i < d.bandwidths.w_int.size(); ++i)
        std::printf(" %.3g rad/s (zeta %.2f)", d.bandwidths.w_int[i], d.bandwidths.z_int[i]);
      std::printf("\n");
    }
    std::printf("  spectral radius %.5f (worst plant and point), gain margins x%.3g .. x%.3g, delay margin %.3g ms\n",
                d.margins.spectral_radius, d.margins.gain_low, d.margins.gain_high, 1e3 * d.margins.delay_s);
    std::printf("  predicted peak |u|:");
    for (Eigen::Index i = 0; i < e.peak_input.size(); ++i)
      std::printf(" %.4g of %.4g", e.peak_input[i], cfg.run().input_limits[static_cast<std::size_t>(i)]);
    std::printf("; RMS |u| from encoder noise:");
    for (Eigen::Index i = 0; i < e.noise_rms.size(); ++i) std::printf(" %.3g", e.noise_rms[i]);
    std::printf("; the model's closed loop %s", e.simulated_balanced ? "balanced" : "FELL");
    if (e.mean_abs_error.size() > 0 && e.mean_abs_error.allFinite()) {
      std::printf(", mean |e| after the ramp");
      for (Eigen::Index i = 0; i < e.mean_abs_error.size(); ++i) std::printf(" %.4f", e.mean_abs_error[i]);
    }
    std::printf("\n  %s\n", e.feasible ? "every limit met" : ("NOT MET: " + e.summary()).c_str());
    for (const std::string& f : {report, out})
      if (!f.empty() && !std::filesystem::path(f).parent_path().empty())
        std::filesystem::create_directories(std::filesystem::path(f).parent_path());
    if (!report.empty()) {
      Json j;
      j["config"] = config;
      j["law"] = to_string(setup.law);
      j["model"] = stack.model->name();
      j["feasible"] = e.feasible;
      j["candidates"] = d.candidates;
      if (lqr) {
        j["lqr"] = {{"q", vec(d.lqr_q)}, {"r", vec(d.lqr_r)}};
      } else {
        j["gains"] = cli::gains_json(d.gains);
        j["bandwidths"] = {{"w_ext", vec(d.bandwidths.w_ext)}, {"zeta_ext", vec(d.bandwidths.z_ext)},
                           {"w_int", vec(d.bandwidths.w_int)}, {"zeta_int", vec(d.bandwidths.z_int)},
                           {"max_scale", d.max_scale}};
      }
      j["limits"] = {{"disturbance_margin", lim.disturbance_margin}, {"noise_fraction", lim.noise_fraction},
                     {"separation", lim.separation}, {"rate_fraction", lim.rate_fraction},
                     {"min_decay_rate", lim.min_decay_rate}, {"gain_margin", lim.gain_margin},
                     {"delay_margin_s", p.limits.delay_margin_s < 0 ? 0.5 / p.loop.rate_hz : p.limits.delay_margin_s}};
      j["checks"] = checks_json(e);
      j["margins"] = {{"spectral_radius", d.margins.spectral_radius}, {"gain_low", json_finite(d.margins.gain_low)},
                      {"gain_high", json_finite(d.margins.gain_high)}, {"delay_s", json_finite(d.margins.delay_s)}};
      j["predicted_peak_input"] = vec(e.peak_input);
      j["noise_rms_input"] = vec(e.noise_rms);
      j["simulated"] = {{"balanced", e.simulated_balanced}, {"mean_abs_error", vec(e.mean_abs_error)}};
      j["delay_periods"] = delay_periods;
      Json vs = Json::array();
      for (const auto& f : factors) {
        Json o;
        for (const auto& [name, x] : f) o[name] = x;
        vs.push_back(o);
      }
      j["variants"] = {{"count", variants}, {"spread", spread}, {"seed", variant_seed}, {"factors", vs}};
      cli::write_json_file(report, j);
    }
    if (!e.feasible) return 1;
    if (!out.empty() && !check_only) {
      YAML::Node root = YAML::LoadFile(config);
      YAML::Node ctl = root["controller"];
      if (lqr) {
        ctl["law"] = "lqr";
        ctl.remove("gains");
        ctl.remove("balance_coords");
        YAML::Node l;
        l["q"] = number_list(d.lqr_q);
        l["r"] = number_list(d.lqr_r);
        ctl["lqr"] = l;
      } else {
        YAML::Node g;
        g["kp1"] = gain_node(d.gains.kp1);
        g["kd1"] = gain_node(d.gains.kd1);
        g["kp2"] = gain_node(d.gains.kp2);
        g["kd2"] = gain_node(d.gains.kd2);
        ctl["gains"] = g;
      }
      // a robot file is named relative to the experiment file: keep it reachable from the copy
      if (root["robot"] && !rd.source.empty()) {
        const std::filesystem::path dir = std::filesystem::absolute(out).parent_path();
        root["robot"] = std::filesystem::relative(rd.source, dir).string();
      }
      root["name"] = std::filesystem::path(out).stem().string();  // the copy's own name
      std::ostringstream text;
      text << "# " << std::filesystem::path(out).filename().string() << ": " << config << " with "
           << (lqr ? "LQR weights" : "gains") << " designed by peic_design (include/peic/control/design.hpp):\n#  ";
      for (int i = 1; i < argc; ++i) text << " " << argv[i];
      text << "\n# spectral radius " << d.margins.spectral_radius << ", gain margins x" << d.margins.gain_low << " .. x"
           << d.margins.gain_high << ", delay margin " << 1e3 * d.margins.delay_s << " ms\n";
      YAML::Emitter em;
      em.SetDoublePrecision(6);
      em << root;
      text << em.c_str() << "\n";
      std::ofstream f(out);
      if (!f) throw FileError(out, "cannot write the designed experiment file");
      f << text.str();
      if (peic::cli::verbosity() >= 1) std::fprintf(stderr, "peic_design: wrote %s\n", out.c_str());
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_design: error: %s\n", e.what());
    return 1;
  }
}
