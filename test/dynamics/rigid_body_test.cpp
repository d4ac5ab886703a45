// RigidBodyChain: closed-form values, symmetry/positive definiteness, Jets,
// and a general chain (rpy placements, skew axes, full inertia tensors, fixed
// joints merged) against MuJoCo.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "peic/dynamics/model.hpp"
#include "peic/dynamics/nominal_models.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "peic/dynamics/urdf_loader.hpp"
#include "peic/sim/mjcf_model.hpp"
#include "temp_dir.hpp"
#include "test_models.hpp"

namespace peic {
namespace {

// Closed-form Furuta dynamics (torque units) for the catalog URDF, theta2 = 0 upright, axis along the arm.
TEST(RigidBodyChain, FurutaMatchesClosedForm) {
  const RigidBodyChain chain = load_urdf_chain(test::furuta_urdf());
  ASSERT_EQ(chain.dof(), 2);
  const double mr = 0.257, lr = 0.0619, Jr = 9.98e-4, Lr = 0.2159;
  const double mp = 0.127, lp = 0.156, Jp = 1.2e-3, Jz = 1.4e-6, g = 9.81;
  std::mt19937 rng(3);
  for (int k = 0; k < 50; ++k) {
    VecNd q, qd;
    test::random_state(chain, rng, q, qd);
    const double s2 = std::sin(q(1)), c2 = std::cos(q(1));
    MatNd D;
    VecNd H;
    chain.massT(q, D);
    chain.biasT(q, qd, H);
    const double D11 = Jr + mr * lr * lr + mp * Lr * Lr + (mp * lp * lp + Jp) * s2 * s2 + Jz * c2 * c2;
    const double D12 = -mp * Lr * lp * c2;
    const double D22 = Jp + mp * lp * lp;
    EXPECT_NEAR(D(0, 0), D11, 1e-12);
    EXPECT_NEAR(D(0, 1), D12, 1e-12);
    EXPECT_NEAR(D(1, 0), D12, 1e-12);
    EXPECT_NEAR(D(1, 1), D22, 1e-12);
    // H = C qd + G from the Lagrangian: dD11/dq2 = 2 (mp lp^2 + Jp - Jz) s2 c2.
    const double a = (mp * lp * lp + Jp - Jz) * s2 * c2;
    const double H1 = 2.0 * a * qd(0) * qd(1) + mp * Lr * lp * s2 * qd(1) * qd(1);
    const double H2 = -a * qd(0) * qd(0) - mp * g * lp * s2;
    EXPECT_NEAR(H(0), H1, 1e-12);
    EXPECT_NEAR(H(1), H2, 1e-12);
  }
}

template <class Model>
void expect_symmetric_positive_definite(const Model& model, const RigidBodyChain* ranges, int samples) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-1.2, 1.2);
  for (int k = 0; k < samples; ++k) {
    VecNd q(model.dof()), qd(model.dof());
    if (ranges) {
      test::random_state(*ranges, rng, q, qd);
    } else {
      for (int i = 0; i < model.dof(); ++i) q(i) = angle(rng);
    }
    MatNd D;
    model.mass(q, D);
    ASSERT_EQ(D.rows(), model.dof());
    EXPECT_LT((D - D.transpose()).cwiseAbs().maxCoeff(), 1e-15) << model.name();
    const Eigen::SelfAdjointEigenSolver<MatNd> eig(D);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << model.name() << " at q = " << q.transpose();
  }
}

// Closed-form cart-pole: cart x = q1 [m] along +x, pole angle q2 about +y from upright, pole COM at
// distance l from the pivot: D = [[mc + mp, mp l c2], [mp l c2, Iyy + mp l^2]],
// H = (-mp l s2 q2'^2, -mp g l s2).
TEST(RigidBodyChain, CartPoleMatchesClosedForm) {
  const RigidBodyChain chain = load_urdf_chain(test::cartpole_urdf());
  ASSERT_EQ(chain.dof(), 2);
  EXPECT_EQ(chain.body(0).type, JointType::kPrismatic);
  EXPECT_EQ(chain.body(1).type, JointType::kRevolute);
  EXPECT_DOUBLE_EQ(chain.body(0).lower, -0.8);  // prismatic <limit> in metres
  EXPECT_DOUBLE_EQ(chain.body(0).upper, 0.8);
  EXPECT_DOUBLE_EQ(chain.body(0).damping, 0.5);
  const double mc = 0.8, mp = 0.15, l = 0.25, Iyy = 0.003125, g = 9.81;
  std::mt19937 rng(5);
  for (int k = 0; k < 50; ++k) {
    const auto [q, qd, D, H] = test::sample_dynamics(chain, rng);
    const double c2 = std::cos(q(1)), s2 = std::sin(q(1));
    EXPECT_NEAR(D(0, 0), mc + mp, 1e-12);
    EXPECT_NEAR(D(0, 1), mp * l * c2, 1e-12);
    EXPECT_NEAR(D(1, 1), Iyy + mp * l * l, 1e-12);
    EXPECT_NEAR(H(0), -mp * l * s2 * qd(1) * qd(1), 1e-12);
    EXPECT_NEAR(H(1), -mp * g * l * s2, 1e-12);
  }
}

