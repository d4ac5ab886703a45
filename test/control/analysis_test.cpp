// Analysis tools: SVD coordinates of eqs. (7)-(8), conditions C1-C4 with the
// paper's verdicts (Sec. III-B, V), Lemma 1, and the linearized-pole check
// behind the gains in configs/ (configs/README.md).
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace peic::control
