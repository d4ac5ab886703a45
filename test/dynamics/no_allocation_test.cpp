// massT/biasT (and forward_dynamics) of every model never touch the heap.
// Eigen's malloc guard reports through eigen_assert, which is compiled out in
// Release; this test routes it to a flag instead, so the check is always on.
#include "eigen_malloc_guard.hpp"  // first: before any Eigen header
#include <gtest/gtest.h>

#include "peic/dynamics/forward_dynamics.hpp"
#include "peic/dynamics/nominal_models.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "test_models.hpp"

namespace peic {
namespace {

int volatile_size() {
  volatile int n = 100;
  return n;
}

template <class JetT>
void evaluate_without_malloc(const DynamicsModel& model) {
  const int n = model.dof();
  VecN<JetT> q(n), qd(n);
  for (int i = 0; i < n; ++i) {
    q(i) = JetT(0.1 * (i + 1), 0);
    qd(i) = JetT(-0.2 * (i + 1));
  }
  MatN<JetT> D;
  VecN<JetT> H;
  g_eigen_assert_failed = false;
  Eigen::internal::set_is_malloc_allowed(false);
  model.mass(q, D);
  model.bias(q, qd, H);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_FALSE(g_eigen_assert_failed) << model.name() << " with Jet" << JetT::DIMENSION;
  EXPECT_EQ(D.rows(), n);
  EXPECT_GT(D(0, 0).a, 0.0);
}

TEST(NoAllocation, MassBiasAndForwardDynamics) {
  const auto furuta = make_physical_model(test::furuta_urdf(), {"arm"}, {"pendulum"}, {furuta_catalog_drive()});
  const auto leg = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"});
  Eigen::MatrixXd J(3, 3);
  J << 1, 0, 0, 0, 1, 0, 0, -1, 1;  // absolute top-link angle (coordinate_map.hpp)
  const auto leg_abs = make_physical_model(test::leg_urdf(), {"yaw", "hip"}, {"top"}, {}, "leg-absolute", J);
  const NominalFurutaN1 n1;
  const NominalFurutaN2 n2;
  const NominalLeg nl;
  for (const DynamicsModel* m : std::initializer_list<const DynamicsModel*>{furuta.get(), leg.get(), leg_abs.get(), &n1, &n2, &nl}) {
    const int n = m->dof();
    VecNd q = VecNd::Constant(n, 0.2), qd = VecNd::Constant(n, -0.5), u = VecNd::Constant(m->num_actuated(), 0.3);
    MatNd D;
    VecNd H, qdd;
    g_eigen_assert_failed = false;
    Eigen::internal::set_is_malloc_allowed(false);
    m->mass(q, D);
    m->bias(q, qd, H);
    const bool ok = forward_dynamics(*m, q, qd, u, qdd);
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_FALSE(g_eigen_assert_failed) << m->name();
    EXPECT_TRUE(ok) << m->name();
    EXPECT_EQ(qdd.size(), n);
    EXPECT_GT(D(0, 0), 0.0);
    evaluate_without_malloc<Jet1>(*m);
    evaluate_without_malloc<Jet2>(*m);
  }
}

TEST(NoAllocation, GuardDetectsAHeapAllocation) {
  // The guard itself works: a heap-sized Eigen vector created while forbidden trips it.
  g_eigen_assert_failed = false;
  Eigen::internal::set_is_malloc_allowed(false);
  Eigen::VectorXd v(volatile_size());
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(g_eigen_assert_failed);
  EXPECT_EQ(v.size(), 100);
}

}  // namespace
}  // namespace peic
