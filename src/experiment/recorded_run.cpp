#include "peic/experiment/recorded_run.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <vector>

#include "peic/core/error.hpp"
#include "peic/experiment/learning.hpp"
#include "peic/gp/csv.hpp"

namespace peic::experiment {
namespace {
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
}  // namespace

RecordedRun read_recorded_csv(const std::string& path, int N, int n) {
  const std::vector<std::string> header = gp::read_csv_header(path);
  const std::set<std::string> have(header.begin(), header.end());
  std::vector<std::string> cols = {"t"};
  for (int i = 1; i <= N; ++i) cols.push_back("q" + std::to_string(i));
  for (int i = 1; i <= n; ++i) cols.push_back("u" + std::to_string(i));
  int with_qd = 0;
  for (int i = 1; i <= N; ++i) with_qd += have.count("qd" + std::to_string(i)) ? 1 : 0;
  if (with_qd != 0 && with_qd != N)
    throw FileError(path, "has " + std::to_string(with_qd) + " of the " + std::to_string(N) +
                              " velocity columns qd1..qd" + std::to_string(N) + ": give all or none");
  if (with_qd)
    for (int i = 1; i <= N; ++i) cols.push_back("qd" + std::to_string(i));
  const Eigen::MatrixXd D = gp::read_csv_columns(path, cols);  // names a missing column
  RecordedRun r;
  r.source = path;
  r.t = D.col(0);
  r.q = D.middleCols(1, N);
  r.u = D.middleCols(1 + N, n);
  if (with_qd) r.qd = D.middleCols(1 + N + n, N);
  return r;
}

RunLog recorded_run_log(const RecordedRun& r, const RobotDescription& rd, double rate_hz, int half_window, int order) {
  const int N = rd.dof(), n = rd.num_actuated, K = static_cast<int>(r.t.size());
  if (r.q.cols() != N || r.u.cols() != n || r.q.rows() != K || r.u.rows() != K ||
      (r.qd.size() && (r.qd.cols() != N || r.qd.rows() != K)))
    throw FileError(r.source, "the record's sizes do not fit robot " + rd.robot + " (" + std::to_string(N) + " joints, " +
                                  std::to_string(n) + " inputs)");
  if (K < 2 * half_window + 2)
    throw FileError(r.source, std::to_string(K) + " samples: too few for the Savitzky-Golay window of " +
                                  std::to_string(2 * half_window + 1));
  const double T = 1.0 / rate_hz;
  for (int k = 0; k < K; ++k) {
    if (!std::isfinite(r.t[k]) || !r.q.row(k).allFinite() || !r.u.row(k).allFinite() ||
        (r.qd.size() && !r.qd.row(k).allFinite()))
      throw FileError(r.source, "sample " + std::to_string(k) + " (t = " + num(r.t[k]) +
                                    " s) is not finite: the targets need every sample");
    if (k > 0 && std::abs(r.t[k] - r.t[k - 1] - T) > 0.1 * T)
      throw FileError(r.source, "samples " + std::to_string(k - 1) + " and " + std::to_string(k) + " are " +
                                    num(r.t[k] - r.t[k - 1]) + " s apart, not the period " + num(T) +
                                    " s of rate_hz " + num(rate_hz) + " (a gap or another rate: record every period)");
  }
  RunLog log = make_run_log(n, N - n, K);
  log.steps = K;
  for (int k = 0; k < K; ++k) {
    log.t[k] = r.t[k] - r.t[0];
    log.q_meas.row(k) = rd.to_model(r.q.row(k).transpose()).transpose();
    if (r.qd.size()) log.qd_meas.row(k) = rd.to_model(r.qd.row(k).transpose()).transpose();
    log.u.row(k) = r.u.row(k);
  }
  if (!r.qd.size()) log.qd_meas = savgol_filter(log.q_meas, half_window, order, 1, T);
  log.q_true = log.q_meas;
  log.qd_true = log.qd_meas;
  log.qdd_true.setConstant(std::numeric_limits<double>::quiet_NaN());
  return log;
}

}  // namespace peic::experiment
