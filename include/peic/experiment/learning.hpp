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
//   4. hold out every `every`-th block of `block_s` seconds of the usable rows
//      (excitation.validation; holdout_split below), subsample the rest
//      (uniformly in time, max_points rows), fit with peic::gp (exact, sod or vfe
//      with num_basis basis points per channel).
//   5. validate: each channel's RMS error on the held-out rows relative to its RMS
//      target there. A channel beyond its bound is refit with another seed (another
//      hyperparameter subset, hence other inducing inputs) and one more restart, up
//      to `attempts` fits; a channel still beyond it makes learn() throw
//      FitRefused. The model returned is the validated one, trained on the
//      training rows only: the error reported is the error of the model written.
//
// The simulator's true state is logged for evaluation only (the q_true, qdd_true
// columns of the RunLog); it is used here solely to REPORT the accuracy of the
// Savitzky-Golay estimate (LearningReport::qdd_rms_error), never for training.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "peic/core/error.hpp"
#include "peic/experiment/config.hpp"
#include "peic/dynamics/model.hpp"
#include "peic/experiment/closed_loop.hpp"
#include "peic/gp/gp_model.hpp"
#include "peic/gp/local.hpp"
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

/// The rows `rows` of d (in that order).
LearningData select_rows(const LearningData& d, const std::vector<int>& rows);

/// A split of the usable rows into training and held-out (validation) rows.
struct HoldoutSplit {
  std::vector<int> train;       ///< row indices, increasing
  std::vector<int> validation;  ///< row indices, increasing
  int guard_rows = 0;           ///< rows in neither set (next to a held-out block)
  int blocks = 0;               ///< held-out blocks with at least one row
};

/// Contiguous time blocks: the rows with t in block b = floor((t - t_0) / block_s)
/// are held out when b % every == every - 1 (the first block is always trained on).
/// Rows within guard_s of a held-out row and not held out themselves are in neither
/// set (their Savitzky-Golay windows would share samples with held-out rows).
/// t must be increasing. Throws peic::Error for block_s <= 0, every < 2, guard_s < 0.
HoldoutSplit holdout_split(const Eigen::VectorXd& t, double block_s, int every, double guard_s);

/// RMS(mu(x) - y) per channel of `model` over the rows of d.
Eigen::VectorXd rms_error(const gp::GpModel& model, const LearningData& d);
Eigen::VectorXd rms_error(const gp::LocalGpModel& model, const LearningData& d);

// ---- the pipeline -----------------------------------------------------------

/// Default LearnOptions::min_validation_blocks: with 1 s of every 5 s, 20 s of usable rows.
inline constexpr int kMinValidationBlocks = 4;

struct LearnOptions {
  double duration_s = -1.0;  ///< collection length (<= 0: excitation.duration_s)
  std::uint64_t seed = 1;    ///< GP restarts / subset selection (attempt a uses seed + a kRefitSeedStride)
  /// Overrides excitation.validation.max_error when not empty (one value or one per channel).
  std::vector<double> max_validation_error;
  int attempts = 0;          ///< > 0: overrides excitation.validation.attempts
  /// Fewer held-out blocks than this: the model is refused before any fit (FitRefused).
  /// 1-2 s of held-out data did not tell the leg fits that fell from those that held
  /// (configs/README.md, "Held-out validation"). >= 1.
  int min_validation_blocks = kMinValidationBlocks;
  /// Collection plant: another MJCF of the same robot (absolute path, or relative to
  /// repo_root); empty: the config's plant.mjcf. The stabilizer runs on it too.
  std::string plant_model;
  /// A recorded run (recorded_run.hpp: a real robot's log, or peic's LCM log) in place of the
  /// MuJoCo collection: the same targets, split, fit and validation on its samples.
  std::optional<RunLog> recorded;
  std::function<void(const std::string&)> log;  ///< progress (optional)
  /// Rounds (> 1: bootstrap, below): round 1 collects under the stabilizer, round r > 1 under the
  /// experiment's own controller with round r - 1's validated GP; each round relearns on every
  /// episode so far and is validated. 1: the single collection above.
  int rounds = 1;
  /// Per round: episodes from rest, each ending at a joint or balance limit (on hardware a user
  /// catches the robot and starts again), until the usable data reach excitation.duration_s.
  int max_episodes = 40;
};

// Rounds (LearnOptions::rounds > 1). Where the model-based stabilizer cannot hold the plant
// under the excitation, collect with what holds: many short episodes from rest (each with the
// excitation's phases drawn anew, so the episodes differ), the excitation backing off near a limit
// (kBackoffMargin: its scale falls linearly from 1 at half the margin left -- of a joint's range,
// of |q_u| and of the BEM error |e_u| against the balance limit -- to 0 at the limit; recorded in
// RunLog::excitation), every episode's last kEpisodeDropBeforeFailure s before a failure dropped.
// Then collect again under the learned controller (what a user on hardware does next) and relearn.
// Every round's refit is validated on held-out data, and in closed loop: the next round's
// collection runs under it, and a model is returned only once a collection under it ran its whole
// duration (then the rounds end). A refit that fails its held-out validation keeps the model
// before it for the next round's check; no model passing its closed-loop check within `rounds`
// rounds refuses (FitRefused).
inline constexpr double kBackoffMargin = 0.5;
inline constexpr double kEpisodeDropBeforeFailure = 0.2;

