#include "peic/control/error_bound.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "peic/core/error.hpp"
#include "peic/gp/gp_model.hpp"

namespace peic::control {
namespace {

void fail(const std::string& what) { throw Error("external_error_bound: " + what); }

/// Lyapunov matrix of one PD loop, A^T P + P A = -I, A = [[0, 1], [-kp, -kd]] (closed form).
struct Lyapunov2 {
  double p11, p12, p22;
  double pb() const { return std::hypot(p12, p22); }  // |P B|, B = (0, 1)
  double eig_min() const { return 0.5 * (p11 + p22) - std::hypot(0.5 * (p11 - p22), p12); }
  double eig_max() const { return 0.5 * (p11 + p22) + std::hypot(0.5 * (p11 - p22), p12); }
};
Lyapunov2 lyapunov2(double kp, double kd) {
  Lyapunov2 p;
  p.p12 = 1.0 / (2.0 * kp);
  p.p22 = (1.0 + 2.0 * p.p12) / (2.0 * kd);
  p.p11 = kp * p.p22 + kd * p.p12;
  return p;
}

std::string window(double a, double b) {
  std::ostringstream o;
  o << "t in [" << a << ", " << b << ") s";
  return o.str();
}

}  // namespace

void ErrorBoundOptions::validate() const {
  auto check = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw Error(std::string("ErrorBoundOptions.") + field + ": " + what);
  };
  check(std::isfinite(fit_from_s) && std::isfinite(fit_until_s) && fit_until_s > fit_from_s, "fit_until_s",
        "the fit window must be finite and non-empty (fit_until_s > fit_from_s)");
  check(std::isfinite(check_from_s) && std::isfinite(check_until_s) && check_until_s > check_from_s,
        "check_until_s", "the check window must be finite and non-empty (check_until_s > check_from_s)");
  check(std::isfinite(lemma1_term) && lemma1_term >= 0.0, "lemma1_term", "must be finite and >= 0");
  check(grid >= 1, "grid", "must be >= 1");
  check(min_samples >= 1, "min_samples", "must be >= 1");
}

PdImpulseL1 pd_impulse_l1(double kp, double kd) {
  if (!(std::isfinite(kp) && std::isfinite(kd) && kp > 0.0 && kd > 0.0))
    throw Error("pd_impulse_l1: kp and kd must be finite and > 0 (a stable PD loop)");
  // h(t), h'(t) of e'' + kd e' + kp e = delta, in closed form; |h|, |h'| integrated (trapezoid)
  const double disc = kd * kd - 4.0 * kp, sigma = 0.5 * kd;
  double slowest;
  auto h_at = [&](double t, double& h, double& hd) {
    if (disc < -1e-12 * kd * kd) {
      const double w = 0.5 * std::sqrt(-disc), ex = std::exp(-sigma * t);
      h = ex * std::sin(w * t) / w;
      hd = ex * (std::cos(w * t) - sigma / w * std::sin(w * t));
    } else if (disc > 1e-12 * kd * kd) {
      const double r1 = -sigma + 0.5 * std::sqrt(disc), r2 = -sigma - 0.5 * std::sqrt(disc);
      const double e1 = std::exp(r1 * t), e2 = std::exp(r2 * t);
      h = (e1 - e2) / (r1 - r2);
      hd = (r1 * e1 - r2 * e2) / (r1 - r2);
    } else {
      const double ex = std::exp(-sigma * t);
      h = t * ex;
      hd = (1.0 - sigma * t) * ex;
    }
  };
  slowest = disc > 1e-12 * kd * kd ? sigma - 0.5 * std::sqrt(disc) : sigma;
  const double T = 60.0 / slowest;  // e^-60: the tail is below any digit that matters
  const int steps = 400000;
  const double dt = T / steps;
  PdImpulseL1 r;
  double h0, hd0;
  h_at(0.0, h0, hd0);
  for (int k = 1; k <= steps; ++k) {
    double h1, hd1;
    h_at(k * dt, h1, hd1);
    r.h += 0.5 * dt * (std::abs(h0) + std::abs(h1));
    r.hdot += 0.5 * dt * (std::abs(hd0) + std::abs(hd1));
    h0 = h1;
    hd0 = hd1;
  }
  return r;
}

