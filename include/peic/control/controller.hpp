// EIC-based balance control: EIC, eqs. (3)-(6), and PEIC, eqs. (23)-(25),
// on a RobotModel (the physical model, or S^gp of eq. (16)).
//
// One step, shared by both laws:
//   v^ext   = qdd_a^d - k_p1(Sigma_a) e_a - k_d1(Sigma_a) edot_a          eq. (19)
//   qhat_u^e = argmin ||Gamma(q_u; v^ext)||                               eq. (20)
//   v_u^int = qdd_u^e - k_p2(Sigma_u) ehat_u - k_d2(Sigma_u) edot_u       eq. (21)
// then a law-specific commanded acceleration qdd* of all coordinates and
//   u = [Dbar qdd* + H^gp(x*)]_a,  x* = (q, qd, qdd*)              eqs. (6), (25)
// with qdd*_u = v_u^int, the unactuated acceleration the law imposes; with an
// exact model the closed loop is qdd = qdd* (error dynamics of eq. (26)).
//
// The unactuated rows with a GP (GpSolve::kNewton, the default). H^gp depends
// on qdd through x = (q, qd, qdd) (eq. (16)), so the row the law enforces,
//   g(z) = [Dbar qdd*(z) + Hbar + mu(q, qd, qdd*(z))]_u = 0,
// is nonlinear in the unknown actuated accelerations z (EIC: all of qdd_a,
// eq. (5); PEIC: qdd_au, eq. (25), with qdd_aa = v_a^ext fixed; qdd_u = v_u^int
// in both). It is solved by Newton's method, J = dg/dz = Dbar_{u,z} + dmu_u/dz
// analytically (ResidualModel::mean_free, only qdd_z free in the GP input) through the GP
// mean, warm-started from the last step's qdd*:
//   z+ = J^T (J J^T)^-1 (J z - g)   (EIC, n > m: the min-norm solution of the
//        linearized row, = D_ua^+ of eq. (5) when mu does not depend on qdd;
//        n = m and PEIC: the plain Newton step z - J^-1 g),
// each step bounded to |dz|_inf <= newton_max_step. A near-singular J
// (sigma_min(J) < newton_singular_tol sigma_max(Dbar_{u,z})) or a non-finite
// iterate falls back to the last qdd* (counted: ControllerData::gp_solve_failures).
// Why not a fixed point on qdd (GpSolve::kFixedPoint, the old gp_passes): it
// converges only if |dmu_u/dz| < |Dbar_{u,z}|; on the data manifold
// dmu_u/dqdd_a = Dbar_uu D_uu^-1 D_ua - Dbar_ua, which for the Furuta S^n2
// (Dbar_ua = +0.01) is about -0.03: ratio -3, divergent (test/control/laws_test.cpp).
// The gains are scheduled on the variances at (q, qd, previous qdd*) (the
// variance at x* would feed back into v^ext and so into x* itself).
//
// Design decisions (see docs in configs/README.md):
//  * the BEM derivatives in eq. (21) are neglected by default (qdot_u^e =
//    qddot_u^e = 0) or, optionally, qdot_u^e is a first-order filtered
//    difference of the BEM, both come from the BEM along the reference, or both
//    from the implicit-function derivative of Gamma = 0 (kImplicit, below); the
//    pole analysis (analysis.hpp, configs/README.md) decides;
//  * kImplicit: qhat_u^e(t) is defined by Gamma(qhat_u^e; p) = 0, eq. (20), with
//    p = (q_a, qd_a, v^ext) the measured state and eq. (19). Along the motion the
//    external loop assumes, qdd_a = v^ext (eq. (3)), the derivatives of p are
//      p' = (qd_a, v, v'),  p'' = (v, v', v''),
//      v'  = qddd_a^d - k_p1 e_a' - k_d1 e_a'',   e_a''  = v - qdd_a^d,
//      v'' = q''''_a^d - k_p1 e_a'' - k_d1 e_a''', e_a''' = v' - qddd_a^d
//    (the gains held at this step's values), and
//      qdot_u^e  = -Gamma_u^-1 Gamma_p p',   qddot_u^e = -Gamma_u^-1 Gamma_p p'',
//    with Gamma_u = dGamma/dq_u, Gamma_p p', Gamma_p p'' exact (forward-mode Jets
//    through the model and the GP mean). Kept: every term linear in p' and p'';
//    neglected: the curvature terms of d^2 Gamma / dt^2 that are quadratic in
//    (qdot_u^e, p') (second derivatives of Gamma; zero in the linearization about
//    rest, so they do not move the poles). A static function of (state, t):
//    linearize_closed_loop covers it;
//  * D_ua^+ of eq. (5) is the Moore-Penrose inverse D_ua^T (D_ua D_ua^T)^-1
//    (the paper's (D^T D)^-1 D^T is singular for n > m; both equal
//    V Lambda^+ U^T of eq. (7) for full-rank D_ua).
//
// Model and data apart (after Pinocchio's Model / Data): ControllerModel is the
// immutable part (robot model with its GP residual, law, settings), ControllerData
// the preallocated workspace of one run, the GP queries' scratch included;
// step(model, data, reading, t, command) is the algorithm. One ControllerModel
// serves any number of runs, on any threads, each with its own ControllerData.
// BalanceController bundles one of each for callers that want a single object.
#pragma once