TEST(RigidBodyChain, PhysicalModelsAreSymmetricPositiveDefiniteOverTheJointRange) {
  const auto furuta = make_physical_model(test::furuta_urdf(), {"arm"}, {"pendulum"}, {furuta_catalog_drive()});
  const auto leg = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"});
  expect_symmetric_positive_definite(*furuta, &furuta->chain(), 500);
  expect_symmetric_positive_definite(*leg, &leg->chain(), 500);
}

TEST(RigidBodyChain, NominalModelsAreSymmetricPositiveDefinite) {
  // Joint ranges of the robots: +-1.2 rad covers the balance region and the leg's limits.
  expect_symmetric_positive_definite(NominalFurutaN1(), nullptr, 500);
  expect_symmetric_positive_definite(NominalFurutaN2(), nullptr, 500);
  expect_symmetric_positive_definite(NominalLeg(), nullptr, 500);
}

// Jet evaluation: values equal the double evaluation; derivatives equal central differences.
template <class JetT>
void expect_jet_matches(const DynamicsModel& model, int dir_seed) {
  constexpr int N = JetT::DIMENSION;
  std::mt19937 rng(static_cast<unsigned>(dir_seed));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = model.dof();
  for (int k = 0; k < 20; ++k) {
    VecNd q(n), qd(n);
    std::array<VecNd, N> dq, dqd;
    for (int i = 0; i < n; ++i) {
      q(i) = u(rng);
      qd(i) = 3 * u(rng);
    }
    VecN<JetT> qj(n), qdj(n);
    for (int c = 0; c < N; ++c) {
      dq[c] = VecNd(n);
      dqd[c] = VecNd(n);
      for (int i = 0; i < n; ++i) {
        dq[c](i) = u(rng);
        dqd[c](i) = u(rng);
      }
    }
    for (int i = 0; i < n; ++i) {
      qj(i) = JetT(q(i));
      qdj(i) = JetT(qd(i));
      for (int c = 0; c < N; ++c) {
        qj(i).v[c] = dq[c](i);
        qdj(i).v[c] = dqd[c](i);
      }
    }
    MatNd D;
    VecNd H;
    model.mass(q, D);
    model.bias(q, qd, H);
    MatN<JetT> Dj;
    VecN<JetT> Hj;
    model.mass(qj, Dj);
    model.bias(qj, qdj, Hj);
    const double h = 1e-6;
    for (int c = 0; c < N; ++c) {
      MatNd Dp, Dm;
      VecNd Hp, Hm;
      model.mass(VecNd(q + h * dq[c]), Dp);
      model.mass(VecNd(q - h * dq[c]), Dm);
      model.bias(VecNd(q + h * dq[c]), VecNd(qd + h * dqd[c]), Hp);
      model.bias(VecNd(q - h * dq[c]), VecNd(qd - h * dqd[c]), Hm);
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(Hj(i).a, H(i), 1e-14 * (1 + std::abs(H(i)))) << model.name();
        EXPECT_NEAR(Hj(i).v[c], (Hp(i) - Hm(i)) / (2 * h), 1e-6 * (1 + std::abs(Hj(i).v[c]))) << model.name();
        for (int j = 0; j < n; ++j) {
          EXPECT_NEAR(Dj(i, j).a, D(i, j), 1e-15) << model.name();
          EXPECT_NEAR(Dj(i, j).v[c], (Dp(i, j) - Dm(i, j)) / (2 * h), 1e-7) << model.name();
        }
      }
    }
  }
}

TEST(RigidBodyChain, JetsMatchDoublesAndFiniteDifferences) {
  const auto furuta = make_physical_model(test::furuta_urdf(), {"arm"}, {"pendulum"}, {furuta_catalog_drive()});
  const auto leg = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"});
  const NominalFurutaN1 n1;
  const NominalFurutaN2 n2;
  const NominalLeg nl;
  const auto cartpole = make_physical_model(test::cartpole_urdf(), {"cart"}, {"pole"});
  const auto mixed = make_physical_model(test::mixed_chain_urdf(), {"j1", "j2", "j3"}, {"j4"});
  for (const DynamicsModel* m : std::initializer_list<const DynamicsModel*>{furuta.get(), leg.get(), &n1, &n2, &nl,
                                                                            cartpole.get(), mixed.get()}) {
    expect_jet_matches<Jet1>(*m, 1);
    expect_jet_matches<Jet2>(*m, 2);
  }
}