ErrorBoundReport external_error_bound(const ExternalErrorSeries& s, const std::vector<double>& kp0,
                                      const std::vector<double>& kd0, const ErrorBoundOptions& opt) {
  opt.validate();
  const int n = static_cast<int>(kp0.size());
  const Eigen::Index S = s.t.size();
  if (n < 1 || static_cast<int>(kd0.size()) != n) fail("kp0 and kd0 need one entry per actuated coordinate");
  for (const auto* M : {&s.e, &s.edot, &s.eddot})
    if (M->rows() != S || M->cols() != n)
      fail("e, edot and eddot must be " + std::to_string(S) + " x " + std::to_string(n) + " (samples x kp0 entries)");
  if (!s.t.allFinite() || !s.e.allFinite() || !s.edot.allFinite() || !s.eddot.allFinite())
    fail("the series has non-finite values: cut the run where it diverged");
  for (Eigen::Index k = 1; k < S; ++k)
    if (!(s.t[k] > s.t[k - 1])) fail("t must increase");

  ErrorBoundReport r;
  r.lemma1_term = opt.lemma1_term;
  r.perturbation = s.eddot;
  Eigen::VectorXd g2(n);
  r.l1.resize(n);
  double pb = 0.0, eig_min = std::numeric_limits<double>::infinity(), eig_max = 0.0;
  for (int i = 0; i < n; ++i) {
    r.perturbation.col(i) += kp0[i] * s.e.col(i) + kd0[i] * s.edot.col(i);  // eq. (26), actuated rows
    r.l1[i] = pd_impulse_l1(kp0[i], kd0[i]);
    g2[i] = r.l1[i].h * r.l1[i].h + r.l1[i].hdot * r.l1[i].hdot;
    const Lyapunov2 p = lyapunov2(kp0[i], kd0[i]);
    pb = std::max(pb, p.pb());
    eig_min = std::min(eig_min, p.eig_min());
    eig_max = std::max(eig_max, p.eig_max());
  }
  r.x_norm = (s.e.rowwise().squaredNorm() + s.edot.rowwise().squaredNorm()).cwiseSqrt();
  const Eigen::VectorXd o_norm = r.perturbation.rowwise().norm();

  std::vector<Eigen::Index> fit;
  for (Eigen::Index k = 0; k < S; ++k)
    if (s.t[k] >= opt.fit_from_s && s.t[k] < opt.fit_until_s) fit.push_back(k);
  if (static_cast<int>(fit.size()) < opt.min_samples)
    fail("the fit window " + window(opt.fit_from_s, opt.fit_until_s) + " has " + std::to_string(fit.size()) +
         " samples, fewer than " + std::to_string(opt.min_samples) + ": give a window inside the run");
  for (Eigen::Index k : fit) r.sup_perturbation_fit = std::max(r.sup_perturbation_fit, o_norm[k]);

  // L1 route: slopes a_i = lambda / (g_i sqrt(n)), so that sqrt(sum g_i^2 a_i^2) = lambda < 1 (small gain);
  // offsets b_i the smallest that hold on the fit window; X solves X^2 = sum g_i^2 (a_i X + b_i)^2.
  double best_x = std::numeric_limits<double>::infinity();
  Eigen::VectorXd a(n), b(n);
  for (int j = 0; j < opt.grid; ++j) {
    const double lambda = static_cast<double>(j) / opt.grid;
    for (int i = 0; i < n; ++i) {
      a[i] = lambda / (std::sqrt(g2[i]) * std::sqrt(static_cast<double>(n)));
      b[i] = 0.0;
      for (Eigen::Index k : fit) b[i] = std::max(b[i], std::abs(r.perturbation(k, i)) - a[i] * r.x_norm[k]);
    }
    const double A = 1.0 - lambda * lambda, B = (g2.array() * a.array() * b.array()).sum(),
                 C = (g2.array() * b.array().square()).sum();
    const double X = (B + std::sqrt(B * B + A * C)) / A;
    if (X < best_x) {
      best_x = X;
      r.slope = a;
      r.offset = b;
    }
  }
  r.x_bound = best_x;
  r.e_bound_each.resize(n);
  r.edot_bound_each.resize(n);
  for (int i = 0; i < n; ++i) {
    const double o = r.slope[i] * r.x_bound + r.offset[i];  // sup |O_i| inside the bound
    r.e_bound_each[i] = r.l1[i].h * o;
    r.edot_bound_each[i] = r.l1[i].hdot * o;
  }
  r.e_bound = r.e_bound_each.norm();
  r.edot_bound = r.edot_bound_each.norm();

  // Lyapunov route of the paper: ||O|| <= c1 ||x|| + c2 on the fit window, c1 in [0, 1 / (2 |PB|))
  r.lyapunov_pb = pb;
  const double scale = std::sqrt(eig_max / eig_min);
  r.lyapunov_x_bound = std::numeric_limits<double>::infinity();
  for (int j = 0; j < opt.grid; ++j) {
    const double c1 = static_cast<double>(j) / opt.grid / (2.0 * pb);
    double c2 = 0.0;
    for (Eigen::Index k : fit) c2 = std::max(c2, o_norm[k] - c1 * r.x_norm[k]);
    const double bound = scale * 2.0 * pb * c2 / (1.0 - 2.0 * pb * c1);
    if (bound < r.lyapunov_x_bound) {
      r.lyapunov_x_bound = bound;
      r.lyapunov_c1 = c1;
      r.lyapunov_c2 = c2;
    }
  }
  r.lyapunov_condition = 2.0 * pb * r.lyapunov_c1;
  r.lyapunov_lemma1_x_bound =
      scale * 2.0 * pb * (r.lyapunov_c2 + opt.lemma1_term) / (1.0 - 2.0 * pb * r.lyapunov_c1);

  // containment
  auto inside = [&](double from, double until, int& count) {
    int in = 0;
    count = 0;
    for (Eigen::Index k = 0; k < S; ++k) {
      if (!(s.t[k] >= from && s.t[k] < until)) continue;
      ++count;
      in += s.e.row(k).norm() <= r.e_bound && s.edot.row(k).norm() <= r.edot_bound;
    }
    return count ? static_cast<double>(in) / count : 0.0;
  };
  r.inside_fit = inside(opt.fit_from_s, opt.fit_until_s, r.fit_samples);
  r.inside_check = inside(opt.check_from_s, opt.check_until_s, r.check_samples);
  if (r.check_samples < opt.min_samples)
    fail("the check window " + window(opt.check_from_s, opt.check_until_s) + " has " +
         std::to_string(r.check_samples) + " samples, fewer than " + std::to_string(opt.min_samples) +
         ": give a window inside the run");

  std::ostringstream m;
  m.precision(3);
  m << "O_a of eq. (26) from the true states, gains at Sigma = 0; |O_i| <= a_i ||x|| + b_i fitted on "
    << window(opt.fit_from_s, opt.fit_until_s) << "; ultimate bound from the L1 norms of the PD loops' impulse "
    << "responses (small-gain fixed point, ||x|| <= " << r.x_bound << "); the paper's Lyapunov route (Q = I, "
    << "2|PB|c1 = " << r.lyapunov_condition << " < 1) gives ||x|| <= " << r.lyapunov_x_bound
    << ", and " << r.lyapunov_lemma1_x_bound << " with Lemma 1's GP term " << opt.lemma1_term
    << "; e_u left out; containment on " << window(opt.check_from_s, opt.check_until_s);
  r.method = m.str();
  return r;
}

double posterior_mean_rkhs_norm(const gp::GpChannel& ch) {
  const Eigen::Index M = ch.alpha.size();
  double q = 0.0;
  for (Eigen::Index i = 0; i < M; ++i)
    for (Eigen::Index j = 0; j < M; ++j)
      q += ch.alpha[i] * ch.alpha[j] * std::exp(-0.5 * (ch.basis.row(i) - ch.basis.row(j)).squaredNorm());
  return std::sqrt(std::max(q, 0.0) / ch.hyper.signal_var);
}

}  // namespace peic::control