#include <utility>
#include <memory>
#include <vector>

#include "peic/control/bem.hpp"
#include "peic/control/gains.hpp"
#include "peic/control/io.hpp"
#include "peic/control/trajectory.hpp"

namespace peic::control {

/// kLqr: the textbook baseline on the same terms (same model, sensors, rate and limits):
/// u = u_ff - K (x - x_ref), K the discrete LQR gain (linearization.hpp, dlqr) of the model
/// linearized at its equilibrium q_eq (q_a = the reference's offsets, q_u at rest balanced),
/// sampled with a ZOH at the rate; x_ref = (q_a^d, qhat_u^e, qd_a^d, qdot_u^e) with the BEM of
/// eq. (20) along the reference (as BemDerivative::kReference), and the feedforward
/// u_ff = [Dbar qdd_ref + H^gp]_a at (q_ref, qd_ref, qdd_ref = (qdd_a^d, qddot_u^e)).
enum class ControlLaw { kEic, kPeic, kLqr };
/// The BEM derivatives qdot_u^e, qddot_u^e of eq. (21): neglected; qdot_u^e from a
/// filtered difference of the estimate; both from the BEM along the reference
/// (eq. (20) at q_a = q_a^d, qd_a = qd_a^d, v^ext = qdd_a^d: state-independent
/// feedforward, so the closed loop keeps the poles of kNeglect); or both from the
/// implicit-function derivative of Gamma = 0 along the measured state (file comment).
enum class BemDerivative { kNeglect, kFiltered, kReference, kImplicit };
/// How the unactuated rows are solved for qdd* when H^gp depends on qdd (see above).
enum class GpSolve { kNewton, kFixedPoint };

/// Immutable settings of one controller (from the experiment config).
struct ControllerConfig {
  Trajectory reference;            ///< q_a^d, n coordinates
  GainSchedule gains;              ///< eqs. (19), (21)
  VecNd u_max;                     ///< |u_i| <= u_max_i, n entries
  BemOptions bem;
  BemDerivative bem_derivative = BemDerivative::kNeglect;
  double bem_derivative_cutoff_hz = 5.0;  ///< for kFiltered
  /// First-order low-pass on the BEM estimate that eq. (21) tracks [Hz]; 0: off
  /// (the solver's own solution, warm start of the next solve, stays unfiltered).
  double bem_filter_hz = 0.0;
  double rate_hz = 400.0;                 ///< control rate (step period for the filter)
  std::vector<int> balance_coords;        ///< PEIC: indices of q_au within q_a (m entries), eq. (23)
  /// With a GP: the solve of the unactuated rows (see the file comment).
  GpSolve gp_solve = GpSolve::kNewton;
  int newton_iterations = 8;         ///< kNewton: at most this many Newton steps
  double newton_tolerance = 1e-12;   ///< kNewton: stop when |g|_inf <= tol (1 + |Dbar_u qdd*| + |Hbar_u|)
  double newton_max_step = 200.0;    ///< kNewton: |dz|_inf per step [rad/s^2]
  double newton_singular_tol = 1e-3; ///< kNewton: fallback when sigma_min(J) < tol sigma_max(Dbar_{u,z})
  /// kFixedPoint only: how often H^gp is evaluated per step. Pass 1 uses the previous
  /// qdd* in x = (q, qd, qdd); each further pass re-evaluates at this step's qdd*.
  int gp_passes = 2;
  /// kLqr: the diagonals of the state weight Q (2N entries: q, then qd) and the input weight R
  /// (n entries) of the discrete LQR (control/design.hpp chooses them).
  Eigen::VectorXd lqr_q, lqr_r;
};

/// The LQR gain's storage: n x 2N, no heap in the loop.
using LqrGain = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDof, 2 * kMaxDof>;

/// The immutable part of a controller: the robot model (physical, or S^gp of
/// eq. (16)), the law, its settings and the constants derived from them. One
/// model serves any number of ControllerData.
struct ControllerModel {
  /// Validates the settings against the model: std::invalid_argument naming the problem.
  ControllerModel(const RobotModel& robot, ControllerConfig config, ControlLaw law);

