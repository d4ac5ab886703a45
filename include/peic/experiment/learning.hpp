// The learning pipeline (issue "Control", item 8; paper Sec. III-A):
//
//   1. collect: excite the MuJoCo plant with a sum-of-sines input and log what
//      the sensors give (quantized angles q, filtered velocities qd) and the
//      applied input u, at the control rate.
//        * open_loop: u = the excitation alone (only for a robot that stays in
//          range by itself; both robots here are inverted pendulums and fall);
//        * closed_loop: u = a stabilizing controller's u (excitation.stabilizer,
//          e.g. the physical-model EIC / PEIC) + the excitation, with the
//          controller tracking a collection reference (excitation.reference,
//          else the experiment's trajectory x reference_scale).
//   2. estimate qdd offline from the MEASURED angles with a centered
//      Savitzky-Golay filter (window savgol_window_s, order savgol_order); the
//      same filter (0th derivative) smooths u and q, so both sides of
//      D qdd + H = u see the same smoothing. The input applied over
//      [t_k, t_k+1) is u_k (ZOH), so the input matching qdd(t_k) is
//      (u_{k-1} + u_k) / 2.
//   3. targets H^e = u - Dbar qdd - Hbar (u = 0 on the unactuated rows) for the
//      experiment's nominal model; GP inputs x = (q_meas, qd_meas, qdd_sg)
//      (model coordinates, 3 dof entries) -- q and qd exactly what the
//      controller sees, qdd the estimated actual acceleration (the controller
//      queries with its commanded acceleration, which the closed loop makes
//      the actual one up to the model error: learned inverse dynamics).
//      qdd_inputs (per channel ARD mask, lengthscale -> infinity): "auto" (default):
//      every channel depends on qdd_a only. On the data qdd_u is a function of
//      (q, qd, qdd_a) (eq. (2b)), and H_u^e = -Dbar_u qdd - Hbar_u is an exact
//      function of x when qdd_u is an input: the GP learns that identity and
//      S^gp_u collapses to 0 = 0 (measured: BEM undetermined). "own": the H_u^e
//      channels use qdd_u instead (n = m only); "all": the paper's literal x.
//   4. subsample (uniformly in time, max_points rows), fit with peic::gp (exact,
//      sod or vfe with num_basis basis points per channel), save a .gpm.
//
// The simulator's true state is logged for evaluation only (the q_true, qdd_true
// columns of the RunLog); it is used here solely to REPORT the accuracy of the
// Savitzky-Golay estimate (LearningReport::qdd_rms_error), never for training.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "peic/experiment/config.hpp"
#include "peic/dynamics/model.hpp"
#include "peic/experiment/closed_loop.hpp"
#include "peic/gp/gp_model.hpp"
#include "peic/gp/train.hpp"

namespace peic::experiment {

// ---- Savitzky-Golay ---------------------------------------------------------

/// Weights c of the centered Savitzky-Golay filter of 2 half_window + 1 samples,
/// polynomial order `order`, derivative `deriv`, sample period dt:
/// y^(deriv)(t_k) ~ sum_{j=-h}^{h} c_{j+h} y_{k+j}. Exact for polynomials of
/// degree <= order. Throws peic::Error unless deriv <= order < 2 half_window + 1.
Eigen::VectorXd savgol_coefficients(int half_window, int order, int deriv, double dt);

/// The filter applied to every column of Y (rows = samples). Rows closer than
/// half_window to either end are left at zero (not estimated).
Eigen::MatrixXd savgol_filter(const Eigen::MatrixXd& Y, int half_window, int order, int deriv, double dt);

/// Half window in samples for a window of window_s seconds at rate_hz (>= order/2 + 1).
int savgol_half_window(double window_s, double rate_hz, int order);

// ---- data -------------------------------------------------------------------

/// The data set of one collection run, all rows usable (edges and transient dropped).
struct LearningData {
  Eigen::VectorXd t;       ///< sample times [s]
  Eigen::MatrixXd X;       ///< inputs x = (q_meas, qd_meas, qdd_sg), rows = samples, 3 dof columns
  Eigen::MatrixXd Y;       ///< targets H^e, dof columns (H_a^e first, then H_u^e)
  Eigen::MatrixXd qdd_true;  ///< evaluation only: the simulator's qdd at the same rows (diagnostics)
  std::vector<std::string> input_names, output_names;
};

struct TargetOptions {
  double rate_hz = 400.0;
  double savgol_window_s = 0.05;
  int savgol_order = 3;
  double settle_s = 1.0;     ///< drop t < settle_s (start transient)
  double drop_before_failure_s = 0.5;  ///< a failed run: drop the last samples before the failure
};

/// Step 2 + 3 from a log: X = (q_meas, qd_meas, qdd_sg), Y = H^e for `nominal`.
LearningData make_training_data(const RunLog& log, const DynamicsModel& nominal, const TargetOptions& opt);

/// Rows of d picked uniformly in time, at most max_rows of them.
LearningData subsample(const LearningData& d, int max_rows);

// ---- the pipeline -----------------------------------------------------------

struct LearnOptions {
  double duration_s = -1.0;  ///< collection length (<= 0: excitation.duration_s)
  std::uint64_t seed = 1;    ///< GP restarts / subset selection
  /// Collection plant: another MJCF of the same robot (absolute path, or relative to
  /// repo_root); empty: the config's plant.mjcf. The stabilizer runs on it too.
  std::string plant_model;
  std::function<void(const std::string&)> log;  ///< progress (optional)
};

struct LearningReport {
  RunLog collection;          ///< the collection run (model coordinates)
  LearningData data;          ///< every usable row
  LearningData train;         ///< the rows given to gp::fit
  gp::GpModel model;
  int half_window = 0;        ///< Savitzky-Golay half window [samples]
  std::vector<std::vector<int>> qdd_used;  ///< per channel: the coordinates whose qdd enters it
  Eigen::VectorXd qdd_rms_error;  ///< diagnostics: RMS(qdd_sg - qdd_true) per coordinate (evaluation only)
  Eigen::VectorXd qdd_rms;        ///< RMS(qdd_true) per coordinate, for scale
  Eigen::VectorXd fit_rms_error;  ///< RMS(mu(x) - H^e) per channel over ALL usable rows
  Eigen::VectorXd target_rms;     ///< RMS(H^e) per channel
  double collect_seconds = 0.0, train_seconds = 0.0;  ///< wall time
};

/// Step 1 only: the collection run of an experiment config with an excitation section.
RunLog collect(const ExperimentConfig& cfg, const std::string& repo_root, double duration_s = -1.0);

/// The whole pipeline for one experiment config (robot, nominal model, excitation).
/// Throws peic::Error / FileError with a clear message (no excitation section,
/// stabilizer for another robot, too little data, ...).
LearningReport learn(const ExperimentConfig& cfg, const std::string& repo_root, const LearnOptions& opt = {});

/// Lengthscale reported for an input masked by mask_inputs (its weight sqrt(W_i) is exactly 0).
inline constexpr double kMaskedLengthscale = 1e12;
/// The model with `inputs` given zero weight in every channel (ARD lengthscale -> infinity).
/// Each of those columns must have been constant in the training data.
gp::GpModel mask_inputs(const gp::GpModel& model, const std::vector<int>& inputs);

/// The nominal model named by the config's controller.nominal (model: nominal | gp).
std::unique_ptr<DynamicsModel> nominal_model_of(const ExperimentConfig& cfg);

/// The gp::fit options the excitation section asks for.
gp::FitOptions fit_options(const ExperimentConfig& cfg, std::uint64_t seed);

}  // namespace peic::experiment
