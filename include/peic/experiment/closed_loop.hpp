// The in-process closed loop (issue "Control", item 7): a MuJoCo plant
// stepped in lockstep with a controller at the control rate, physics at the
// MJCF timestep (rate/timestep substeps), zero-order hold on the input, the
// sensor model in between. The controller sees only SensorModel output; the
// log also keeps the true state, for evaluation only.
//
// Lives outside sim/ (which never includes control/) and outside the core
// (which never includes MuJoCo): target peic_experiment_lib.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "peic/control/controller.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/experiment/config.hpp"
#include "peic/sim/plant.hpp"
#include "peic/sim/sensors.hpp"

namespace peic::experiment {

/// A host stall as the plant process meets it: from t_start the controller
/// produces nothing for hold_periods + zero_periods periods; the plant holds the
/// last input for hold_periods, then its watchdog applies zero. The sensors keep
/// sampling (they run in the plant); the controller resumes on a fresh sample.
struct ControllerOutage {
  double t_start = 0.0;
  int hold_periods = 0;
  int zero_periods = 0;
};

struct RunOptions {
  double duration_s = 30.0;
  double rate_hz = 400.0;
  double balance_loss_limit = 0.3;          ///< |q_u| (model coordinates) beyond this ends the run (fell)
  Eigen::VectorXd q0;                       ///< initial angles, model coordinates (empty: zeros)
  Eigen::MatrixXd joint_from_model;         ///< J of theta = J q (empty: identity), from peic::RobotDescription
  std::vector<control::SumOfSines> excitation;  ///< optional input added to the controller's u (learning)
  /// Optional: the excitation's scale in [0, 1] at each step from the joint angles (theta, the
  /// plant's true ones: a user's eyes on the robot) and the controller's data (learning's
  /// back-off near a limit); the excitation applied is logged (RunLog::excitation).
  std::function<double(const Eigen::VectorXd& theta, const control::ControllerData& data)> excitation_scale;
  bool stop_on_failure = true;
  std::vector<ControllerOutage> outages;    ///< optional host stalls (robustness tests)
  /// Physics substeps of each period that still run on the previous input: the
  /// sample-to-actuation latency of a real-time loop (0: the input acts at once).
  int input_delay_substeps = 0;
};

/// The run options of an experiment: duration, rate, balance limit, initial_q, J.
RunOptions run_options(const ExperimentConfig& cfg);

/// One run, sampled at the control rate (row k = time k / rate). Every state
/// column is in MODEL coordinates q = J^-1 theta (q_meas = J^-1 of the
/// quantized, filtered joint encoders: what the controller saw).
struct RunLog {
  int n = 0, m = 0;
  Eigen::VectorXd t;
  Eigen::MatrixXd q_true, qd_true, qdd_true;  ///< evaluation only, never given to the controller
  Eigen::MatrixXd q_meas, qd_meas;            ///< what the controller saw
  Eigen::MatrixXd qa_ref;                     ///< q_a^d
  Eigen::MatrixXd qe;                         ///< BEM estimate qhat_u^e
  Eigen::MatrixXd u;                          ///< applied input
  Eigen::MatrixXd var;                        ///< GP variances (all channels)
  Eigen::MatrixXd qdd_cmd;                    ///< the controller's qdd* (0 while it was silent)
  Eigen::MatrixXd excitation;                 ///< the excitation added to u (after its back-off, before the clamp)
  Eigen::VectorXi bem_ok, saturated;
  int steps = 0;          ///< rows filled
  bool failed = false;    ///< lost balance or left the joint range
  double fail_time = -1;
  std::string fail_reason;
  long bem_failures = 0, bem_timeouts = 0, saturations = 0;
};

/// Physics substeps per control period; throws peic::Error (naming `who`)
/// unless the period is a whole multiple of the MJCF timestep.
int substeps_per_period(const sim::MujocoPlant& plant, double rate_hz, const std::string& who);
/// An empty log for K steps of n actuated and m unactuated coordinates.
RunLog make_run_log(int n, int m, int K);

/// What a run of `plant` and `sensors` under `opt` needs, checked (throws
/// peic::Error naming `who`): sizes, steps, substeps per period, the map
/// q = J^-1 theta, the input latency and the outages. start() resets the plant
/// to q0 at rest and the sensors.
struct RunSetup {
  RunSetup(const sim::MujocoPlant& plant, const sim::SensorModel& sensors, const RunOptions& opt,
           const std::string& who);
  int N, n, m, K, substeps;
  double T;  ///< control period
  bool mapped;
  Eigen::MatrixXd model_from_joint;  ///< J^-1 (empty when J = I)

  Eigen::VectorXd to_model(const Eigen::VectorXd& theta) const { return mapped ? Eigen::VectorXd(model_from_joint * theta) : theta; }
  RunLog make_log() const { return make_run_log(n, m, K); }
  /// opt.outages as control periods [begin, end), the watchdog's zero from zero_from.
  struct OutageWindow {
    int begin, zero_from, end;
  };
  std::vector<OutageWindow> outage_windows;
  /// At period k: 0 no outage, 1 the plant holds the last input, 2 it applies zero.
  int outage_at(int k) const;
  void start(sim::MujocoPlant& plant, sim::SensorModel& sensors, const RunOptions& opt) const;
};

/// Runs the loop; the plant is reset to q0 at rest. The sensor model works on
/// the joints (quantization of joint angles), the controller gets q = J^-1
/// theta_meas, qd = J^-1 thetad_meas; u goes unchanged to the actuated joints.
/// The balance check is on |q_u|, the joint-range check on the joints.
RunLog run_closed_loop(sim::MujocoPlant& plant, sim::SensorModel& sensors, control::BalanceController& controller,
                       const RunOptions& opt);

/// Table I's statistics of one error signal: mean, standard deviation (of the population)
/// and maximum of |e| per column over the rows with t_from <= t < t_end; NaN (undefined)
/// where no row is in the window. The one implementation: peic_closed_loop, the tests and
/// peic_experiment (through peic.error_stats) all use it.
struct AbsErrorStats {
  Eigen::VectorXd mean, std, max;
  int samples = 0;
};
AbsErrorStats abs_error_stats(const Eigen::VectorXd& t, const Eigen::MatrixXd& e, double t_from,
                              double t_end = std::numeric_limits<double>::infinity());

/// Mean and standard deviation of |e| per coordinate from t_from on:
/// e_a = q_a - q_a^d (true angles), e_u = q_u - qhat_u^e (true angle vs the
/// controller's BEM), as in the paper's Table I (abs_error_stats). A window without samples
/// (a run that failed before t_from) has samples = 0 and every statistic NaN: undefined, never 0.
struct ErrorStats {
  Eigen::VectorXd mean_abs_ea, std_abs_ea, max_abs_ea;
  Eigen::VectorXd mean_abs_eu, std_abs_eu, max_abs_eu;
  double max_abs_qu = 0.0;
  int samples = 0;  ///< rows in the window
  bool empty() const { return samples == 0; }
};
ErrorStats error_stats(const RunLog& log, double t_from = 0.0);

/// Writes the log as CSV (header line, one row per step).
void write_csv(const RunLog& log, const std::string& path);

}  // namespace peic::experiment
