// The nominal models are exactly the paper's matrices (Sec. V), spot values by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "peic/core/error.hpp"
#include "peic/dynamics/nominal_models.hpp"

namespace peic {
namespace {

TEST(NominalModels, Names) {
  EXPECT_EQ(NominalFurutaN1().name(), "furuta-n1");
  EXPECT_EQ(NominalFurutaN2().name(), "furuta-n2");
  EXPECT_EQ(NominalLeg().name(), "leg-nominal");
  EXPECT_EQ(NominalFurutaN1().num_actuated(), 1);
  EXPECT_EQ(NominalFurutaN1().num_unactuated(), 1);
  EXPECT_EQ(NominalLeg().num_actuated(), 2);
  EXPECT_EQ(NominalLeg().num_unactuated(), 1);
}

TEST(NominalModels, FurutaN1AtUprightAndAtARandomState) {
  const NominalFurutaN1 model;
  VecNd q = VecNd::Zero(2), qd = VecNd::Zero(2);
  MatNd D;
  VecNd H;
  model.mass(q, D);
  model.bias(q, qd, H);
  EXPECT_DOUBLE_EQ(D(0, 0), 0.05);
  EXPECT_DOUBLE_EQ(D(0, 1), -0.02);
  EXPECT_DOUBLE_EQ(D(1, 0), -0.02);
  EXPECT_DOUBLE_EQ(D(1, 1), 0.02);
  EXPECT_DOUBLE_EQ(H(0), 0.0);
  EXPECT_DOUBLE_EQ(H(1), 0.0);
  // q = (0.7, 0.3): c2 = 0.955336489, s2 = 0.295520207.
  q << 0.7, 0.3;
  qd << 2.0, -1.0;
  model.mass(q, D);
  model.bias(q, qd, H);
  EXPECT_NEAR(D(0, 0), 0.05, 1e-15);
  EXPECT_NEAR(D(0, 1), -0.02 * 0.955336489, 1e-10);
  EXPECT_NEAR(D(1, 0), -0.02 * 0.955336489, 1e-10);
  EXPECT_NEAR(D(1, 1), 0.02, 1e-15);
  EXPECT_NEAR(H(0), 0.0, 1e-15);
  EXPECT_NEAR(H(1), -0.295520207, 1e-9);
}

TEST(NominalModels, FurutaN2IsConstant) {
  const NominalFurutaN2 model;
  VecNd q(2), qd(2);
  q << -1.1, 0.4;
  qd << 3.0, 2.0;
  MatNd D;
  VecNd H;
  model.mass(q, D);
  model.bias(q, qd, H);
  EXPECT_DOUBLE_EQ(D(0, 0), 0.02);
  EXPECT_DOUBLE_EQ(D(0, 1), 0.01);
  EXPECT_DOUBLE_EQ(D(1, 0), 0.01);
  EXPECT_DOUBLE_EQ(D(1, 1), 0.02);
  EXPECT_DOUBLE_EQ(H(0), 0.0);
  EXPECT_DOUBLE_EQ(H(1), 0.0);
}

TEST(NominalModels, LegAtZeroAndAtARandomState) {
  const NominalLeg model;
  VecNd q = VecNd::Zero(3), qd = VecNd::Zero(3);
  MatNd D;
  VecNd H;
  model.mass(q, D);
  model.bias(q, qd, H);
  MatNd expected(3, 3);
  expected << 0.15, 0.025, 0.025, 0.025, 0.15, 0.05, 0.025, 0.05, 0.1;
  EXPECT_LT((D - expected).cwiseAbs().maxCoeff(), 1e-16);
  EXPECT_DOUBLE_EQ(H(0), 0.0);
  EXPECT_DOUBLE_EQ(H(1), 0.2);
  EXPECT_DOUBLE_EQ(H(2), 0.0);
  // q = (0.5, 0.4, -0.3): c2 = 0.921060994, c3 = 0.955336489, c23 = cos(0.7) = 0.764842187,
  // s3 = -0.295520207. theta1 enters nowhere.
  q << 0.5, 0.4, -0.3;
  qd << 1.0, -2.0, 3.0;
  model.mass(q, D);
  model.bias(q, qd, H);
  expected << 0.15, 0.025 * 0.921060994, 0.025 * 0.955336489,  //
      0.025 * 0.921060994, 0.15, 0.05 * 0.764842187,            //
      0.025 * 0.955336489, 0.05 * 0.764842187, 0.1;
  EXPECT_LT((D - expected).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_NEAR(H(0), 0.0, 1e-15);
  EXPECT_NEAR(H(1), 0.2 * 0.921060994, 1e-9);
  EXPECT_NEAR(H(2), 0.1 * -0.295520207, 1e-9);
}

// Nominal models as data (a robot file's nominal_models): a rough URDF's rigid-body model, and a
// constant D with the rough URDF's gravity (H = G(q), independent of qd), through double and Jets.
TEST(NominalModels, FromARobotFile) {
  const RobotDescription robot = load_robot_file(PEIC_SOURCE_DIR "/test/data/robots/cartpole/robot.yaml");
  const auto rough = make_nominal_model("rough", robot);
  const auto constant = make_nominal_model("constant", robot);
  EXPECT_EQ(rough->name(), "cartpole-rough");
  EXPECT_EQ(constant->name(), "cartpole-constant");
  VecNd q(2), qd(2), zero = VecNd::Zero(2);
  q << 0.1, 0.2;
  qd << 0.5, -1.0;
  MatNd D;
  VecNd H, G;
  constant->mass(q, D);
  EXPECT_DOUBLE_EQ(D(0, 0), 1.2);
  EXPECT_DOUBLE_EQ(D(1, 0), 0.05);
  EXPECT_DOUBLE_EQ(D(1, 1), 0.0167);
  constant->bias(q, qd, H);
  rough->bias(q, zero, G);  // the rough model's gravity
  EXPECT_NEAR((H - G).norm(), 0.0, 1e-15);
  EXPECT_NEAR(H[1], -0.2 * 9.81 * 0.25 * std::sin(0.2), 1e-12);  // the rough pole: m g l sin q2, falling forward
  // Jets carry the derivative of the gravity term
  VecN<Jet1> qj(2), qdj(2);
  qj << Jet1(0.1), Jet1(0.2, 0);
  qdj << Jet1(0.5), Jet1(-1.0);
  VecN<Jet1> Hj(2);
  constant->bias(qj, qdj, Hj);
  EXPECT_NEAR(Hj[1].v[0], -0.2 * 9.81 * 0.25 * std::cos(0.2), 1e-12);
  // a name the robot file does not have, listing those it has
  try {
    make_nominal_model("furuta_n1x", robot);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("constant, rough"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ConstantInertiaModel(Eigen::MatrixXd::Identity(2, 2) * -1.0, 1, nullptr, "x"), Error);
}

}  // namespace
}  // namespace peic
