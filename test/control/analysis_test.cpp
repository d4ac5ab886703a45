// Analysis tools: SVD coordinates of eqs. (7)-(8), conditions C1-C4 with the
// paper's verdicts (Sec. III-B, V), Lemma 1, and the linearized-pole check
// behind the gains in configs/ (configs/README.md).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>

#include "peic/control/analysis.hpp"
#include "peic/dynamics/nominal_models.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "peic/dynamics/urdf_loader.hpp"
#include "peic/core/robot.hpp"

namespace peic::control {
namespace {

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd x(v.size());
  int i = 0;
  for (double e : v) x[i++] = e;
  return x;
}

TEST(Conditions, PaperVerdictsFurutaN1) {
  NominalFurutaN1 m;
  const ConditionReport r = check_conditions(m, vec({-1.5, -0.5}), vec({1.5, 0.5}), 5.0);
  EXPECT_TRUE(r.c1 && r.c2 && r.c3 && r.c4) << r.summary();
  EXPECT_TRUE(r.kernel_trivial);
  EXPECT_FALSE(r.inertia_constant);
}

TEST(Conditions, PaperVerdictsFurutaN2) {
  NominalFurutaN2 m;
  const ConditionReport r = check_conditions(m, vec({-1.5, -0.5}), vec({1.5, 0.5}), 5.0);
  // constant Dbar, but n = m = 1: ker Dbar_ua = {0} and C4 holds automatically (Sec. V)
  EXPECT_TRUE(r.c1 && r.c2 && r.c3 && r.c4) << r.summary();
  EXPECT_TRUE(r.inertia_constant);
}

TEST(Conditions, PaperVerdictsLegNominal) {
  NominalLeg m;
  const ConditionReport r = check_conditions(m, vec({-1, -0.8, -0.5}), vec({1, 0.8, 0.5}), 5.0, {1});
  EXPECT_TRUE(r.c1 && r.c2 && r.c3) << r.summary();
  EXPECT_FALSE(r.c4) << r.summary();  // q_u depends on both actuated accelerations: EIC leaves p_a2 uncontrolled
  EXPECT_TRUE(r.c4_with_partition) << r.summary();  // PEIC with q_au = theta2
}

// eq. (12b): the direction V_2 is in ker(D_ua), so D_ua V_2 = 0.
TEST(Svd, SecondColumnOfVSpansTheKernel) {
  NominalLeg m;
  VecNd q(3);
  q << 0.2, 0.3, -0.1;
  const CouplingSvd s = coupling_svd(m, q);
  MatNd D;
  m.mass(q, D);
  const Eigen::MatrixXd Dua = D.block(2, 0, 1, 2);
  EXPECT_LT((Dua * s.V.col(1)).norm(), 1e-12);
  EXPECT_NEAR((Dua * s.V.col(0)).norm(), s.sigma[0], 1e-12);
  const Eigen::VectorXd pa = actuated_in_svd_coordinates(m, q);
  EXPECT_NEAR(pa.norm(), q.head(2).norm(), 1e-12);  // V orthogonal
}

// The sign convention makes p_a a continuous time series: along a path of the leg, V_1 is
// Dbar_ua^T / |Dbar_ua| (its entries sum >= 0 here), V_2 its rotation by +90 degrees (det V = +1),
// and D_ua = U Lambda V^T still holds.
TEST(Svd, SignsAreFixedAlongAPath) {
  NominalLeg m;
  VecNd q(3);
  Eigen::VectorXd last;
  for (int k = 0; k <= 100; ++k) {
    const double s = 0.01 * k;
    q << 0.5 * std::sin(3 * s), -0.4 + 0.8 * s, 0.3 * std::cos(2 * s);
    const CouplingSvd svd = coupling_svd(m, q);
    MatNd D;
    m.mass(q, D);
    const Eigen::MatrixXd Dua = D.block(2, 0, 1, 2);
    const Eigen::Vector2d v1 = Dua.row(0).transpose() / Dua.norm();
    EXPECT_LT((svd.V.col(0) - v1).norm(), 1e-12) << k;
    EXPECT_LT((svd.V.col(1) - Eigen::Vector2d(-v1[1], v1[0])).norm(), 1e-12) << k;
    Eigen::MatrixXd Lambda = Eigen::MatrixXd::Zero(1, 2);
    Lambda(0, 0) = svd.sigma[0];
    EXPECT_LT((svd.U * Lambda * svd.V.transpose() - Dua).norm(), 1e-12) << k;
    const Eigen::VectorXd pa = actuated_in_svd_coordinates(m, q);
    if (k > 0) {
      EXPECT_LT((pa - last).norm(), 0.05) << k;  // no sign flip between neighbouring states
    }
    last = pa;
  }
  // m = 2 of n = 3: each row-space column sums >= 0, det V = +1, and U Lambda V^T = D_ua
  Eigen::MatrixXd Dua(2, 3);
  Dua << 0.3, -0.5, 0.1, -0.2, 0.1, 0.4;
  const CouplingSvd svd = coupling_svd(Dua);
  EXPECT_GE(svd.V.col(0).sum(), 0.0);
  EXPECT_GE(svd.V.col(1).sum(), 0.0);
  EXPECT_NEAR(svd.V.determinant(), 1.0, 1e-12);
  EXPECT_LE(svd.sigma[0], svd.sigma[1]);
  Eigen::MatrixXd Lambda = Eigen::MatrixXd::Zero(2, 3);
  Lambda.leftCols(2) = svd.sigma.asDiagonal();
  EXPECT_LT((svd.U * Lambda * svd.V.transpose() - Dua).norm(), 1e-12);
  EXPECT_LT((Dua * svd.V.col(2)).norm(), 1e-12);
}

TEST(Lemma1, BoundScalesWithStd) {
  const double k = lemma1_kappa(1.0, 0.5, 1e-3, 400, 0.95);
  EXPECT_GT(k, std::sqrt(2.0));
  EXPECT_NEAR(lemma1_error_bound(vec({k}), vec({0.04})), 0.2 * k, 1e-12);
  EXPECT_NEAR(lemma1_error_bound(vec({k, k}), vec({0.01, 0.0})), 0.1 * k, 1e-12);
}

}  // namespace
}  // namespace peic::control

