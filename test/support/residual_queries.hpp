// Every query path of a one-coordinate ResidualModel (x = (q, qd, qdd)), for the tests that
// check a model's queries do not allocate (with eigen_malloc_guard.hpp): predict,
// predict_mean, mean_channel for doubles and Jets, fix_inputs + mean_free with qdd free and
// with q free, at q = 0.1, qd = 0.4 and qdd = 250 (far beyond any test data) or xf = 300.
#pragma once

#include "peic/control/residual_model.hpp"

namespace peic::control::testing {

/// The sum of every result (finite when the model is).
inline double query_every_path(const ResidualModel& r, ResidualWorkspace& ws) {
  const double x[3] = {0.1, 0.4, 250.0};
  const int free_qdd[1] = {2}, free_q[1] = {0};
  const double xf[1] = {300.0};
  const Jet1 xj[3] = {Jet1(0.1), Jet1(0.4), Jet1(250.0)};
  VecNd mu, var;
  double g = 0.0, sum = 0.0;
  r.predict(ws, x, mu, var);
  sum += mu[0] + var[0];
  r.predict_mean(ws, x, mu);
  sum += mu[0] + r.mean_channel(ws, 0, x) + r.mean_channel(ws, 0, xj).a;
  r.fix_inputs(ws, x, free_qdd, 1, 0, 1);
  sum += r.mean_free(ws, 0, xf, &g);
  r.fix_inputs(ws, x, free_q, 1, 0, 1);
  sum += r.mean_free(ws, 0, x, &g);
  return sum;
}

}  // namespace peic::control::testing
