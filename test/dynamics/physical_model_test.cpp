// The physical model: catalog Furuta in voltage units (reference figures),
// coordinate ordering, drives, forward dynamics, and setup errors.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "peic/dynamics/forward_dynamics.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "test_models.hpp"

namespace peic {
namespace {

TEST(FurutaCatalog, MotorConstants) {
  EXPECT_NEAR(furuta_catalog::kVoltageGain, 0.1284, 1e-4);  // 0.128 N m/V at stall
  EXPECT_NEAR(furuta_catalog::kBackEmf, 0.5376, 1e-12);     // Kg km, about 0.54 V per rad/s
  const DriveParameters d = furuta_catalog_drive();
  EXPECT_DOUBLE_EQ(d.gain, furuta_catalog::kVoltageGain);
  EXPECT_DOUBLE_EQ(d.armature, 2.08e-3);
}

// Reference figures in voltage units: D11 = 0.077, |D12| = 0.033, D22 = 0.033, gravity 1.5 s2.
TEST(FurutaCatalog, VoltageUnitsAtUprightMatchTheReference) {
  const auto model = make_physical_model(test::furuta_urdf(), {"arm"}, {"pendulum"}, {furuta_catalog_drive()});
  EXPECT_EQ(model->name(), "furuta-physical");
  EXPECT_EQ(model->num_actuated(), 1);
  MatNd D;
  VecNd H;
  VecNd q = VecNd::Zero(2), qd = VecNd::Zero(2);
  model->mass(q, D);
  std::printf("Furuta catalog, voltage units, upright: D = [[%.5f, %.5f], [%.5f, %.5f]]\n", D(0, 0), D(0, 1),
              D(1, 0), D(1, 1));
  EXPECT_NEAR(D(0, 0), 0.077, 0.0015);
  EXPECT_NEAR(D(0, 1), -0.033, 0.0008);  // negative: same sign as S^n1's -0.02 c2
  EXPECT_NEAR(D(1, 1), 0.033, 0.0008);
  // Gravity: H2 = -(mp g lp / Kv) s2 = -1.51 s2 (same sign as S^n1's -s2).
  q << 0.0, 0.3;
  model->bias(q, qd, H);
  const double gravity_coefficient = -H(1) / std::sin(0.3);
  std::printf("Furuta catalog, voltage units: H2 = -%.4f s2\n", gravity_coefficient);
  EXPECT_NEAR(gravity_coefficient, 1.51, 0.02);
  EXPECT_NEAR(H(0), 0.0, 1e-15);
  // Velocity terms: back-EMF Kg km qd1 plus damping 2.4e-3/Kv on the arm, damping only on the pendulum.
  q.setZero();
  qd << 1.0, 0.0;
  model->bias(q, qd, H);
  EXPECT_NEAR(H(0), furuta_catalog::kBackEmf + 2.4e-3 / furuta_catalog::kVoltageGain, 1e-12);
  qd << 0.0, 1.0;
  model->bias(q, qd, H);
  EXPECT_NEAR(H(1), 2.4e-3 / furuta_catalog::kVoltageGain, 1e-12);
}

TEST(PhysicalModel, TorqueUnitsByDefault) {
  const auto model = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"});
  EXPECT_EQ(model->name(), "leg-physical");
  EXPECT_DOUBLE_EQ(model->input_scale(), 1.0);
  MatNd D, Dc;
  VecNd q = VecNd::Zero(3);
  model->mass(q, D);
  model->chain().massT(q, Dc);
  EXPECT_LT((D - Dc).cwiseAbs().maxCoeff(), 1e-16);
  // Design values at upright (documented in models/leg/leg.urdf).
  EXPECT_NEAR(D(0, 0), 0.1373, 5e-4);
  EXPECT_NEAR(D(1, 1), 0.2708, 5e-4);
  EXPECT_NEAR(D(2, 2), 0.0601, 5e-4);
  EXPECT_GT(D(0, 1), 0.0);  // signs of the paper's nominal couplings
  EXPECT_GT(D(0, 2), 0.0);
  EXPECT_GT(D(1, 2), 0.0);
  // Top link: gravity-to-inertia ratio about 50 s^-2.
  VecNd qt(3), qd = VecNd::Zero(3), H;
  qt << 0.0, 0.0, 0.01;
  model->bias(qt, qd, H);
  EXPECT_NEAR(-H(2) / std::sin(0.01) / D(2, 2), 48.9, 0.3);
}

TEST(PhysicalModel, CoordinateOrderFollowsTheNamesGiven) {
  // Actuated first in the order given, even when it differs from the chain order.
  const auto chain_order = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"});
  const auto swapped = make_physical_model(test::leg_urdf(), {"hip", "top"}, {"yaw"});
  EXPECT_EQ(swapped->joint_names(), (std::vector<std::string>{"hip", "top", "yaw"}));
  VecNd q(3), qd(3);
  q << 0.3, -0.4, 0.5;  // yaw, hip, top
  qd << 1.0, 2.0, -1.5;
  VecNd qs(3), qds(3);
  qs << q(1), q(2), q(0);
  qds << qd(1), qd(2), qd(0);
  MatNd D, Ds;
  VecNd H, Hs;
  chain_order->mass(q, D);
  chain_order->bias(q, qd, H);
  swapped->mass(qs, Ds);
  swapped->bias(qs, qds, Hs);
  const int perm[3] = {1, 2, 0};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(Hs(i), H(perm[i]), 1e-14);
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(Ds(i, j), D(perm[i], perm[j]), 1e-15);
  }
}

void expect_file_error(const std::function<void()>& f, const std::string& file, const std::string& problem) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one naming " << file << " and '" << problem << "'";
  } catch (const FileError& e) {
    EXPECT_EQ(e.path(), file);
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(problem), std::string::npos) << e.what();
  }
}

