// The sampled loop of linearization.hpp, the LQR law and the gain design of design.hpp.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>

#include "peic/control/analysis.hpp"
#include "peic/control/config.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/control/design.hpp"
#include "peic/control/linearization.hpp"
#include "peic/core/robot.hpp"
#include "peic/dynamics/physical_model.hpp"

namespace peic::control {
namespace {

std::string repo() { return PEIC_SOURCE_DIR; }
std::string config(const std::string& name) { return repo() + "/configs/" + name; }

std::unique_ptr<PhysicalModel> furuta() {
  return make_physical_model(robot_description("furuta"), repo() + "/models/furuta/furuta.urdf");
}

ControllerConfig furuta_pd(double kp1, double kd1, double kp2, double kd2) {
  ControllerConfig c;
  c.reference = Trajectory::zero(1);
  c.gains.kp1 = {{kp1, 0, kp1, kp1}};
  c.gains.kd1 = {{kd1, 0, kd1, kd1}};
  c.gains.kp2 = {{kp2, 0, kp2, kp2}};
  c.gains.kd2 = {{kd2, 0, kd2, kd2}};
  c.u_max = VecNd::Constant(1, 1e9);
  c.rate_hz = 400;
  c.balance_coords = {0};
  c.bem.time_budget_s = 0;
  return c;
}

// A scalar unstable plant x+ = a x + u: the Riccati equation X = a^2 X - a^2 X^2 / (r + X) + q has the
// positive root; K = a X / (r + X), and a - K is inside the unit circle.
TEST(Dlqr, ScalarRiccatiSolution) {
  const double a = 1.1, q = 1.0, r = 0.5;
  const Eigen::MatrixXd K = dlqr(Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Ones(1, 1),
                                 Eigen::MatrixXd::Constant(1, 1, q), Eigen::MatrixXd::Constant(1, 1, r));
  // X^2 + (r (1 - a^2) - q) X - q r = 0
  const double b = r * (1 - a * a) - q, X = 0.5 * (-b + std::sqrt(b * b + 4 * q * r));
  EXPECT_NEAR(K(0, 0), a * X / (r + X), 1e-10);
  EXPECT_LT(std::abs(a - K(0, 0)), 1.0);
}

TEST(Dlqr, UnstabilizablePairIsRefused) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2) * 1.5, B = Eigen::MatrixXd::Zero(2, 1);
  B(0, 0) = 1;  // the second state is unstable and not reachable
  EXPECT_THROW(dlqr(A, B, Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Ones(1, 1)), std::invalid_argument);
  EXPECT_THROW(dlqr(A, B, Eigen::MatrixXd::Identity(2, 2), -Eigen::MatrixXd::Ones(1, 1)), std::invalid_argument);
}

// Without delay the sampled loop is analysis.hpp's (the same ZOH, filter and step); a delay
// moves the spectral radius towards 1 and past it.
TEST(SampledLoop, MatchesTheAnalysisLoopAndTheDelayCosts) {
  auto m = furuta();
  const RobotModel rm(*m);
  EicController c(rm, furuta_pd(10, 3, 1000, 100));
  const LinearizedLoop L = linearize_closed_loop(*m, c, VecNd::Zero(2), 400, 50);
  const ControllerJacobian Jc = controller_jacobian(c, VecNd::Zero(2), VecNd::Zero(2), 0.0);
  const PlantJacobian Jp = plant_jacobian(rm, VecNd::Zero(2), VecNd::Zero(2), Jc.u0);
  SampledLoopOptions o;
  o.rate_hz = 400;
  o.velocity_cutoff_hz = 50;
  const SampledLoop s0 = sampled_loop(Jp, Jc, o);
  EXPECT_NEAR(s0.spectral_radius, L.spectral_radius, 1e-6);
  o.delay_s = 1.0 / 400;
  const double r1 = sampled_loop(Jp, Jc, o).spectral_radius;
  o.delay_s = 20.0 / 400;
  const double r20 = sampled_loop(Jp, Jc, o).spectral_radius;
  EXPECT_LT(r1, 1.0);
  EXPECT_GT(r20, 1.0);
  o.delay_s = -1;
  EXPECT_THROW(sampled_loop(Jp, Jc, o), std::invalid_argument);
}

// A stable scalar loop z+ = a z + w, u = c z: Var(u) = c^2 W / (1 - a^2).
TEST(SampledLoop, NoiseToInputIsTheLyapunovSolution) {
  SampledLoop l;
  l.Phi = Eigen::MatrixXd::Constant(1, 1, 0.9);
  l.G = Eigen::MatrixXd::Ones(1, 1);
  l.C = Eigen::MatrixXd::Constant(1, 1, 2.0);
  l.E = Eigen::MatrixXd::Zero(1, 1);
  l.spectral_radius = 0.9;
  const Eigen::VectorXd rms = input_noise_rms(l, Eigen::MatrixXd::Constant(1, 1, 0.01));
  EXPECT_NEAR(rms[0], std::sqrt(4.0 * 0.01 / (1 - 0.81)), 1e-9);
  l.spectral_radius = 1.2;
  EXPECT_TRUE(std::isinf(input_noise_rms(l, Eigen::MatrixXd::Constant(1, 1, 0.01))[0]));
}

