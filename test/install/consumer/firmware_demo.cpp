// A firmware-like control binary outside the peic tree: it links peic::peic
// alone (no MuJoCo, no LCM, no files) and runs the EIC law of eqs. (3)-(6)
// on the paper's nominal Furuta model S^n1 against a toy sensor stream.
#include <peic/control/controller.hpp>
#include <peic/control/robot_model.hpp>
#include <peic/core/version.hpp>
#include <peic/dynamics/nominal_models.hpp>
#include <peic/rt/histogram.hpp>
#include <peic/rt/periodic_clock.hpp>

#include <cmath>
#include <cstdio>

#ifdef PEIC_VERSION
#error "peic's build leaked its PEIC_VERSION definition into this consumer"
#endif

int main() {
  using namespace peic;
  const NominalFurutaN1 nominal;
  const control::RobotModel model(nominal);

  control::ControllerConfig cfg;
  control::SumOfSines arm;
  arm.terms = {{0.5, 1.0, 0.0}, {0.3, 1.5, 0.0}};  // theta1^d = 0.5 sin t + 0.3 sin 1.5t
  cfg.reference = control::Trajectory({arm});
  cfg.gains.kp1 = {{10, 50, 10, 60}};
  cfg.gains.kd1 = {{3, 10, 3, 13}};
  cfg.gains.kp2 = {{1000, 500, 1000, 1500}};
  cfg.gains.kd2 = {{100, 200, 100, 300}};
  cfg.u_max = VecNd::Constant(1, 10.0);
  cfg.rate_hz = 400.0;
  control::EicController controller(model, cfg);

  control::SensorReading s;
  s.q = VecNd::Zero(2);
  s.qd = VecNd::Zero(2);
  control::Command cmd;
  rt::LatencyHistogram step_us;
  double u_abs_max = 0.0;
  for (int k = 0; k < 400; ++k) {
    const double t = k / cfg.rate_hz;
    s.t = t;
    s.q[0] = 0.4 * std::sin(t);            // a toy stream, not a plant
    s.q[1] = 0.01 * std::sin(3.0 * t);
    const auto t0 = rt::monotonic_ns();
    controller.step(s, t, cmd);
    step_us.record((rt::monotonic_ns() - t0) * 1e-3);
    if (!std::isfinite(cmd.u[0])) return 1;
    u_abs_max = std::max(u_abs_max, std::abs(cmd.u[0]));
  }
  std::printf("peic %s (source %s): 400 EIC steps on %s, max |u| %.3f V, step p50 %.1f us\n", version(),
              source_revision(), nominal.name().c_str(), u_abs_max, step_us.percentile(0.5));
  return u_abs_max > 0.0 && u_abs_max <= 10.0 ? 0 : 1;
}
