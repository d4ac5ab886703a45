// A firmware author's control loop on the installed package: peic's loop owns the
// timing and the reactions (the supervisor's stale / NaN / range / grace checks,
// the safe stop, the exit report); this program gives the law -- the EIC law on
// the nominal Furuta model S^n1 -- and its own I/O: a toy encoder that goes
// silent after 0.5 s, and an "amplifier" variable.
#include <peic/control/controller.hpp>
#include <peic/control/robot_model.hpp>
#include <peic/dynamics/nominal_models.hpp>
#include <peic/rt/control_loop.hpp>

#include <cmath>
#include <cstdio>

namespace {

// This rig's I/O behind peic's link: read the encoder, write the amplifier.
class ToyRig final : public peic::rt::ControlLink {
 public:
  explicit ToyRig(peic::rt::Clock& clock) : clock_(clock), t0_(clock.now_ns()) {}
  bool receive(peic::rt::RobotState& s, std::int64_t /*until_ns: this encoder is read, never waited for*/) noexcept override {
    const std::int64_t now = clock_.now_ns();
    if (now - t0_ > 500'000'000) return false;  // the encoder dies at 0.5 s
    const double t = (now - t0_) * 1e-9;
    s.utime = (now - t0_) / 1000;
    s.receive_ns = now;
    s.q.resize(2);
    s.qd.setZero(2);
    s.q << 0.4 * std::sin(t), 0.01 * std::sin(3 * t);  // a toy stream, not a plant
    return true;
  }
  void send(const peic::rt::RobotState&, peic::rt::CommandMode mode, const peic::VecNd& u) noexcept override {
    amplifier = mode == peic::rt::CommandMode::kRun ? u[0] : 0.0;
  }
  double amplifier = 0.0;

 private:
  peic::rt::Clock& clock_;
  std::int64_t t0_;
};

}  // namespace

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
  rt::SafetyOptions so;
  so.grace_s = 0.05;
  rt::ControlLoop loop(lo, so, clock);
  ToyRig rig(clock);
  std::atomic<bool> stop{false};

  control::Command cmd;
  const rt::ExitReport& r = loop.run(rig, [&](const rt::RobotState& s, VecNd& u) {  // the law: state in, command out
    controller.step({s.utime * 1e-6, s.q, s.qd}, s.utime * 1e-6, cmd);
    u = cmd.u;
  }, stop);

  std::printf("%lld steps, %lld safe stops, exit %s, step p50 %.1f us, %lld deadline misses\n",
              static_cast<long long>(r.steps), static_cast<long long>(r.safe_events),
              r.cause == rt::ExitCause::kGraceExceeded ? "after the grace period" : "other", r.step_us.percentile(0.5),
              static_cast<long long>(r.deadline_misses));
  return r.steps > 0 && r.safe_events > 0 && r.cause == rt::ExitCause::kGraceExceeded &&
                 (r.exit_reasons & rt::kStale) && rig.amplifier == 0.0
             ? 0
             : 1;
}