TEST(Variants, TheDrawIsReproducibleAndWithinItsSpread) {
  auto m = furuta();
  std::vector<std::vector<std::pair<std::string, double>>> f1, f2;
  const auto a = physical_variants(*m, 5, 0.25, 3, &f1);
  const auto b = physical_variants(*m, 5, 0.25, 3, &f2);
  ASSERT_EQ(a.size(), 5u);
  EXPECT_EQ(f1, f2);
  for (const auto& v : f1) {
    EXPECT_EQ(v.size(), 7u);  // 1 length, 2 x (mass, com, damping)
    for (const auto& [name, x] : v) {
      EXPECT_GE(x, 0.75) << name;
      EXPECT_LE(x, 1.25) << name;
    }
  }
  MatNd D0, D1;
  m->mass(VecNd::Zero(2), D0);
  a[0]->mass(VecNd::Zero(2), D1);
  EXPECT_GT((D0 - D1).norm(), 1e-6);  // a variant is another plant
  EXPECT_THROW(physical_variants(*m, 1, 1.0, 1), std::invalid_argument);
}

// The LQR law (controller.hpp, kLqr) on the Furuta's physical model: K from the Riccati solution
// about the upright equilibrium stabilizes the sampled loop with the sensors' filter.
TEST(Lqr, StabilizesTheFurutaAboutUpright) {
  auto m = furuta();
  const RobotModel rm(*m);
  ControllerConfig c = furuta_pd(10, 3, 1000, 100);
  c.lqr_q = Eigen::Vector4d(10, 10, 1, 1);
  c.lqr_r = Eigen::VectorXd::Ones(1);
  LqrController lqr(rm, c);
  EXPECT_EQ(lqr.model().lqr_gain.rows(), 1);
  EXPECT_EQ(lqr.model().lqr_gain.cols(), 4);
  const LinearizedLoop L = linearize_closed_loop(*m, lqr, VecNd::Zero(2), 400, 50);
  EXPECT_TRUE(L.stable_discrete()) << L.spectral_radius;
  c.lqr_r = Eigen::VectorXd::Constant(1, -1.0);
  EXPECT_THROW(LqrController(rm, c), std::invalid_argument);
  c.lqr_r = Eigen::VectorXd::Ones(1);
  c.lqr_q = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(LqrController(rm, c), std::invalid_argument);
}

DesignProblem furuta_problem(const ControllerSetup& s, const RobotModel& rm) {
  DesignProblem p{s, rm, {rm}, {}, {}, {}, {}, s.run.balance_loss_limit, 4, 6.0, {}};
  p.loop.rate_hz = s.run.rate_hz;
  p.loop.velocity_cutoff_hz = 50;
  p.loop.delay_s = 1.0 / s.run.rate_hz;
  p.encoder_step = {2 * M_PI / 4096, 2 * M_PI / 4096};
  p.noise_cov = Eigen::MatrixXd::Identity(2, 2) * std::pow(2 * M_PI / 4096, 2) / 12;
  return p;
}

// The paper's Furuta gains at Sigma = 0 meet every limit (spectral radius 0.995 as in
// configs/README.md); their schedule's corner with every gain at its max does not.
TEST(Design, PaperFurutaGainsAndTheirMaxCorner) {
  ControllerSetup s = load_controller_setup(config("furuta_eic_physical.yaml"));
  const ControllerStack st = make_controller(s, repo());
  const RobotModel rm(*st.model);
  const DesignProblem p = furuta_problem(s, rm);
  ControllerSetup k0 = s;
  for (auto* v : {&k0.gains.kp1, &k0.gains.kd1, &k0.gains.kp2, &k0.gains.kd2})
    for (ScheduledGain& g : *v) g.max = g.k0;
  const DesignEvaluation e0 = evaluate_design(p, k0, true);
  EXPECT_TRUE(e0.feasible) << e0.summary();
  EXPECT_NEAR(e0.worst_spectral_radius, 0.995, 0.002);
  EXPECT_TRUE(e0.simulated_balanced);
  const DesignEvaluation e = evaluate_design(p, s, false);
  EXPECT_FALSE(e.feasible);
  EXPECT_NE(e.summary().find("at the gains' max"), std::string::npos) << e.summary();
}

// A design meets every limit it reports, and an impossible limit is named.
TEST(Design, FurutaDesignMeetsItsLimitsOrSaysWhich) {
  ControllerSetup s = load_controller_setup(config("furuta_eic_physical.yaml"));
  const ControllerStack st = make_controller(s, repo());
  const RobotModel rm(*st.model);
  DesignProblem p = furuta_problem(s, rm);
  const GainDesign d = design_gains(p);
  EXPECT_TRUE(d.evaluation.feasible) << d.evaluation.summary();
  for (const LimitCheck& c : d.evaluation.checks) EXPECT_LE(c.excess, 0.0) << c.name;
  EXPECT_LT(d.margins.spectral_radius, 1.0);
  EXPECT_GE(1.0 / d.margins.gain_low, p.limits.gain_margin - 1e-6);
  p.limits.noise_fraction = 1e-6;
  const GainDesign bad = design_gains(p);
  EXPECT_FALSE(bad.evaluation.feasible);
  EXPECT_NE(bad.evaluation.summary().find("encoder noise"), std::string::npos) << bad.evaluation.summary();
  p.limits.gain_margin = 0.5;
  EXPECT_THROW(design_gains(p), std::invalid_argument);
}

}  // namespace
}  // namespace peic::control