namespace peic::control {
namespace {

struct Robot {
  std::unique_ptr<DynamicsModel> model;
};

std::unique_ptr<PhysicalModel> physical(const std::string& robot) {
  const RobotDescription rd = robot_description(robot);
  const std::vector<std::string> act(rd.joints.begin(), rd.joints.begin() + rd.num_actuated);
  const std::vector<std::string> un(rd.joints.begin() + rd.num_actuated, rd.joints.end());
  return make_physical_model(std::string(PEIC_SOURCE_DIR) + "/models/" + robot + "/" + robot + ".urdf", act, un,
                             rd.drives, "", rd.joint_from_model);
}

ControllerConfig pd_config(int n, double kp1, double kd1, double kp2, double kd2, double rate) {
  ControllerConfig c;
  c.reference = Trajectory::zero(n);
  c.gains.kp1.assign(n, {kp1, 0, kp1, kp1});
  c.gains.kd1.assign(n, {kd1, 0, kd1, kd1});
  c.gains.kp2 = {{kp2, 0, kp2, kp2}};
  c.gains.kd2 = {{kd2, 0, kd2, kd2}};
  c.u_max = VecNd::Constant(n, 1e9);
  c.rate_hz = rate;
  c.balance_coords = {n - 1};
  c.bem.time_budget_s = 0;
  return c;
}

void print(const char* what, const LinearizedLoop& L) {
  std::printf("%s: max Re(s) = %.3f, spectral radius (ZOH + velocity filter) = %.4f\n  poles:", what,
              L.max_real_pole, L.spectral_radius);
  for (int i = 0; i < L.poles.size(); ++i) std::printf(" (%.2f%+.2fj)", L.poles[i].real(), L.poles[i].imag());
  std::printf("\n");
}

/// The sampled loop's largest-modulus pole z as s = ln(z) * rate.
std::complex<double> worst_sampled_pole(const LinearizedLoop& L, double rate) {
  int k = 0;
  L.poles_discrete.cwiseAbs().maxCoeff(&k);
  return std::log(L.poles_discrete[k]) * rate;
}

// The paper's Furuta gains on the catalog physical model: stable, also
// sampled at 400 Hz with the 50 Hz derivative filter.
TEST(Poles, FurutaPaperGainsStable) {
  auto m = physical("furuta");
  RobotModel rm(*m);
  EicController c(rm, pd_config(1, 10, 3, 1000, 100, 400));
  const LinearizedLoop L = linearize_closed_loop(*m, c, VecNd::Zero(2), 400, 50);
  print("furuta EIC (10, 3, 1000, 100) @400 Hz", L);
  EXPECT_TRUE(L.stable_continuous());
  EXPECT_TRUE(L.stable_discrete());
}

// Leg in model coordinates q3 = absolute top-link angle (RobotDescription J).
// The "true-parameter" plant: the link masses/COMs/inertias, damping and
// armature of models/leg/leg.xml on the URDF geometry (Coulomb friction, being
// nonlinear, is left out of the linear check).
std::unique_ptr<PhysicalModel> leg_true_parameters() {
  const RobotDescription rd = robot_description("leg");
  const RigidBodyChain src = load_urdf_chain(std::string(PEIC_SOURCE_DIR) + "/models/leg/leg.urdf");
  RigidBodyChain chain;
  for (int i = 0; i < 3; ++i) {
    RigidBody b = src.body(i);
    if (i == 0) { b.mass = 1.12; b.inertia_com *= 1.12; b.damping = 0.07; }
    if (i == 1) { b.mass = 0.72; b.com.z() = 0.095; b.inertia_com *= 0.9; b.damping = 0.07; }
    if (i == 2) { b.mass = 2.16; b.com.z() = 0.141; b.inertia_com *= 1.08; b.damping = 2.8e-3; }
    chain.add_body(b);
  }
  chain.set_source("leg.xml parameters");
  DriveParameters yaw, hip;
  yaw.armature = 4e-3;
  hip.armature = 3e-3;
  return std::make_unique<PhysicalModel>(chain, std::vector<std::string>{"yaw", "hip"},
                                         std::vector<std::string>{"top"}, std::vector<DriveParameters>{yaw, hip},
                                         "leg-true-parameters", rd.joint_from_model);
}

ControllerConfig leg_config(double kp_aa, double kd_aa, double kp_au, double kd_au, double kp2, double kd2) {
  ControllerConfig c = pd_config(2, kp_aa, kd_aa, kp2, kd2, 200);
  c.gains.kp1[1] = {kp_au, 0, kp_au, kp_au};
  c.gains.kd1[1] = {kd_au, 0, kd_au, kd_au};
  c.balance_coords = {1};
  return c;
}

TEST(Poles, LegModelCoordinatesAreTheAbsoluteTopAngle) {
  const RobotDescription rd = robot_description("leg");
  Eigen::MatrixXd J(3, 3);
  J << 1, 0, 0, 0, 1, 0, 0, -1, 1;
  EXPECT_EQ(rd.joint_from_model, J);
  EXPECT_LT((rd.model_from_joint * J - Eigen::MatrixXd::Identity(3, 3)).norm(), 1e-15);
  Eigen::VectorXd th(3);
  th << 0.1, 0.2, -0.05;  // joints: yaw, hip, top (relative)
  EXPECT_NEAR(rd.to_model(th)[2], 0.15, 1e-15);  // absolute top angle = hip + top
  EXPECT_EQ(robot_description("furuta").joint_from_model, Eigen::MatrixXd::Identity(2, 2));
}

// The paper's leg gains (15, 3, 25, 5.5) are unstable on this leg (top link
// m g lc / (I + m lc^2) = 49 s^-2, RHP zero near 7 rad/s); so are internal loops
// 2x and 4x faster at the paper's damping. With e2 the q_au error, the
// exact-model zero dynamics are s^4 + (kd2 - a kp2 kd1) s^3 + kp2 (1 - a kp1) s^2
// + kp2 kd1 s + kp2 kp1 (a = D33 / (m g lc)): the gains of configs/leg_*.yaml
// place them near s = -10 and are stable at 200 Hz with ZOH and the 50 Hz
// velocity filter, on the design model and on the true-parameter plant, at every
// corner of the variance schedule.
TEST(Poles, LegPaperGainsUnstableConfiguredGainsStable) {
  auto m = physical("leg");
  auto truth = leg_true_parameters();
  ASSERT_TRUE(m->has_coordinate_map());
  RobotModel rm(*m);
  for (double s : {1.0, 2.0, 4.0}) {  // paper's gains, internal loop s times faster (same damping ratio)
    PeicController c(rm, leg_config(15, 3, 15, 3, 25 * s * s, 5.5 * s));
    const LinearizedLoop L = linearize_closed_loop(*m, c, VecNd::Zero(3), 200, 50);
    char what[96];
    std::snprintf(what, sizeof what, "leg PEIC paper (15, 3, %g, %g) @200 Hz", 25 * s * s, 5.5 * s);
    print(what, L);
    EXPECT_FALSE(L.stable_continuous()) << what;
    EXPECT_FALSE(L.stable_discrete()) << what;
  }
  // configs/leg_*.yaml: q_aa (50 + 20 S, 14 + 10 S), q_au (12.5, 5), internal (800 + 20 S, 120 + 10 S), S in [0, 1]
  for (double sa : {0.0, 1.0}) {
    for (double su : {0.0, 1.0}) {
      PeicController c(rm, leg_config(50 + 20 * sa, 14 + 10 * sa, 12.5, 5, 800 + 20 * su, 120 + 10 * su));
      const LinearizedLoop L = linearize_closed_loop(*m, c, VecNd::Zero(3), 200, 50);
      const LinearizedLoop Lt = linearize_closed_loop(*truth, c, VecNd::Zero(3), 200, 50);
      char what[96];
      std::snprintf(what, sizeof what, "leg PEIC configured, Sigma_a = %g, Sigma_u = %g", sa, su);
      print(what, L);
      print("  ... on the true-parameter plant", Lt);
      EXPECT_TRUE(L.stable_continuous() && L.stable_discrete()) << what;
      EXPECT_TRUE(Lt.stable_continuous() && Lt.stable_discrete()) << what;
      if (sa == 0.0 && su == 0.0) {  // the physical-model controller: margin, every mode decays >= 1.5 1/s
        EXPECT_LT(L.max_real_pole, -5.0);
        EXPECT_LT(Lt.max_real_pole, -1.4);
        EXPECT_LT(L.spectral_radius, std::exp(-1.5 / 200));
        EXPECT_LT(Lt.spectral_radius, std::exp(-1.5 / 200));
      }
    }
  }
  // Plain EIC with the same gains: a double pole at 0, the uncontrolled p_a2 of eq. (12b).
  EicController e(rm, leg_config(50, 14, 12.5, 5, 800, 120));
  const LinearizedLoop Le = linearize_closed_loop(*m, e, VecNd::Zero(3), 200, 50);
  print("leg EIC configured gains", Le);
  EXPECT_GT(Le.max_real_pole, -1e-3);  // not asymptotically stable
  EXPECT_GT(Le.spectral_radius, 1.0 - 1e-6);
}


// ---- The readings of eq. (21) (configs/README.md, "Gains and the pole analysis").
// Exact model, linearized about upright, zero reference: q_aa decouples (eq. (24a):
// s^2 + kd1_aa s + kp1_aa) and the q_au/q_u loop has the characteristic polynomial
//   p(s) = s^2 (s^2 + kd2 s + kp2) + (1 - a s^2) r(s),   a = D33 / (m3 g lc3),
// neglect:  r(s) = kp2 (kd1 s + kp1);
// implicit: r(s) = C s + D = -[s^2 (s^2 + kd2 s + kp2) mod (s^2 + kd1 s + kp1)],
//           q0 = kp2 - kp1 - kd1 (kd2 - kd1), C = kd1 q0 + kp1 (kd2 - kd1), D = kp1 q0
// (kp1, kd1: the q_au gains).
Eigen::VectorXd leg_quartic(double a, double kp1, double kd1, double kp2, double kd2, BemDerivative reading) {
  double C = kp2 * kd1, D = kp2 * kp1;
  if (reading == BemDerivative::kImplicit) {
    const double q0 = kp2 - kp1 - kd1 * (kd2 - kd1);
    C = kd1 * q0 + kp1 * (kd2 - kd1);
    D = kp1 * q0;
  }
  Eigen::VectorXd c(5);  // s^4 + c1 s^3 + c2 s^2 + c3 s + c4
  c << 1.0, kd2 - a * C, kp2 - a * D, C, D;
  return c;
}

Eigen::VectorXcd poly_roots(const Eigen::VectorXd& c) {  // monic, companion matrix
  const int d = int(c.size()) - 1;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(d, d);
  for (int j = 0; j < d; ++j) M(0, j) = -c[j + 1] / c[0];
  for (int i = 1; i < d; ++i) M(i, i - 1) = 1.0;
  return Eigen::EigenSolver<Eigen::MatrixXd>(M).eigenvalues();
}

/// Routh-Hurwitz for a monic quartic: every coefficient > 0, c1 c2 > c3, (c1 c2 - c3) c3 > c1^2 c4.
bool routh_stable(const Eigen::VectorXd& c) {
  return (c.tail(4).array() > 0).all() && c[1] * c[2] > c[3] && (c[1] * c[2] - c[3]) * c[3] > c[1] * c[1] * c[4];
}

/// The largest distance from a derived root to its nearest linearized pole (each pole used once).
double root_mismatch(const Eigen::VectorXcd& derived, const Eigen::VectorXcd& poles) {
  std::vector<bool> used(poles.size(), false);
  double worst = 0.0;
  for (int i = 0; i < derived.size(); ++i) {
    int best = -1;
    for (int j = 0; j < poles.size(); ++j)
      if (!used[j] && (best < 0 || std::abs(poles[j] - derived[i]) < std::abs(poles[best] - derived[i]))) best = j;
    if (best < 0) return 1e300;
    used[best] = true;
    worst = std::max(worst, std::abs(poles[best] - derived[i]));
  }
  return worst;
}

/// The leg of models/leg/leg.urdf without joint damping (the derived polynomial has none), the
/// top link a uniform rod of length L3 (lc3 = L3 / 2, I3 = m3 L3^2 / 12: a = 2 L3 / (3 g)), links 1
/// and 2 with mass, COM and inertia scaled by `lower`. L3 <= 0: the top link of the URDF.
std::unique_ptr<PhysicalModel> leg_variant(double L3, double lower) {
  const RobotDescription rd = robot_description("leg");
  const RigidBodyChain src = load_urdf_chain(std::string(PEIC_SOURCE_DIR) + "/models/leg/leg.urdf");
  RigidBodyChain chain;
  for (int i = 0; i < 3; ++i) {
    RigidBody b = src.body(i);
    b.damping = 0.0;
    if (i < 2) {
      b.mass *= lower;
      b.com *= lower;
      b.inertia_com *= lower;
    } else if (L3 > 0) {
      b.com = Eigen::Vector3d(0, 0, 0.5 * L3);
      const double ic = b.mass * L3 * L3 / 12, iz = b.inertia_com(2, 2);
      b.inertia_com = Eigen::Vector3d(ic, ic, iz).asDiagonal();
    }
    chain.add_body(b);
  }
  return std::make_unique<PhysicalModel>(chain, std::vector<std::string>{"yaw", "hip"},
                                         std::vector<std::string>{"top"}, rd.drives, "leg-variant",
                                         rd.joint_from_model);
}

/// a = D33 / (m3 g lc3) of a model at upright: D33 over -dH3/dq3 (central difference).
double leg_a(const DynamicsModel& m) {
  MatNd D;
  VecNd Hp, Hm, q = VecNd::Zero(3), z = VecNd::Zero(3);
  m.mass(q, D);
  q[2] = 1e-6;
  m.bias(q, z, Hp);
  q[2] = -1e-6;
  m.bias(q, z, Hm);
  return D(2, 2) / (-(Hp[2] - Hm[2]) / 2e-6);
}

struct LegGains {
  double kp_aa, kd_aa, kp_au, kd_au, kp2, kd2;
};
constexpr LegGains kPaperLeg{15, 3, 15, 3, 25, 5.5};            // Sec. V, Sigma = 0
constexpr LegGains kConfiguredLeg{50, 14, 12.5, 5, 800, 120};   // configs/leg_*.yaml, Sigma = 0

/// Derived roots: the q_aa pair and the quartic.
Eigen::VectorXcd leg_derived_roots(double a, const LegGains& g, BemDerivative reading) {
  Eigen::VectorXd aa(3);
  aa << 1.0, g.kd_aa, g.kp_aa;
  Eigen::VectorXcd r(6);
  r << poly_roots(aa), poly_roots(leg_quartic(a, g.kp_au, g.kd_au, g.kp2, g.kd2, reading));
  return r;
}

LinearizedLoop leg_loop(const DynamicsModel& model, const DynamicsModel& plant, const LegGains& g,
                        BemDerivative reading) {
  RobotModel rm(model);
  ControllerConfig cfg = leg_config(g.kp_aa, g.kd_aa, g.kp_au, g.kd_au, g.kp2, g.kd2);
  cfg.bem_derivative = reading;
  PeicController c(rm, cfg);
  return linearize_closed_loop(plant, c, VecNd::Zero(3), 200, 50);
}

// The derived polynomials against linearize_closed_loop (finite differences of the real
// step()): neglect and the implicit BEM derivative (kImplicit), paper and configured gains.
TEST(Poles, LegDerivedPolynomialsMatchTheLinearizedStep) {
  auto m = leg_variant(0.0, 1.0);
  const double a = leg_a(*m);
  EXPECT_NEAR(a, 0.0204, 0.0005);  // (I3 + m3 lc3^2) / (m3 g lc3) of leg.urdf
  for (BemDerivative reading : {BemDerivative::kNeglect, BemDerivative::kImplicit}) {
    for (const LegGains& g : {kPaperLeg, kConfiguredLeg}) {
      const LinearizedLoop L = leg_loop(*m, *m, g, reading);
      const Eigen::VectorXcd derived = leg_derived_roots(a, g, reading);
      char what[128];
      std::snprintf(what, sizeof what, "leg PEIC %s (%g, %g; %g, %g; %g, %g), damping-free leg.urdf",
                    reading == BemDerivative::kImplicit ? "implicit" : "neglect", g.kp_aa, g.kd_aa, g.kp_au, g.kd_au,
                    g.kp2, g.kd2);
      print(what, L);
      EXPECT_LT(root_mismatch(derived, L.poles), 1e-4 * (1.0 + derived.cwiseAbs().maxCoeff())) << what;
      EXPECT_EQ(L.stable_continuous(), derived.real().maxCoeff() < 0) << what;
    }
  }
}

// The paper's gains under the implicit reading: stable iff a < a*, the Routh bound of the
// derived quartic (found here by bisection), over top links a = 0.005..0.1 s^2 and links 1, 2
// at 0.5x..1.5x; the linearized step() agrees at every point.
TEST(Poles, LegPaperGainsImplicitStableBelowTheRouthBound) {
  const LegGains& g = kPaperLeg;
  auto stable_at = [&](double a) {
    return routh_stable(leg_quartic(a, g.kp_au, g.kd_au, g.kp2, g.kd2, BemDerivative::kImplicit));
  };
  ASSERT_TRUE(stable_at(1e-9));
  ASSERT_FALSE(stable_at(1.0));
  double lo = 1e-9, hi = 1.0;
  for (int k = 0; k < 60; ++k) (stable_at(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
  std::printf("paper gains, implicit: Routh-stable for a < a* = %.5f s^2 (uniform top rod L3 < %.3f m)\n", lo,
              1.5 * 9.81 * lo);
  for (double a_target : {0.005, 0.01, 0.02, 0.04, 0.06, 0.07, 0.08, 0.1}) {
    for (double lower : {0.5, 1.0, 1.5}) {
      auto m = leg_variant(1.5 * 9.81 * a_target, lower);
      const double a = leg_a(*m);
      const LinearizedLoop L = leg_loop(*m, *m, g, BemDerivative::kImplicit);
      const bool derived_stable = stable_at(a);
      const std::complex<double> zs = worst_sampled_pole(L, 200);
      std::printf("  a = %.4f, links 1-2 x%.1f: max Re(s) = %+.3f, sampled rho = %.4f (ln z / T = %.2f%+.2fj; derived: %s)\n",
                  a, lower, L.max_real_pole, L.spectral_radius, zs.real(), std::abs(zs.imag()),
                  derived_stable ? "stable" : "unstable");
      EXPECT_EQ(L.stable_continuous(), derived_stable) << "a = " << a << ", links x" << lower;
      EXPECT_LT(root_mismatch(leg_derived_roots(a, g, BemDerivative::kImplicit), L.poles), 1e-3) << a;
      // neglect: unstable at every a (configs/README.md)
      const Eigen::VectorXd cn = leg_quartic(a, g.kp_au, g.kd_au, g.kp2, g.kd2, BemDerivative::kNeglect);
      EXPECT_FALSE(routh_stable(cn)) << a;
    }
  }
}

// The shipped leg, paper's gains, implicit reading, sampled at 200 Hz (ZOH, 50 Hz velocity
// filter): stable on the design model at Sigma = 0, unstable on the true-parameter plant (model
// error) and at the schedule's corners Sigma = 1 (kp2 = 45, kd2 = 15.5: q0 < 0; kd1 = 13 > kd2).
TEST(Poles, LegPaperGainsImplicitOnTheShippedLeg) {
  auto m = physical("leg");
  auto truth = leg_true_parameters();
  for (double sa : {0.0, 1.0}) {
    for (double su : {0.0, 1.0}) {  // the paper's schedule 15 + 20 S, 3 + 10 S, 25 + 20 S, 5.5 + 10 S
      const LegGains g{15 + 20 * sa, 3 + 10 * sa, 15 + 20 * sa, 3 + 10 * sa, 25 + 20 * su, 5.5 + 10 * su};
      const LinearizedLoop L = leg_loop(*m, *m, g, BemDerivative::kImplicit);
      const LinearizedLoop Lt = leg_loop(*m, *truth, g, BemDerivative::kImplicit);
      char what[96];
      std::snprintf(what, sizeof what, "leg PEIC paper gains, implicit, Sigma_a = %g, Sigma_u = %g", sa, su);
      print(what, L);
      print("  ... on the true-parameter plant", Lt);
      if (sa == 0.0 && su == 0.0) {
        EXPECT_TRUE(L.stable_continuous() && L.stable_discrete()) << what;
        EXPECT_FALSE(Lt.stable_continuous()) << what;
      } else {
        EXPECT_FALSE(L.stable_continuous()) << what;
      }
    }
  }
}
}  // namespace
}  // namespace peic::control
