// peic_replay: a video of a run. Renders the plant's true states (LABEL.truth.csv,
// what the plant recorded and never sent) with MuJoCo's own renderer, headless
// (EGL, Mesa's surfaceless platform), into an MP4 through ffmpeg, with the time
// and the tracking error drawn over it and the controller's target as a ghost.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/cli.hpp"
#include "peic/core/error.hpp"
#include "peic/core/run_settings.hpp"
#include "peic/gp/csv.hpp"
#include "peic/render/offscreen_renderer.hpp"
#include "peic/render/video_writer.hpp"
#include "peic/sim/mjcf_model.hpp"
#include "peic/sim/plant_setup.hpp"

namespace {

namespace fs = std::filesystem;

const char* kUsage =
    "usage: peic_replay RUN [--run LABEL] [--out FILE.mp4] [options]\n"
    "Renders a run's true states as an MP4 video: MuJoCo's renderer without a display (EGL),\n"
    "encoded by ffmpeg. RUN is a run directory (peic_experiment's --out) or a LABEL.truth.csv.\n"
    "It reads LABEL.truth.csv (the plant's true q, model coordinates), LABEL.plant.json (the\n"
    "config and the MJCF the plant ran; --config / --plant-model without it) and, if present,\n"
    "LABEL.csv (peic_experiment's merged record: the tracking error e and the controller's\n"
    "target q_a^d, q_u^e, drawn as a half-transparent ghost).";
const char* kFooter = "Exit status: 0 written, 1 a file or the renderer failed (nothing written), 2 usage.";

struct Run {
  std::string dir, label;
};

const std::string kTruthSuffix = ".truth.csv";

// "LABEL" of a file named LABEL.truth.csv, else "".
std::string run_label(const fs::path& file) {
  const std::string name = file.filename().string();
  const std::size_t n = kTruthSuffix.size();
  return name.size() > n && name.compare(name.size() - n, n, kTruthSuffix) == 0 ? name.substr(0, name.size() - n) : "";
}

// RUN as a directory (one run in it, or --run) or as a LABEL.truth.csv file.
Run find_run(const std::string& arg, const std::string& label) {
  if (fs::is_regular_file(arg)) {
    const std::string own = run_label(arg);
    if (own.empty()) throw peic::FileError(arg, "not a run directory or a LABEL.truth.csv");
    const std::string dir = fs::path(arg).parent_path().string();
    return {dir.empty() ? "." : dir, own};
  }
  if (!fs::is_directory(arg)) throw peic::FileError(arg, "no such run directory or file");
  std::vector<std::string> labels;
  for (const auto& e : fs::directory_iterator(arg))
    if (const std::string l = run_label(e.path()); !l.empty()) labels.push_back(l);
  std::sort(labels.begin(), labels.end());
  std::string list;
  for (const std::string& l : labels) list += (list.empty() ? "" : ", ") + l;
  if (!label.empty()) {
    if (std::find(labels.begin(), labels.end(), label) == labels.end())
      throw peic::FileError(arg, "no run '" + label + "' (no " + label + kTruthSuffix + "; runs here: " +
                                     (list.empty() ? "none" : list) + ")");
    return {arg, label};
  }
  if (labels.empty()) throw peic::FileError(arg, "no run here (no *.truth.csv: peic_plant --truth-csv writes it)");
  if (labels.size() > 1) throw peic::FileError(arg, "holds several runs: choose one with --run (" + list + ")");
  return {arg, labels.front()};
}

std::string fixed(double x, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%+.*f", digits, x);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_replay", kUsage, kFooter);
  std::string run_arg, label, out, config, plant_model, repo_arg, size = "640x480";
  double from = 0.0, duration = 0.0, speed = 1.0;
  peic::render::RenderOptions render;
  peic::render::VideoOptions video;
  bool no_ghost = false;
  app.add_option("RUN", run_arg, "a run directory or a LABEL.truth.csv")->required();
  app.add_option("--run", label, "the run's label when the directory holds several")->option_text("LABEL");
  app.add_option("--out", out, "the video (default RUN_DIR/LABEL.mp4)")->option_text("FILE");
  app.add_option("--config", config, "the run's experiment config (default: LABEL.plant.json's)")->option_text("FILE");
  app.add_option("--plant-model", plant_model, "the MJCF to draw (default: LABEL.plant.json's, else the config's)")
      ->option_text("FILE");
  app.add_option("--repo", repo_arg, "where the config's relative paths start (default: the source tree)")
      ->option_text("DIR");
  CLI::Option* from_opt =
      app.add_option("--from", from, "start at this run time (default: the first state)")->option_text("S");
  CLI::Option* duration_opt = app.add_option("--duration", duration, "seconds of the run to show (default: to its end)")
                                  ->option_text("S")
                                  ->check(peic::cli::positive());
  app.add_option("--speed", speed, "run seconds per video second (default 1: real time)")
      ->option_text("X")
      ->check(peic::cli::in_range(0.01, 100.0));
  app.add_option("--fps", video.fps, "frames per second (default 30)")->option_text("F")->check(peic::cli::in_range(1, 240));
  app.add_option("--crf", video.crf, "x264 quality, 0 lossless .. 51 (default 18)")
      ->option_text("N")
      ->check(peic::cli::in_range(0, 51));
  app.add_option("--size", size, "frame size, even numbers (default 640x480)")->option_text("WxH");
  app.add_option("--azimuth", render.azimuth_deg, "camera azimuth, degrees (default 135)")->option_text("DEG");
  app.add_option("--elevation", render.elevation_deg, "camera elevation, degrees (default -20)")
      ->option_text("DEG")
      ->check(peic::cli::in_range(-90, 90));
  app.add_option("--distance", render.distance, "camera distance, metres (default: from the model's size)")
      ->option_text("M")
      ->check(peic::cli::positive());
  app.add_flag("--no-ghost", no_ghost, "do not draw the controller's target");
  app.parse_or_exit(argc, argv);
  {
    int w = 0, h = 0;
    char tail = 0;
    if (std::sscanf(size.c_str(), "%dx%d%c", &w, &h, &tail) != 2) app.fail("--size: expected WxH, got '" + size + "'");
    render.width = w;
    render.height = h;
  }

