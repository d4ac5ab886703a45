// A firmware author's control loop on the installed package: peic's loop
// (timing, phase) and supervisor (stale / NaN / range / grace), the EIC law on
// the nominal Furuta model S^n1, and this program's own I/O -- a toy encoder
// that goes silent after 0.5 s, and an "amplifier" variable.
#include <peic/control/controller.hpp>
#include <peic/control/robot_model.hpp>
#include <peic/dynamics/nominal_models.hpp>
#include <peic/rt/control_loop.hpp>
#include <peic/rt/supervisor.hpp>

#include <cmath>
#include <cstdio>

int main() {
  using namespace peic;
  const NominalFurutaN1 nominal;
  control::ControllerConfig cfg;
  cfg.reference = control::Trajectory({control::SumOfSines{0.0, {{0.5, 1.0, 0.0}}}});
  cfg.gains.kp1 = {{10, 50, 10, 60}};
  cfg.gains.kd1 = {{3, 10, 3, 13}};
  cfg.gains.kp2 = {{1000, 500, 1000, 1500}};
  cfg.gains.kd2 = {{100, 200, 100, 300}};
  cfg.u_max = VecNd::Constant(1, 10.0);
  control::EicController controller(control::RobotModel(nominal), cfg);

  rt::MonotonicClock clock;
  rt::LoopOptions lo;               // 400 Hz
  lo.trigger = rt::Trigger::kClock; // this encoder is read, not pushed: a clock, not arrivals
  lo.phase_lock_ns = 0;
  rt::ControlLoop loop(lo, clock);
  rt::SafetyOptions so;
  so.grace_s = 0.05;
  rt::Supervisor supervisor(so, clock.now_ns());

  const std::int64_t t0 = clock.now_ns();
  control::SensorReading s{0.0, VecNd::Zero(2), VecNd::Zero(2)};
  std::int64_t sampled_ns = t0;
  double amplifier = 0.0;
  long steps = 0, safe = 0;
  auto read_encoder = [&](std::int64_t& receive_ns, std::int64_t /*until_ns: never waits*/) {
    const std::int64_t now = clock.now_ns();
    if (now - t0 > 500'000'000) return false;  // the encoder dies at 0.5 s
    s.t = (now - t0) * 1e-9;
    s.q << 0.4 * std::sin(s.t), 0.01 * std::sin(3 * s.t);  // a toy stream, not a plant
    receive_ns = sampled_ns = now;
    return true;
  };
  rt::ExitCause why = rt::ExitCause::kNone;
  std::atomic<bool> stop{false};
  loop.run(read_encoder, [&](const rt::Cycle& c) {
    rt::StateView view;
    view.receive_ns = sampled_ns;
    view.q = &s.q;
    view.qd = &s.qd;
    const rt::Verdict v = supervisor.check(c.wake_ns, view);
    if (v.reaction == rt::Reaction::kExit) { why = v.exit_cause; return rt::StepResult::kStop; }
    if (v.reaction == rt::Reaction::kSafeStop) { amplifier = 0.0; ++safe; return rt::StepResult::kDone; }
    control::Command cmd;
    controller.step(s, s.t, cmd);
    amplifier = cmd.u[0];
    ++steps;
    return std::isfinite(amplifier) ? rt::StepResult::kDone : rt::StepResult::kStop;
  }, stop);
  std::printf("%ld steps, %ld safe stops, exit %s, step p50 %.1f us, %lld deadline misses\n", steps,
              safe, why == rt::ExitCause::kGraceExceeded ? "after the grace period" : "other",
              loop.step_us().percentile(0.5), static_cast<long long>(loop.deadline_misses()));
  return steps > 0 && safe > 0 && why == rt::ExitCause::kGraceExceeded && amplifier == 0.0 ? 0 : 1;
}