/// One round of LearnOptions::rounds.
struct RoundReport {
  int round = 0;
  std::string controller;          ///< what collected: the stabilizer, or the law with round r - 1's GP
  int episodes = 0, failed_episodes = 0;
  double seconds = 0.0;            ///< collected (plant time)
  bool completed = false;          ///< the round's last episode ran its whole duration
  double mean_excitation_scale = 1.0;  ///< the back-off's mean scale over the round's samples
  Eigen::VectorXd validation_error;    ///< of the round's refit (relative, per channel)
  bool accepted = false;
};

/// Seed step between fit attempts (a prime, apart from gp::fit's channel stride 7919).
inline constexpr std::uint64_t kRefitSeedStride = 104729;

/// Held-out validation of one fit: what was measured and what was decided.
struct ValidationReport {
  double block_s = 0.0;
  int every = 0;
  int train_rows = 0, validation_rows = 0, guard_rows = 0;  ///< of the usable rows
  int blocks = 0, min_blocks = 0;   ///< held-out blocks, and the fewest accepted
  Eigen::VectorXd bound;            ///< per channel, relative RMS error
  Eigen::VectorXd target_rms;       ///< RMS(H^e) per channel over the held-out rows
  /// Per attempt (outer), per channel: relative validation error of that attempt's fit
  /// (NaN: the channel had passed before and was not refit).
  std::vector<Eigen::VectorXd> attempt_errors;
  Eigen::VectorXd error;            ///< relative validation error of the channels kept (refused: their best)
  Eigen::VectorXi attempts;         ///< fits per channel
  std::vector<std::uint64_t> seed;  ///< the seed of each channel's kept fit
  bool accepted = false;
};

/// learn() found a channel beyond its validation bound after every attempt. what()
/// is the user-facing paragraph; report() holds the measurements.
class FitRefused : public Error {
 public:
  FitRefused(const std::string& what, ValidationReport report) : Error(what), report_(std::move(report)) {}
  const ValidationReport& report() const { return report_; }

 private:
  ValidationReport report_;
};

struct LearningReport {
  RunLog collection;          ///< the collection run (model coordinates)
  LearningData data;          ///< every usable row
  LearningData train;         ///< the rows given to gp::fit (a subsample of the training rows)
  LearningData validation;    ///< the held-out rows (never trained on)
  ValidationReport validation_report;
  gp::GpModel model;
  /// excitation.experts > 1: local GP experts with model's hyperparameters (gp/local.hpp);
  /// what peic_learn writes then. Its relative validation error per channel beside.
  std::shared_ptr<const gp::LocalGpModel> local;
  Eigen::VectorXd local_validation_error;
  int half_window = 0;        ///< Savitzky-Golay half window [samples]
  std::vector<std::vector<int>> qdd_used;  ///< per channel: the coordinates whose qdd enters it
  Eigen::VectorXd qdd_rms_error;  ///< diagnostics: RMS(qdd_sg - qdd_true) per coordinate (evaluation only)
  Eigen::VectorXd qdd_rms;        ///< RMS(qdd_true) per coordinate, for scale
  Eigen::VectorXd fit_rms_error;  ///< RMS(mu(x) - H^e) per channel over the training rows (not held out)
  Eigen::VectorXd target_rms;     ///< RMS(H^e) per channel over all usable rows
  double collect_seconds = 0.0, train_seconds = 0.0;  ///< wall time
  std::vector<RoundReport> rounds;  ///< LearnOptions::rounds > 1
};

/// The GP of a learned report refit on its training rows (rep.train, the same qdd masks) with
/// rep.model's hyperparameters held fixed and M inducing points per channel chosen from the
/// rows (gp::fit without optimization): M changes, the kernel does not. Needs every channel on
/// the same inputs (qdd_inputs auto or all); throws peic::Error otherwise.
gp::GpModel refit(const LearningReport& rep, const ExperimentConfig& cfg, int M, std::uint64_t seed = 1);
/// The same as K local experts over regions of (q, qd) (gp::fit_local), M inducing points each,
/// L blended per query. What learn() builds for excitation.experts > 1.
gp::LocalGpModel refit_local(const LearningReport& rep, const ExperimentConfig& cfg, int M, int K, int L,
                             std::uint64_t seed = 1);

/// Step 1 only: the collection run of an experiment config with an excitation section.
RunLog collect(const ExperimentConfig& cfg, const std::string& repo_root, double duration_s = -1.0);

/// The whole pipeline for one experiment config (robot, nominal model, excitation).
/// Throws peic::Error / FileError with a clear message (no excitation section,
/// stabilizer for another robot, too little data, ...) and FitRefused when a
/// channel's validation error stays beyond its bound.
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

/// The validation bound per channel (dof entries) from excitation.validation.max_error
/// or `override_bounds` (one value or dof values; each finite and >= 0; else peic::Error).
Eigen::VectorXd validation_bounds(const ExperimentConfig& cfg, const std::vector<double>& override_bounds);

}  // namespace peic::experiment