Eigen::MatrixXd leg_absolute_map() {
  Eigen::MatrixXd J(3, 3);
  J << 1, 0, 0, 0, 1, 0, 0, -1, 1;  // top joint = q3 - q2
  return J;
}

// theta = J q: D_q = J^T D_theta J, H_q = J^T H_theta (drives, damping included).
TEST(CoordinateMap, LegAbsoluteTopAngleIsTheTransformedJointModel) {
  DriveParameters yaw, hip;
  yaw.armature = 4e-3;
  hip.damping = 0.02;
  const auto joint = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"}, {yaw, hip});
  const Eigen::MatrixXd J = leg_absolute_map();
  const auto abs = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"}, {yaw, hip}, "", J);
  EXPECT_FALSE(joint->has_coordinate_map());
  EXPECT_TRUE(abs->has_coordinate_map());
  std::mt19937 rng(3);
  for (int k = 0; k < 50; ++k) {
    VecNd q, qd;
    test::random_state(abs->chain(), rng, q, qd);
    MatNd Dq, Dth;
    VecNd Hq, Hth;
    abs->mass(q, Dq);
    abs->bias(q, qd, Hq);
    const VecNd th = J * Eigen::VectorXd(q), thd = J * Eigen::VectorXd(qd);
    joint->mass(th, Dth);
    joint->bias(th, thd, Hth);
    EXPECT_LT((Eigen::MatrixXd(Dq) - J.transpose() * Eigen::MatrixXd(Dth) * J).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((Eigen::VectorXd(Hq) - J.transpose() * Eigen::VectorXd(Hth)).cwiseAbs().maxCoeff(), 1e-13);
  }
}

// In absolute coordinates the physical D has the paper's structure (Sec. V):
// D13 ~ cos q3, D23 ~ cos(q2 - q3), D22, D33 constant.
TEST(CoordinateMap, LegAbsoluteCoordinatesHaveThePaperStructure) {
  const auto abs = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"}, {}, "", leg_absolute_map());
  MatNd D0;
  abs->mass(VecNd::Zero(3), D0);
  std::printf("leg design D at upright, absolute q3: [[%.4f %.4f %.4f] [. %.4f %.4f] [. . %.4f]]\n", D0(0, 0),
              D0(0, 1), D0(0, 2), D0(1, 1), D0(1, 2), D0(2, 2));
  std::mt19937 rng(5);
  for (int k = 0; k < 50; ++k) {
    VecNd q, qd;
    test::random_state(abs->chain(), rng, q, qd);
    MatNd D;
    abs->mass(q, D);
    EXPECT_NEAR(D(0, 2), D0(0, 2) * std::cos(q(2)), 1e-14);
    EXPECT_NEAR(D(1, 2), D0(1, 2) * std::cos(q(1) - q(2)), 1e-14);
    EXPECT_NEAR(D(1, 1), D0(1, 1), 1e-14);
    EXPECT_NEAR(D(2, 2), D0(2, 2), 1e-14);
  }
  EXPECT_GT(D0(1, 2), 0.0);  // positive coupling, sign of the nominal's 0.05 c23
}

TEST(CoordinateMap, IdentityMapIsBitIdentical) {
  const auto plain = make_physical_model(test::furuta_urdf(), {"arm"}, {"pendulum"}, {furuta_catalog_drive()});
  const auto ident = make_physical_model(test::furuta_urdf(), {"arm"}, {"pendulum"}, {furuta_catalog_drive()}, "",
                                         Eigen::MatrixXd::Identity(2, 2));
  EXPECT_FALSE(ident->has_coordinate_map());
  std::mt19937 rng(9);
  for (int k = 0; k < 20; ++k) {
    VecNd q, qd;
    test::random_state(plain->chain(), rng, q, qd);
    MatNd D1, D2;
    VecNd H1, H2;
    plain->mass(q, D1);
    ident->mass(q, D2);
    plain->bias(q, qd, H1);
    ident->bias(q, qd, H2);
    EXPECT_TRUE(D1 == D2);
    EXPECT_TRUE(H1 == H2);
  }
}

// A map must keep B = [I_n 0]^T (J^T [u; 0] = [u; 0]) and be invertible.
TEST(CoordinateMap, RefusesMapsThatBreakTheStandardForm) {
  const std::string urdf = test::leg_urdf();
  Eigen::MatrixXd mixes_inputs(3, 3), singular(3, 3), rescales_hip(3, 3);
  mixes_inputs << 1, 0, 0, 0, 1, 1, 0, 0, 1;  // hip coordinate = hip + top: the top joint would get u2
  singular << 1, 0, 0, 0, 1, 0, 0, -1, 0;
  rescales_hip << 1, 0, 0, 0, 2, 0, 0, 0, 1;
  auto build = [&](const Eigen::MatrixXd& J) { make_physical_model(urdf, {"yaw", "hip"}, {"top"}, {}, "", J); };
  expect_file_error([&] { build(mixes_inputs); }, urdf, "breaks the input structure");
  expect_file_error([&] { build(rescales_hip); }, urdf, "breaks the input structure");
  expect_file_error([&] { build(singular); }, urdf, "is not invertible");
  expect_file_error([&] { build(Eigen::MatrixXd::Identity(2, 2)); }, urdf, "must be 3 x 3");
}

TEST(ForwardDynamics, SolvesTheEquationOfMotion) {
  const auto model = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"});
  VecNd q(3), qd(3), u(2);
  q << 0.2, -0.3, 0.4;
  qd << 0.5, -1.0, 2.0;
  u << 1.0, -2.0;
  const VecNd qdd = forward_dynamics(*model, q, qd, u);
  MatNd D;
  VecNd H;
  model->mass(q, D);
  model->bias(q, qd, H);
  VecNd Bu = VecNd::Zero(3);
  Bu.head(2) = u;
  EXPECT_LT((D * qdd + H - Bu).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(PhysicalModel, SetupErrorsNameTheFileAndTheProblem) {
  const std::string urdf = test::leg_urdf();
  expect_file_error([&] { make_physical_model(urdf, {"yaw", "knee"}, {"top"}); }, urdf, "joint 'knee' not found");
  expect_file_error([&] { make_physical_model(urdf, {"yaw"}, {"top"}); }, urdf,
                    "joint 'hip' is in the chain but listed neither");
  expect_file_error([&] { make_physical_model(urdf, {"yaw", "yaw"}, {"top"}); }, urdf, "listed twice");
  expect_file_error([&] { make_physical_model(urdf, {}, {"yaw", "hip", "top"}); }, urdf, "at least one actuated");
  expect_file_error([&] { make_physical_model(urdf, {"yaw", "hip"}, {"top"}, {DriveParameters{}}); }, urdf,
                    "drive parameter sets");
  DriveParameters a, b;
  b.gain = 2.0;
  expect_file_error([&] { make_physical_model(urdf, {"yaw", "hip"}, {"top"}, {a, b}); }, urdf, "different gains");
  b.gain = -1.0;
  expect_file_error([&] { make_physical_model(urdf, {"yaw", "hip"}, {"top"}, {b, b}); }, urdf, "gain must be positive");
  const std::string missing = test::model_path("no/such.urdf");
  expect_file_error([&] { make_physical_model(missing, {"a"}, {"b"}); }, missing, "cannot open");
}

}  // namespace
}  // namespace peic