TEST(RigidBodyChain, GravityIsConfigurable) {
  RigidBodyChain chain = load_urdf_chain(test::furuta_urdf());
  VecNd q(2), qd = VecNd::Zero(2);
  q << 0.0, 0.5;
  VecNd H;
  chain.biasT(q, qd, H);
  const double g_default = H(1);
  chain.set_gravity(Eigen::Vector3d(0, 0, -2 * 9.81));
  chain.biasT(q, qd, H);
  EXPECT_NEAR(H(1), 2 * g_default, 1e-14);
  EXPECT_NEAR(g_default, -0.127 * 9.81 * 0.156 * std::sin(0.5), 1e-12);
}

// A general chain: rpy placements, a skew axis, full inertia tensors with rotated inertial frames,
// a continuous joint and links merged through fixed joints (one of them carrying the next movable joint).
constexpr const char* kGeneralUrdf = R"(<?xml version="1.0"?>
<robot name="general">
  <mujoco><compiler discardvisual="true" inertiafromgeom="false" balanceinertia="false"/></mujoco>
  <link name="world_base"/>
  <joint name="mount" type="fixed"><parent link="world_base"/><child link="base"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.2 -0.1 0.4"/></joint>
  <link name="base"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0.3 0.2 -0.5"/><axis xyz="0 0.6 0.8"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <link name="l1"><inertial><origin xyz="0.05 0.02 -0.01" rpy="0.4 0.1 0.7"/><mass value="0.7"/>
    <inertia ixx="0.004" ixy="0.0005" ixz="-0.0003" iyy="0.003" iyz="0.0002" izz="0.005"/></inertial></link>
  <joint name="bracket" type="fixed"><parent link="l1"/><child link="l1_bracket"/>
    <origin xyz="0.2 0.05 0" rpy="-0.3 0.5 0.2"/></joint>
  <link name="l1_bracket"><inertial><origin xyz="0.01 0 0.02" rpy="0 0 0"/><mass value="0.3"/>
    <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.002" iyz="0" izz="0.0015"/></inertial></link>
  <joint name="j2" type="continuous"><parent link="l1_bracket"/><child link="l2"/>
    <origin xyz="0.0 0.1 0.05" rpy="0.1 -0.6 0.3"/><axis xyz="1 0 0"/></joint>
  <link name="l2"><inertial><origin xyz="0 0.1 0.03" rpy="0.2 0.3 0"/><mass value="0.5"/>
    <inertia ixx="0.002" ixy="-0.0002" ixz="0.0001" iyy="0.001" iyz="0.0001" izz="0.0025"/></inertial></link>
  <joint name="sensor_mount" type="fixed"><parent link="l2"/><child link="sensor"/>
    <origin xyz="0.03 0.2 0" rpy="0.5 0 0"/></joint>
  <link name="sensor"><inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.25 0" rpy="0 0 1.0"/><axis xyz="0 0 -1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="l3"><inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="0.4"/>
    <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial></link>
</robot>
)";

TEST(RigidBodyChain, GeneralChainWithFixedJointsMatchesMujoco) {
  const peic::test::ScopedTempDir dir("peic_rigid_body_test");
  const std::string path = (dir / "general.urdf").string();
  std::ofstream(path) << kGeneralUrdf;
  const RigidBodyChain chain = load_urdf_chain(path);
  ASSERT_EQ(chain.dof(), 3);
  EXPECT_EQ(chain.body(0).joint_name, "j1");
  EXPECT_EQ(chain.body(1).joint_name, "j2");
  EXPECT_EQ(chain.body(2).joint_name, "j3");
  EXPECT_NEAR(chain.body(0).mass, 1.0, 1e-15);  // l1 + bracket
  EXPECT_NEAR(chain.body(1).mass, 0.6, 1e-15);  // l2 + sensor
  sim::MjModelPtr m = sim::load_mjcf(path);
  ASSERT_EQ(m->nv, 3);
  sim::MjDataPtr d = sim::make_data(*m);
  std::mt19937 rng(17);
  for (int k = 0; k < 200; ++k) {
    VecNd q, qd;
    test::random_state(chain, rng, q, qd);
    for (int i = 0; i < 3; ++i) {
      d->qpos[i] = q(i);
      d->qvel[i] = qd(i);
    }
    mj_forward(m.get(), d.get());
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> M;
    mj_fullM(m.get(), M.data(), d->qM);
    MatNd D;
    VecNd H;
    chain.massT(q, D);
    chain.biasT(q, qd, H);
    ASSERT_LT((D - M).cwiseAbs().maxCoeff(), 1e-9);
    ASSERT_LT((H - Eigen::Map<const Eigen::Vector3d>(d->qfrc_bias)).cwiseAbs().maxCoeff(), 1e-9);
    ASSERT_GT(std::abs(D(0, 1)), 1e-4);  // a coupled, non-trivial case
  }
}

}  // namespace
}  // namespace peic
