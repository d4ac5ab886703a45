// The URDF rigid-body model against MuJoCo on the SAME parameters: MuJoCo
// imports the URDF file itself, so it is an independent implementation of
// D(q) (mj_fullM) and H = C qd + G (qfrc_bias).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <random>

#include "peic/dynamics/physical_model.hpp"
#include "peic/dynamics/urdf_loader.hpp"
#include "peic/sim/mjcf_model.hpp"
#include "test_models.hpp"

namespace peic {
namespace {

struct MujocoState {
  MatNd M;
  VecNd bias;
  VecNd passive;
};

MujocoState evaluate(const mjModel& m, mjData& d, const VecNd& q, const VecNd& qd) {
  for (int i = 0; i < m.nq; ++i) d.qpos[i] = q(i);
  for (int i = 0; i < m.nv; ++i) d.qvel[i] = qd(i);
  mj_forward(&m, &d);
  MujocoState s;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> full(m.nv, m.nv);
  mj_fullM(&m, full.data(), d.qM);
  s.M = full;
  s.bias = Eigen::Map<const Eigen::VectorXd>(d.qfrc_bias, m.nv);
  s.passive = Eigen::Map<const Eigen::VectorXd>(d.qfrc_passive, m.nv);
  return s;
}

void expect_rigid_body_matches_mujoco(const std::string& urdf, int samples) {
  const RigidBodyChain chain = load_urdf_chain(urdf);
  sim::MjModelPtr m = sim::load_mjcf(urdf);  // MuJoCo's own URDF importer
  ASSERT_EQ(m->nv, chain.dof());
  for (int i = 0; i < m->nv; ++i) {  // rigid body only
    m->dof_damping[i] = 0.0;
    m->dof_frictionloss[i] = 0.0;
    m->dof_armature[i] = 0.0;
  }
  sim::MjDataPtr d = sim::make_data(*m);
  std::mt19937 rng(7);
  double max_err_D = 0.0, max_err_H = 0.0;
  for (int k = 0; k < samples; ++k) {
    const auto [q, qd, D, H] = test::sample_dynamics(chain, rng);
    const MujocoState s = evaluate(*m, *d, q, qd);
    max_err_D = std::max(max_err_D, (D - s.M).cwiseAbs().maxCoeff());
    max_err_H = std::max(max_err_H, (H - s.bias).cwiseAbs().maxCoeff());
    ASSERT_LT((D - s.M).cwiseAbs().maxCoeff(), 1e-9) << "q = " << q.transpose();
    ASSERT_LT((H - s.bias).cwiseAbs().maxCoeff(), 1e-9) << "q = " << q.transpose() << ", qd = " << qd.transpose();
  }
  std::printf("%s: max |D - M_mujoco| = %.3g, max |H - qfrc_bias| = %.3g over %d states\n", urdf.c_str(), max_err_D,
              max_err_H, samples);
}

TEST(MujocoCrossCheck, FurutaRigidBodyMatchesMujoco) { expect_rigid_body_matches_mujoco(test::furuta_urdf(), 200); }

TEST(MujocoCrossCheck, LegRigidBodyMatchesMujoco) { expect_rigid_body_matches_mujoco(test::leg_urdf(), 200); }

// Prismatic joints: MuJoCo imports a URDF prismatic joint as a slide joint.
TEST(MujocoCrossCheck, CartPoleRigidBodyMatchesMujoco) { expect_rigid_body_matches_mujoco(test::cartpole_urdf(), 200); }

TEST(MujocoCrossCheck, PendubotRigidBodyMatchesMujoco) { expect_rigid_body_matches_mujoco(test::pendubot_urdf(), 200); }

// The rough nominal models of the robot files are rigid-body models too.
TEST(MujocoCrossCheck, RoughNominalUrdfsMatchMujoco) {
  expect_rigid_body_matches_mujoco(test::robot_data("cartpole/cartpole_rough.urdf"), 100);
  expect_rigid_body_matches_mujoco(test::robot_data("pendubot/pendubot_rough.urdf"), 100);
}

TEST(MujocoCrossCheck, MixedRevolutePrismaticChainMatchesMujoco) {
  expect_rigid_body_matches_mujoco(test::mixed_chain_urdf(), 200);
}

TEST(MujocoCrossCheck, MujocoImportsTheUrdfDamping) {
  // MuJoCo's importer reads <dynamics damping>: the same numbers the physical model uses.
  for (const std::string& urdf : {test::furuta_urdf(), test::leg_urdf()}) {
    const RigidBodyChain chain = load_urdf_chain(urdf);
    sim::MjModelPtr m = sim::load_mjcf(urdf);
    for (int i = 0; i < chain.dof(); ++i) EXPECT_DOUBLE_EQ(m->dof_damping[i], chain.body(i).damping) << urdf;
  }
}

// The whole physical model (damping, motor, voltage units) against MuJoCo with the same motor.
TEST(MujocoCrossCheck, FurutaCatalogPhysicalModelMatchesMujocoWithMotor) {
  const auto model = make_physical_model(test::furuta_urdf(), {"arm"}, {"pendulum"}, {furuta_catalog_drive()});
  sim::MjModelPtr m = sim::load_mjcf(test::furuta_urdf());
  m->dof_armature[0] = furuta_catalog::kJeq;
  for (int i = 0; i < m->nv; ++i) m->dof_frictionloss[i] = 0.0;
  sim::MjDataPtr d = sim::make_data(*m);
  const double Kv = furuta_catalog::kVoltageGain;
  std::mt19937 rng(11);
  for (int k = 0; k < 100; ++k) {
    VecNd q, qd;
    test::random_state(model->chain(), rng, q, qd);
    MatNd D;
    VecNd H;
    model->mass(q, D);
    model->bias(q, qd, H);
    const MujocoState s = evaluate(*m, *d, q, qd);
    // Torque units: Kv (D qdd + H) = M qdd + bias - passive + [Kv Kg km qd1, 0].
    VecNd expected_H = s.bias - s.passive;
    expected_H(0) += Kv * furuta_catalog::kBackEmf * qd(0);
    ASSERT_LT((Kv * D - s.M).cwiseAbs().maxCoeff(), 1e-9);
    ASSERT_LT((Kv * H - expected_H).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(MujocoCrossCheck, LegPhysicalModelMatchesMujocoWithDampingAndArmature) {
  DriveParameters yaw, hip;
  yaw.armature = 4e-3;
  hip.armature = 3e-3;
  hip.damping = 0.01;
  const auto model = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"}, {yaw, hip});
  sim::MjModelPtr m = sim::load_mjcf(test::leg_urdf());
  m->dof_armature[0] = 4e-3;
  m->dof_armature[1] = 3e-3;
  m->dof_damping[1] += 0.01;
  for (int i = 0; i < m->nv; ++i) m->dof_frictionloss[i] = 0.0;
  sim::MjDataPtr d = sim::make_data(*m);
  std::mt19937 rng(13);
  for (int k = 0; k < 100; ++k) {
    VecNd q, qd;
    test::random_state(model->chain(), rng, q, qd);
    MatNd D;
    VecNd H;
    model->mass(q, D);
    model->bias(q, qd, H);
    const MujocoState s = evaluate(*m, *d, q, qd);
    ASSERT_LT((D - s.M).cwiseAbs().maxCoeff(), 1e-9);
    ASSERT_LT((H - (s.bias - s.passive)).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// Model coordinates theta = J q (coordinate_map.hpp): the leg with q3 = absolute
// top-link angle. MuJoCo works on the joints, so D_q = J^T M J and
// H_q = J^T (qfrc_bias - qfrc_passive) at theta = J q, thetad = J qd.
TEST(MujocoCrossCheck, LegPhysicalModelInAbsoluteCoordinatesMatchesMujoco) {
  Eigen::MatrixXd J(3, 3);
  J << 1, 0, 0, 0, 1, 0, 0, -1, 1;
  DriveParameters yaw, hip;
  yaw.armature = 4e-3;
  hip.armature = 3e-3;
  hip.damping = 0.01;
  const auto model = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"}, {yaw, hip}, "", J);
  EXPECT_TRUE(model->has_coordinate_map());
  sim::MjModelPtr m = sim::load_mjcf(test::leg_urdf());
  m->dof_armature[0] = 4e-3;
  m->dof_armature[1] = 3e-3;
  m->dof_damping[1] += 0.01;
  for (int i = 0; i < m->nv; ++i) m->dof_frictionloss[i] = 0.0;
  sim::MjDataPtr d = sim::make_data(*m);
  const Eigen::MatrixXd Jinv = J.inverse();
  std::mt19937 rng(17);
  double max_err_D = 0.0, max_err_H = 0.0;
  for (int k = 0; k < 200; ++k) {
    VecNd th, thd;
    test::random_state(model->chain(), rng, th, thd);
    const VecNd q = Jinv * Eigen::VectorXd(th), qd = Jinv * Eigen::VectorXd(thd);
    MatNd D;
    VecNd H;
    model->mass(q, D);
    model->bias(q, qd, H);
    const MujocoState s = evaluate(*m, *d, th, thd);
    const Eigen::MatrixXd Dq = J.transpose() * Eigen::MatrixXd(s.M) * J;
    const Eigen::VectorXd Hq = J.transpose() * Eigen::VectorXd(s.bias - s.passive);
    max_err_D = std::max(max_err_D, (Eigen::MatrixXd(D) - Dq).cwiseAbs().maxCoeff());
    max_err_H = std::max(max_err_H, (Eigen::VectorXd(H) - Hq).cwiseAbs().maxCoeff());
    ASSERT_LT((Eigen::MatrixXd(D) - Dq).cwiseAbs().maxCoeff(), 1e-9) << "q = " << q.transpose();
    ASSERT_LT((Eigen::VectorXd(H) - Hq).cwiseAbs().maxCoeff(), 1e-9) << "q = " << q.transpose();
    // D_q symmetric positive definite
    ASSERT_LT((D - D.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    ASSERT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(D)).eigenvalues().minCoeff(), 0.0);
  }
  std::printf("leg, absolute q3: max |D_q - J^T M J| = %.3g, max |H_q - J^T (bias - passive)| = %.3g\n", max_err_D,
              max_err_H);
  // Gravity of the top link depends on the absolute angle only: H3 = -m3 g lc3 sin(q3) at rest, any q2.
  VecNd q(3), qd = VecNd::Zero(3);
  MatNd D;
  VecNd H1, H2;
  q << 0.0, 0.0, 0.1;
  model->bias(q, qd, H1);
  q << 0.0, 0.5, 0.1;
  model->bias(q, qd, H2);
  EXPECT_NEAR(H1(2), H2(2), 1e-12);
  EXPECT_NEAR(H1(2), -2.0 * 9.81 * 0.15 * std::sin(0.1), 1e-12);
}

}  // namespace
}  // namespace peic