  RobotModel robot;
  ControllerConfig config;
  ControlLaw law;
  std::vector<bool> is_au;               ///< PEIC: the q_au of eq. (23) within q_a (n entries); EIC: empty
  double bem_filter_a = 0.0;             ///< first-order filter poles exp(-2 pi f / rate)
  double bem_derivative_a = 0.0;
  LqrGain lqr_gain;                      ///< kLqr: K of u = u_ff - K (x - x_ref)
  VecNd lqr_q_eq;                        ///< kLqr: the equilibrium the model was linearized at
  int n() const { return robot.n(); }
  int m() const { return robot.m(); }
};

/// Workspace and the latest internals (for logs and analysis). Preallocated by
/// reset(); step() writes it without allocating. Move-only (it owns the residual
/// model's workspace).
struct ControllerData {
  ControllerData() = default;
  /// Sized for `model` (reset(model, *this)).
  explicit ControllerData(const ControllerModel& model);

  VecNd qa_ref, qda_ref, qdda_ref;  ///< q_a^d and derivatives
  VecNd e_a, ed_a;                  ///< external errors
  VecNd var;                        ///< GP variances, all channels (Sigma_a then Sigma_u)
  VecNd kp1, kd1, kp2, kd2;         ///< scheduled gains of this step
  VecNd v_ext;                      ///< eq. (19)
  VecNd qe, qe_prev, qe_dot;        ///< BEM estimate eq. (20) as eq. (21) uses it, its previous value, its derivative
  VecNd qe_solve;                   ///< the solver's last solution of eq. (20) (warm start; qe = qe_solve unless filtered)
  VecNd qe_ddot;                    ///< qddot_u^e used in eq. (21) (kReference, kImplicit; else 0)
  VecNd qddda_ref, qdddda_ref;      ///< kImplicit: third and fourth derivatives of q_a^d
  long implicit_failures = 0;       ///< kImplicit: steps with a singular or non-finite Gamma_u (derivatives 0)
  VecNd qe_ref[3];                  ///< kReference: the BEM along the reference at t - h, t, t + h
  VecNd ref_q, ref_qd, ref_qa, ref_qda, ref_qdda;  ///< kReference scratch
  double ref_t = 0.0;               ///< kReference: t of qe_ref[1]
  bool ref_started = false;
  long ref_bem_failures = 0;        ///< kReference: reference BEM solves that failed (last value kept)
  VecNd e_u;                        ///< ehat_u = q_u - qhat_u^e
  VecNd v_u_int;                    ///< eq. (21)
  VecNd qdd_cmd;                    ///< qdd* (all coordinates)
  VecNd qdd_gp;                     ///< the previous step's qdd* (gain variances, Newton warm start)
  MatNd D;                          ///< Dbar(q)
  VecNd H;                          ///< H^gp at x* = (q, qd, qdd*) (kNewton) -- what u uses
  VecNd Hbar;                       ///< Hbar(q, qd) of the nominal model
  BemStatus bem;                    ///< last BEM solve
  int gp_iterations = 0;            ///< Newton steps of this step's row solve
  double gp_row_residual = 0.0;     ///< |g|_inf of the unactuated rows at qdd* (with a GP)
  bool gp_solve_ok = true;          ///< this step's row solve converged (else: fallback or unconverged)
  long steps = 0, bem_failures = 0, bem_timeouts = 0, saturations = 0;
  long gp_solve_failures = 0;       ///< fallbacks to the last qdd* (singular J / non-finite)
  long gp_solve_unconverged = 0;    ///< Newton hit newton_iterations (last iterate used if |g| decreased)
  bool started = false;
  double x[3 * kMaxDof] = {};       ///< GP input scratch
  /// The residual model's query scratch (model.robot.residual()->make_workspace()); null
  /// without a residual model.
  std::unique_ptr<ResidualWorkspace> residual_ws;
};

/// Back to rest for `model`: every vector sized, the BEM warm start at q_u = 0, counters 0.
/// Allocates only the residual workspace, the first time `data` is reset for a model with a
/// residual (setup; may throw std::bad_alloc then); after that allocation-free.
void reset(const ControllerModel& model, ControllerData& data);

/// One control step from the sensors at time t (file comment). Allocation-free, noexcept;
/// `data` must have been reset() for this model.
void step(const ControllerModel& model, ControllerData& data, const SensorReading& s, double t, Command& out) noexcept;

/// A ControllerModel with its ControllerData, for callers that want one object.
class BalanceController {
 public:
  BalanceController(const RobotModel& robot, ControllerConfig config, ControlLaw law)
      : model_(robot, std::move(config), law) {
    control::reset(model_, data_);
  }
  virtual ~BalanceController() = default;
  BalanceController(const BalanceController&) = delete;
  BalanceController& operator=(const BalanceController&) = delete;