  try {
    render.validate();
    video.validate();
    const Run run = find_run(run_arg, label);
    const std::string stem = (fs::path(run.dir) / run.label).string();
    if (out.empty()) out = stem + ".mp4";
    const std::string repo = peic::cli::data_root(repo_arg);

    // What the plant ran: its summary names the config and the MJCF.
    std::string mjcf, diverge_reason;
    double diverge_time = -1.0;
    const std::string summary_path = stem + ".plant.json";
    if (fs::exists(summary_path)) {
      nlohmann::json j;
      try {
        std::ifstream in(summary_path);
        j = nlohmann::json::parse(in);
      } catch (const nlohmann::json::exception& e) {
        throw peic::FileError(summary_path, std::string("not JSON: ") + e.what());
      }
      if (config.empty() && j.contains("config") && j["config"].is_string()) config = j["config"];
      if (j.contains("mjcf") && j["mjcf"].is_string()) mjcf = j["mjcf"];
      if (j.value("diverged", false) && j.contains("diverge_time_s") && j["diverge_time_s"].is_number()) {
        diverge_time = j["diverge_time_s"];
        if (j.contains("diverge_reason") && j["diverge_reason"].is_string()) diverge_reason = j["diverge_reason"];
      }
    }
    if (config.empty())
      throw peic::FileError(summary_path, fs::exists(summary_path)
                                               ? "names no config (an older peic_plant): give --config"
                                               : "missing: give the run's experiment config with --config");
    const peic::sim::PlantSetup setup = peic::sim::load_plant_setup(config);
    const peic::RobotDescription& rd = setup.run.description;
    if (!plant_model.empty()) mjcf = peic::cli::absolute(plant_model);
    if (mjcf.empty()) mjcf = peic::resolve_data_path(repo, setup.mjcf);
    const int N = rd.dof(), n = rd.num_actuated, m = N - n;

    // The true states, model coordinates.
    std::vector<std::string> truth_cols = {"t", "sequence"};
    for (int i = 0; i < N; ++i) truth_cols.push_back("q" + std::to_string(i + 1));
    const std::string truth_path = stem + ".truth.csv";
    const Eigen::MatrixXd truth =
        peic::gp::read_csv_columns(truth_path, truth_cols, peic::gp::NonFinite::kAllow);  // a run may diverge
    long rows = truth.rows();
    for (long r = 0; r < rows; ++r) {
      if (!std::isfinite(truth(r, 0)) || !std::isfinite(truth(r, 1)) || (r > 0 && !(truth(r, 0) > truth(r - 1, 0))))
        throw peic::FileError(truth_path, "row " + std::to_string(r + 2) + ": t or sequence is not an increasing number");
      if (!truth.row(r).allFinite()) {  // the simulation became non-finite: the video ends at the last finite state
        if (r == 0) throw peic::FileError(truth_path, "row 2: the first state is not finite");
        if (peic::cli::verbosity() >= 1)
          std::fprintf(stderr, "peic_replay: %s: the state is not finite from t = %.4f s: the video ends before it\n",
                       truth_path.c_str(), truth(r, 0));
        rows = r;
        break;
      }
    }

    // The controller's side, by sequence: e, and the target (q_a^d, q_u^e) of the ghost.
    const std::string merged_path = stem + ".csv";
    const bool have_merged = fs::exists(merged_path);
    std::unordered_map<long long, long> merged_row;  // by sequence
    Eigen::MatrixXd merged;
    if (have_merged) {
      std::vector<std::string> cols = {"sequence"};
      for (int i = 0; i < N; ++i) cols.push_back("e" + std::to_string(i + 1));
      for (int i = 0; i < n; ++i) cols.push_back("ref" + std::to_string(i + 1));
      for (int i = 0; i < m; ++i) cols.push_back("bem" + std::to_string(i + 1));
      merged = peic::gp::read_csv_columns(merged_path, cols, peic::gp::NonFinite::kAllow);
      for (long r = 0; r < merged.rows(); ++r) {
        const double s = merged(r, 0);
        if (s < 0 || s > 1e15 || s != std::floor(s))
          throw peic::FileError(merged_path, "row " + std::to_string(r + 2) + ": sequence is not a count");
        merged_row[static_cast<long long>(s)] = r;
      }
    } else if (peic::cli::verbosity() >= 1) {
      std::fprintf(stderr, "peic_replay: no %s: the video shows the time but not the tracking error\n",
                   merged_path.c_str());
    }

    const double t_first = truth(0, 0), t_last = truth(rows - 1, 0);
    if (from_opt->count() == 0) from = t_first;
    if (!(from >= t_first && from <= t_last))
      throw peic::Error("--from " + std::to_string(from) + " s: the run's states span " + std::to_string(t_first) +
                        " .. " + std::to_string(t_last) + " s");
    if (duration_opt->count() == 0) duration = t_last - from;
    if (from + duration > t_last + 1e-9)
      throw peic::Error("--from + --duration = " + std::to_string(from + duration) + " s: the run ends at " +
                        std::to_string(t_last) + " s");
    const long frames = std::max(1L, std::lround(duration * video.fps / speed));

    // The model to draw, its joints in model order.
    peic::sim::MjModelPtr model = peic::sim::load_mjcf(mjcf);
    peic::sim::MjDataPtr data = peic::sim::make_data(*model), ghost = peic::sim::make_data(*model);
    std::vector<int> qpos_adr;
    for (const std::string& name : rd.joints)
      qpos_adr.push_back(model->jnt_qposadr[peic::sim::joint_index(*model, name)]);
    auto pose = [&](mjData& d, const Eigen::VectorXd& q_model) {
      const Eigen::VectorXd theta = rd.to_joint(q_model);
      for (int i = 0; i < N; ++i) d.qpos[qpos_adr[static_cast<std::size_t>(i)]] = theta[i];
      mj_forward(model.get(), &d);
    };

    peic::render::OffscreenRenderer renderer(*model, render);
    peic::render::VideoWriter writer(out, render.width, render.height, video);
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_replay: %s: %ld frames (%.2f .. %.2f s of the run, %g fps, x%g) on %s\n",
                   out.c_str(), frames, from, from + duration, video.fps, speed, renderer.gl_renderer().c_str());
    const auto wall0 = std::chrono::steady_clock::now();
    std::vector<unsigned char> rgb;
    peic::render::Overlay overlay;
    std::string top_right = "run\t" + run.label;
    const std::string robot = rd.robot.empty() ? setup.run.robot : rd.robot;
    if (!robot.empty()) top_right += "\nrobot\t" + robot;
    long row = 0;
    Eigen::VectorXd q(N), target(N);
    for (long k = 0; k < frames; ++k) {
      const double t = from + static_cast<double>(k) * speed / video.fps;
      while (row + 1 < rows && truth(row + 1, 0) <= t + 1e-9) ++row;  // the state held at t
      for (int i = 0; i < N; ++i) q[i] = truth(row, 2 + i);
      pose(*data, q);
      const double seq = truth(row, 1);
      long mr = -1;
      if (const auto it = merged_row.find(static_cast<long long>(seq)); it != merged_row.end()) mr = it->second;
      overlay.top_left = "t\t" + fixed(truth(row, 0), 2).substr(1) + " s";
      bool with_ghost = false;
      if (mr >= 0) {
        for (int i = 0; i < N; ++i)
          overlay.top_left += "\ne" + std::to_string(i + 1) + (i < n ? " (q_a - q_a^d)" : " (q_u - q_u^e)") + "\t" +
                              fixed(merged(mr, 1 + i), 4) + " " + rd.unit(i);
        for (int i = 0; i < n; ++i) target[i] = merged(mr, 1 + N + i);
        for (int i = 0; i < m; ++i) target[n + i] = merged(mr, 1 + N + n + i);
        with_ghost = !no_ghost && target.allFinite();
        if (with_ghost) pose(*ghost, target);
      }
      overlay.top_right = top_right;
      if (diverge_time >= 0 && truth(row, 0) >= diverge_time - 1e-9)
        overlay.top_right += "\nDIVERGED at " + fixed(diverge_time, 2).substr(1) + " s" +
                             (diverge_reason.empty() ? "" : ": " + diverge_reason);
      overlay.bottom_left = "true state (MuJoCo)";
      if (with_ghost) overlay.bottom_left += "\nghost: target q_a^d, q_u^e";
      if (speed != 1.0) overlay.bottom_left += "\nspeed x" + fixed(speed, 2).substr(1);
      renderer.render(*data, with_ghost ? ghost.get() : nullptr, overlay, rgb);
      writer.write(rgb.data());
      if (peic::cli::verbosity() >= 1 && frames >= 100 && (k + 1) % (frames / 4) == 0 && k + 1 < frames)
        std::fprintf(stderr, "peic_replay: %ld/%ld frames\n", k + 1, frames);
    }
    writer.finish();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (peic::cli::verbosity() >= 1)
      std::fprintf(stderr, "peic_replay: wrote %s (%ld frames, %dx%d, %.1f s to render and encode)\n", out.c_str(),
                   frames, render.width, render.height, wall);
  } catch (const peic::Error& e) {
    std::fprintf(stderr, "peic_replay: %s\n", e.what());
    return 1;
  }
  return 0;
}
