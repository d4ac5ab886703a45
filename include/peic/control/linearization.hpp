// The sampled closed loop linearized about a point of the reference, as the design
// (design.hpp) and the LQR law see it:
//  * the plant D qdd + H(q, qd, qdd) = B u of a RobotModel (the physical or nominal model,
//    or S^gp of eq. (16)), its Jacobians about (q, qd, u) by central differences;
//  * the controller's own step() about the same point (frozen time t), du = Kq dq + Kqd dqd;
//  * between them what a real loop has: a zero-order hold at the rate, the input acting
//    `delay_s` after its sample (a real-time loop: up to one period), the sensors'
//    derivative filter v_k = a v_{k-1} + (1 - a)(q_k - q_{k-1}) / T (sim/sensors.hpp), and
//    the encoders' quantization as white noise w on the measured q (variance delta^2 / 12).
// State of the sampled loop z_k = (dx_k, q^m_{k-1}, v_{k-1}, u_{k-1} .. u_{k-L}):
//   z_{k+1} = Phi z_k + G w_k,   u_k = C z_k + E w_k.
#pragma once

#include <Eigen/Core>

#include "peic/control/controller.hpp"
#include "peic/control/robot_model.hpp"

namespace peic::control {

/// The continuous plant about (q, qd, u): d(q, qd)/dt = Ap d(q, qd) + Bp du.
struct PlantJacobian {
  Eigen::MatrixXd Ap, Bp;  ///< 2N x 2N, 2N x n
  Eigen::VectorXd qdd;     ///< the plant's qdd at the point
};
/// Central differences through the plant's forward dynamics (with a residual: the implicit
/// row D qdd + H^gp(q, qd, qdd) = B u solved by Newton). Throws std::invalid_argument for a
/// singular inertia.
PlantJacobian plant_jacobian(const RobotModel& plant, const VecNd& q, const VecNd& qd, const VecNd& u);

/// qdd of the plant for input u; false if its inertia (with the residual's slope) is singular.
bool plant_acceleration(const RobotModel& plant, ResidualWorkspace* ws, const VecNd& q, const VecNd& qd,
                        const VecNd& u, VecNd& qdd);

/// The controller about a reading (q, qd) at time t: du = Kq dq + Kqd dqd; u0 its (unsaturated) input.
/// Each evaluation starts from a reset controller (the BEM warm start at rest, fresh derivative
/// history): the law must be a static map of the reading (BEM derivative not `filtered`).
struct ControllerJacobian {
  Eigen::MatrixXd Kq, Kqd;
  Eigen::VectorXd u0;
};
ControllerJacobian controller_jacobian(BalanceController& controller, const VecNd& q, const VecNd& qd, double t);

struct SampledLoopOptions {
  double rate_hz = 400.0;
  double velocity_cutoff_hz = 50.0;  ///< the sensors' derivative filter; <= 0: exact velocities, no filter state
  double delay_s = 0.0;              ///< the input acts this long after its sample (>= 0)
  double input_gain = 1.0;           ///< the loop gain: the plant gets input_gain * du (gain margins)
};

struct SampledLoop {
  Eigen::MatrixXd Phi, G, C, E;  ///< z+ = Phi z + G w, u = C z + E w
  double spectral_radius = 0.0;  ///< max |eig(Phi)|
};
/// Throws std::invalid_argument for a non-positive rate or a negative delay.
SampledLoop sampled_loop(const PlantJacobian& plant, const ControllerJacobian& ctl, const SampledLoopOptions& opt);

/// ZOH discretization over T: Phi = exp(Ap T), Gam = int_0^T exp(Ap s) ds Bp.
void zoh(const Eigen::MatrixXd& Ap, const Eigen::MatrixXd& Bp, double T, Eigen::MatrixXd& Phi, Eigen::MatrixXd& Gam);

/// Steady-state RMS of each input driven by white measurement noise of covariance W
/// (model coordinates), through the loop: u = C z + E w with P = Phi P Phi^T + G W G^T.
/// Infinite for an unstable loop.
Eigen::VectorXd input_noise_rms(const SampledLoop& loop, const Eigen::MatrixXd& W);

/// The discrete algebraic Riccati equation's stabilizing solution's gain:
/// u = -K x minimizes sum x^T Q x + u^T R u for x+ = A x + B u (structure-preserving doubling).
/// Throws std::invalid_argument when it does not converge (no stabilizing solution).
Eigen::MatrixXd dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R);

}  // namespace peic::control
