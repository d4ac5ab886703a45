// A run recorded elsewhere -- on a real robot, or by peic's own LCM processes -- as the
// learning pipeline takes it (peic_learn --from-log): the same Savitzky-Golay qdd and
// H^e targets as a MuJoCo collection (learning.hpp), from what the robot's sensors gave.
#pragma once

#include <Eigen/Core>

#include <string>

#include "peic/core/robot.hpp"
#include "peic/experiment/closed_loop.hpp"

namespace peic::experiment {

/// Samples in joint coordinates (the robot's joint order): u row k is the input applied
/// from t_k to t_{k+1} (n actuated inputs); qd is empty when the record has no velocities.
struct RecordedRun {
  Eigen::VectorXd t;
  Eigen::MatrixXd q, qd, u;
  std::string source;  ///< the file, for messages
};

/// A CSV with a header row: t, q1..qN (joint coordinates), u1..un, and optionally
/// qd1..qdN (the velocity estimates the controller would see). Other columns are ignored.
/// Throws peic::FileError naming the file and the missing column.
RecordedRun read_recorded_csv(const std::string& path, int num_joints, int num_inputs);

/// The record as a RunLog in model coordinates (q = J^-1 theta): q_meas, qd_meas, u; t
/// from 0. Checks that the samples are uniform at rate_hz (each interval within 10 % of
/// the period: the Savitzky-Golay targets assume it) and finite; without velocities
/// qd_meas is the Savitzky-Golay first derivative (half window h, order). The true state
/// is unknown: q_true = q_meas and qdd_true NaN. Throws peic::FileError.
RunLog recorded_run_log(const RecordedRun& r, const RobotDescription& robot, double rate_hz, int half_window,
                        int order);

}  // namespace peic::experiment