  /// One control step from the sensors at time t. Allocation-free, noexcept.
  void step(const SensorReading& s, double t, Command& out) noexcept { control::step(model_, data_, s, t, out); }
  /// Forget the run's state (BEM warm start back to q_u = 0, counters to 0). Allocation-free.
  void reset() { control::reset(model_, data_); }

  const ControllerModel& model() const { return model_; }
  const ControllerData& data() const { return data_; }
  const ControllerConfig& config() const { return model_.config; }
  const RobotModel& robot_model() const { return model_.robot; }
  ControlLaw law() const { return model_.law; }

 private:
  ControllerModel model_;
  ControllerData data_;
};

/// EIC, eqs. (3)-(6): v^int = -D_ua^+ (H_u + D_uu v_u^int) for all of q_a.
class EicController final : public BalanceController {
 public:
  EicController(const RobotModel& robot, ControllerConfig config)
      : BalanceController(robot, std::move(config), ControlLaw::kEic) {}
};

/// The LQR baseline (ControlLaw::kLqr).
class LqrController final : public BalanceController {
 public:
  LqrController(const RobotModel& robot, ControllerConfig config)
      : BalanceController(robot, std::move(config), ControlLaw::kLqr) {}
};

/// PEIC, eqs. (23)-(25): q_a = [q_aa; q_au]; q_aa follows v_a^ext, q_au
/// balances: vhat^int = -(Dbar^u_ua)^-1 (H_un + Dbar_uu vhat_u^int),
/// H_un = Dbar^a_ua v_a^ext + H_u^gp. config.balance_coords names q_au.
class PeicController final : public BalanceController {
 public:
  PeicController(const RobotModel& robot, ControllerConfig config)
      : BalanceController(robot, std::move(config), ControlLaw::kPeic) {}
};

}  // namespace peic::control
