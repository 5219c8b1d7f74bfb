// Whole-body kinematics (pipeline step 7, DESIGN.md section 1): the floating-base pose
// and the joint angles that put both soles and the COM where the upper layers ask, keep
// the torso and the pelvis upright and the rest of the body near half-sitting, within
// the joint position and velocity limits. The paper solves this with a QP; Debian 12
// ships no small C++ QP solver, so this is a weighted, damped, box-constrained
// least-squares solver in Eigen (DESIGN.md section 3, "the whole-body solver").
//
// Problem
// -------
// Unknowns: x = (base pose in world, q), linearised as the generalized velocity of
// kinematics.hpp, dx = [ base linear (world) ; base angular (world) ; dq ] (nv = 36 for
// HRP-4). The base pose is an internal quantity: a position-controlled robot is sent q
// only. Each tick minimises
//   E(x) = 1/2 sum_tasks || W_t^(1/2) e_t(x) ||^2
// with the task errors e_t (world frame, "desired minus current"):
//   feet    [p_des - p ; log(R_des R^T)] of each sole frame (6 each; both feet always,
//           with separate weights in contact and in swing),
//   COM     c_des - c (3, per-axis weights),
//   torso   log(R_des R^T) of the torso frame (3, weights on world x, y, z: roll, pitch
//           and yaw for a near-upright torso),
//   pelvis  log(R_des R^T) of the base frame (3, same),
//   posture q_ref - q per joint (upper body: chest, neck, arms; the legs' weight is
//           separate and 0 by default, see below).
// "Priority" is given by weights: feet in contact 100, COM 1, swing foot 1e-2, torso
// and pelvis orientations 1e-2, posture 1e-3 by default (they matter only when not
// everything can be met). The legs carry no posture term by default, so that the low-weight
// tasks (orientations, posture) act only on DOFs that the feet and the COM do not need:
// given the pelvis orientation and the upper body, the 12 leg joints and the 3 pelvis
// coordinates are exactly what the 12 foot and 3 COM equations fix. Hence a reachable
// foot/COM target is met exactly (no weighting bias), while the weights still decide
// among the low-priority tasks (e.g. an upright torso against the chest's half-sitting
// pitch).
//
// Iteration (Levenberg-Marquardt, a few per tick, all in buffers sized at init)
// ---------
//   1. FK and Jacobians at the current x (kinematics.hpp), the stacked weighted system
//      A dx ~ b, H = A^T A + W_posture, g = A^T b + W_posture (q_ref - q).
//   2. Damping lambda = s * (damping_error_gain * E_high + damping_min), E_high half the
//      unweighted squared foot and COM error (Sugihara's choice of the LM damping: large
//      while the targets are far or unreachable, vanishing near the solution; unweighted
//      so that the contact weights do not over-damp the COM), s a scale that grows 10x on
//      a rejected step and relaxes after accepted ones. Keeps straight-knee
//      singularities finite.
//   3. Box: each dq_i within the position limits and, with limit_joint_velocity, within
//      +-velocity_limit * velocity_limit_scale * dt_s of the q the tick started from.
//      Solved by an active-set loop on (H + lambda I) dx = g: violated joints are fixed
//      at their bound and the rest re-solved (the system keeps its size: a fixed row and
//      column become identity), joints whose multiplier has the wrong sign are released.
//      The result is clamped to the box, so limits hold even if the loop ran out.
//   4. The trial x + dx is accepted only if E does not increase; otherwise lambda grows
//      tenfold and step 3 is repeated (a few times). E is therefore non-increasing over
//      the iterations and over ticks with fixed targets: no jump, no divergence.
//   5. Stop when the feet and the COM are within tolerance and the last step is below
//      step_tolerance, at max_iterations, or when no step decreases E or the steps
//      vanish (stalled: the best effort for an unreachable target).
//
// Closed-form legs (the fast path, leg_ik.hpp)
// ----------------
// When both legs are chains that LegIk solves in closed form (intersecting hip axes, a
// planar knee, intersecting ankle axes: HRP-4 and many humanoids) and the legs carry no
// posture term, the minimiser above is known in advance for reachable, consistent
// targets: the 12 foot and 3 COM equations are met exactly; the remaining coordinates
// (pelvis orientation, every joint not in a leg) enter only the low-priority tasks, whose
// errors all vanish when the pelvis takes its target orientation and the other joints
// their posture - provided the torso target is the torso orientation that this gives
// (the controller's targets are built so). solve() then does, instead of the iteration:
//   - pelvis orientation := its target, non-leg joints := the posture;
//   - pelvis position p: Newton on c(p) = c_des, where each evaluation places both feet
//     by LegIk (so they are exact) and runs forward kinematics of the legs for the COM.
//     Each leg's mass-weighted COM is modelled as L = m f + G(p - f) (f its sole
//     target): dG/d(p - f) is a 3x3 Broyden estimate per leg, updated within each tick
//     (started from finite differences at half-sitting). p starts from a prediction: the
//     last solution moved by the COM target's change, each leg moved to first order by its
//     sole target's translation and turn and the pelvis's turn (the turn terms by finite
//     differences at half-sitting), plus what the last tick's prediction missed. Along a
//     walk three ticks in four then need no Newton step: one evaluation of the legs;
//   - accepted only if the COM converges, every joint stays inside the tick's box
//     (position limits and velocity budget) and the torso error is within tolerance;
//     otherwise the numerical iteration runs from the tick's input as if there were no
//     fast path. The result then carries kIkClosedForm.
// A few forward-kinematics passes instead of Jacobians and 36 x 36 factorisations. The
// numerical solver stays the general path and the reference the fast one is tested
// against (test/core/whole_body_ik_test.cpp).
//
// Real time: init() validates and sizes everything and may throw; solve() never
// allocates, throws, locks or does I/O (decompositions are constructed with their size
// at init and computed into their own storage).
#pragma once

#include "softwalk/kinematics.hpp"
#include "softwalk/leg_ik.hpp"
#include "softwalk/robot_description.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace softwalk {

struct WholeBodyIkConfig {
  // Iterations.
  int max_iterations = 5;            ///< LM iterations per solve() (>= 1)
  int max_damping_retries = 4;       ///< tries with 10x damping when a step increases E
  int max_active_set_iterations = 4;  ///< box-constraint passes per step (>= 1)

  // Tolerances for "converged" (feet and COM) and for stopping early.
  double position_tolerance_m = 1e-6;      ///< feet and COM position error
  double orientation_tolerance_rad = 1e-6;  ///< feet orientation error
  /// Stop once the feet and the COM are within tolerance and the last step's max |dx|
  /// (m or rad) is below this: Gauss-Newton leaves an error of order step^2.
  double step_tolerance = 1e-3;
  /// A step below this ends the solve even if not converged (nothing moves any more).
  double min_step = 1e-10;

  // Weights on squared errors: position [1/m^2], orientation [1/rad^2], posture [1/rad^2].
  // Feet in contact weigh most (they stand for the QP's contact constraints), then the
  // COM, then a swing foot: an out-of-reach swing target must not drag the body with it.
  // When two tasks conflict, each gives way in inverse proportion to its weight (e.g. the
  // COM sags by w_swing / (w_swing + w_com) of what a swing foot lacks), so ratios of
  // 100 make a near-strict priority; reachable targets are met exactly whatever the
  // weights.
  double foot_position_weight_contact = 100.0;
  double foot_orientation_weight_contact = 100.0;
  double foot_position_weight_swing = 0.01;
  double foot_orientation_weight_swing = 0.01;
  Eigen::Vector3d com_weight = Eigen::Vector3d::Constant(1.0);  ///< world x, y, z
  /// Torso / pelvis orientation, about world x (roll), y (pitch), z (yaw).
  Eigen::Vector3d torso_orientation_weight = Eigen::Vector3d(1e-2, 1e-2, 1e-2);
  Eigen::Vector3d pelvis_orientation_weight = Eigen::Vector3d(1e-2, 1e-2, 1e-2);
  double posture_weight = 1e-3;      ///< every joint not in a leg
  double leg_posture_weight = 0.0;   ///< leg joints; > 0 biases the feet and the COM

  // Damping of the LM step (units of H, i.e. of the weights times m^2 or rad^2).
  double damping_min = 1e-6;
  double damping_error_gain = 1.0;

  // Limits.
  double dt_s = 0.005;                 ///< control period: the per-tick velocity budget
  bool limit_joint_velocity = true;    ///< |q_out - q_in| <= vmax * scale * dt per joint
  double velocity_limit_scale = 1.0;   ///< fraction of the URDF velocity limits, > 0
  double position_limit_margin_rad = 0.0;  ///< stay this far inside the URDF limits

  // Closed-form legs (see the header comment): used where both legs allow it.
  bool closed_form_legs = true;
  int closed_form_max_iterations = 6;  ///< Newton steps on the pelvis position (>= 1)
};

/// What solve() is asked to reach this tick (world frame).
struct WholeBodyIkTargets {
  std::array<Eigen::Isometry3d, 2> sole_pose_world{Eigen::Isometry3d::Identity(),
                                                   Eigen::Isometry3d::Identity()};  ///< by index(Side)
  std::array<bool, 2> in_contact{true, true};  ///< selects the contact or swing weights
  Eigen::Vector3d com_pos_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d torso_orientation_world = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d pelvis_orientation_world = Eigen::Matrix3d::Identity();
  /// Posture to regularise towards (numJoints() entries); nullptr: half-sitting.
  const Eigen::VectorXd* posture = nullptr;
};

/// Bits of WholeBodyIkResult::flags.
enum WholeBodyIkFlag : std::uint32_t {
  kIkConverged = 1u << 0,            ///< feet and COM within tolerance
  kIkMaxIterations = 1u << 1,        ///< stopped at max_iterations before converging
  kIkStalled = 1u << 2,              ///< no step decreased E: best effort (unreachable?)
  kIkPositionLimitActive = 1u << 3,  ///< some joint ends on a position limit
  kIkVelocityLimitActive = 1u << 4,  ///< some joint used its whole per-tick budget
  kIkInputClamped = 1u << 5,         ///< the given q violated the limits and was projected
  kIkInvalidInput = 1u << 6,         ///< non-finite target/state or wrong size: untouched
  kIkNotInitialized = 1u << 7,       ///< solve() before init(): untouched
  kIkClosedForm = 1u << 8,           ///< solved by the closed-form legs (no iteration)
};

struct WholeBodyIkResult {
  std::uint32_t flags = 0;
  int iterations = 0;         ///< accepted LM steps (closed form: pelvis Newton steps)
  int factorizations = 0;     ///< Cholesky factorisations (cost measure)
  std::array<double, 2> sole_position_error_m{0.0, 0.0};      ///< |p_des - p|, by index(Side)
  std::array<double, 2> sole_orientation_error_rad{0.0, 0.0};  ///< |log(R_des R^T)|
  double com_error_m = 0.0;                ///< |c_des - c|
  double torso_orientation_error_rad = 0.0;
  double pelvis_orientation_error_rad = 0.0;
  double posture_error_rms_rad = 0.0;      ///< over the joints with a posture weight
  double cost = 0.0;                       ///< E at the output

  bool converged() const { return (flags & kIkConverged) != 0; }
  bool valid() const { return (flags & (kIkInvalidInput | kIkNotInitialized)) == 0; }
};

/// Upright orientation between two feet: zero roll and pitch, the yaw of the mean of the
/// two soles' headings (their x axes projected on the ground), well defined across +-pi.
Eigen::Matrix3d uprightOrientationBetween(const Eigen::Matrix3d& left_sole_world,
                                          const Eigen::Matrix3d& right_sole_world);

class WholeBodyIk {
 public:
  WholeBodyIk() = default;

  /// Keeps a reference to `model` (it must outlive this object). Looks up the sole,
  /// torso and leg frames/joints named in `robot`, builds the half-sitting posture and
  /// sizes all buffers. Throws std::invalid_argument naming the offending field (unknown
  /// frame or joint, non-finite or negative weight, iterations < 1, dt <= 0, ...).
  void init(const KinematicModel& model, const RobotDescription& robot,
            const WholeBodyIkConfig& config = {});

  /// One tick, in place: starts from (base_pose_world, q) (warm start: the previous
  /// solution) and leaves the best configuration found there. q always ends within the
  /// position limits (less the margin) and, with limit_joint_velocity, within the
  /// per-tick budget of its input. On kIkInvalidInput / kIkNotInitialized nothing is
  /// changed.
  WholeBodyIkResult solve(const WholeBodyIkTargets& targets, Eigen::Isometry3d& base_pose_world,
                          Eigen::Ref<Eigen::VectorXd> q) noexcept;

  bool initialized() const { return model_ != nullptr; }
  const WholeBodyIkConfig& config() const { return config_; }
  /// Half-sitting from the robot description (joints not listed at 0), within limits.
  const Eigen::VectorXd& halfSitting() const { return half_sitting_; }
  /// Effective position limits (URDF limits less the margin).
  const Eigen::VectorXd& lowerLimit() const { return lower_; }
  const Eigen::VectorXd& upperLimit() const { return upper_; }
  /// Per-joint posture weights in use.
  const Eigen::VectorXd& postureWeights() const { return posture_weight_; }
  int soleFrame(Side side) const { return sole_frame_[static_cast<size_t>(index(side))]; }
  int torsoFrame() const { return torso_frame_; }
  /// Whether the closed-form path is available (both legs solvable, no leg posture term,
  /// enabled), and if not, why (for logs at init).
  bool closedFormLegs() const { return closed_form_; }
  const std::string& closedFormUnavailableReason() const { return closed_form_why_not_; }

 private:
  /// Evaluates FK at (base, q) into data_, the task errors into b_ and the costs.
  bool evaluate(const WholeBodyIkTargets& targets, const Eigen::VectorXd& q_ref,
                const Eigen::Isometry3d& base, const Eigen::VectorXd& q, double& cost,
                double& cost_high);
  /// The task errors and costs of the configuration that data_ holds (FK done).
  bool evaluateErrors(const WholeBodyIkTargets& targets, const Eigen::VectorXd& q_ref,
                      const Eigen::Isometry3d& base, const Eigen::VectorXd& q, double& cost,
                      double& cost_high);
  /// The closed-form path into base/q_cur_/data_/e_; false: not applicable this tick
  /// (q_cur_ and data_ are then scratch).
  bool solveClosedForm(const WholeBodyIkTargets& targets, const Eigen::VectorXd& q_ref,
                       Eigen::Isometry3d& base, double& cost, WholeBodyIkResult& result);
  /// Init: the legs' LegIk (if the closed form applies) and dc/dp at half-sitting.
  void initClosedForm(const RobotDescription& robot,
                      const std::array<std::array<int, 6>, 2>& leg_joint,
                      const Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1>& is_leg,
                      std::string why_not);
  /// The errors and costs from the given frame poses and COM (world).
  bool taskErrors(const WholeBodyIkTargets& targets, const Eigen::VectorXd& q_ref,
                  const Eigen::Isometry3d& base, const Eigen::VectorXd& q,
                  const std::array<const Eigen::Isometry3d*, 2>& sole_pose,
                  const Eigen::Matrix3d& torso_orientation, const Eigen::Vector3d& com,
                  double& cost, double& cost_high);
  /// FK of the leg subtrees at (base, q_cur_) into leg_pose_ and leg_mass_com_world_ (per leg);
  /// right after placeLegs(), whose cos and sin of the leg angles it uses.
  void legKinematics(const Eigen::Isometry3d& base);
  /// The rigid rest of the body at the posture q_ref (cached while q_ref does not change).
  bool refreshUpperBody(const Eigen::VectorXd& q_ref);
  /// Both feet by LegIk at the base pose, into q_cur_ (legs only); false if unreachable.
  bool placeLegs(const WholeBodyIkTargets& targets, const Eigen::Isometry3d& base);
  /// Whether the feet and the COM errors of the last evaluation are within tolerance.
  bool highPriorityConverged() const;
  /// Fills A_ (weighted Jacobians) at the configuration last evaluated.
  void buildJacobians();
  /// Box-constrained solve of (H_ + lambda I) dx = g_ into dx_; returns factorizations.
  int solveBox(double lambda);
  void fillResult(double cost, WholeBodyIkResult& result) const;
  /// Flags from the final configuration, the result's errors, and the output.
  void finish(WholeBodyIkResult& result, double cost, Eigen::Isometry3d& base_cur,
              Eigen::Isometry3d& base_pose_world, Eigen::Ref<Eigen::VectorXd> q) const;

  const KinematicModel* model_ = nullptr;
  WholeBodyIkConfig config_;
  int nv_ = 0;
  int nj_ = 0;
  std::array<int, 2> sole_frame_{-1, -1};
  int torso_frame_ = -1;

  Eigen::VectorXd half_sitting_;
  Eigen::VectorXd lower_, upper_;      ///< effective position limits
  Eigen::VectorXd max_step_;           ///< per-tick velocity budget [rad]
  Eigen::VectorXd posture_weight_;     ///< per joint
  Eigen::Matrix<double, 21, 1> row_sqrt_weight_;  ///< of the rows of A_ this tick

  // Workspace (sized at init).
  std::optional<KinematicData> data_;  ///< constructed at init (needs the model)
  Eigen::Matrix<double, 6, Eigen::Dynamic> J6_;   ///< frame Jacobian scratch
  Eigen::Matrix<double, 3, Eigen::Dynamic> J3_;   ///< COM Jacobian scratch
  Eigen::Matrix<double, 21, Eigen::Dynamic> A_;   ///< weighted task Jacobians (21 x nv)
  Eigen::Matrix<double, 21, 1> b_;                ///< weighted task errors
  Eigen::Matrix<double, 21, 1> e_;                ///< unweighted task errors
  Eigen::MatrixXd H_;       ///< A^T A + W_posture
  Eigen::MatrixXd M_;       ///< damped, with the active set substituted
  Eigen::VectorXd g_;       ///< A^T b + W_posture (q_ref - q)
  Eigen::VectorXd rhs_;
  Eigen::VectorXd dx_;
  Eigen::VectorXd lo_, hi_;  ///< box on dx for the joints (base unbounded)
  Eigen::VectorXd box_lo_, box_hi_;  ///< absolute bounds on q this tick
  Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1> active_;  ///< -1 lower, 0 free, +1 upper
  Eigen::VectorXd q_start_;  ///< the input q, projected into the limits
  Eigen::VectorXd q_cur_;    ///< current iterate
  Eigen::VectorXd q_trial_;
  /// cos, sin of each joint of q_cur_ that placeLegs() set (2 per joint; legKinematics()
  /// reads the leg joints' from here instead of calling the trigonometry again).
  Eigen::VectorXd leg_cos_sin_;
  Eigen::VectorXd posture_err_;
  Eigen::LLT<Eigen::MatrixXd> llt_;

  // Closed-form legs.
  bool closed_form_ = false;
  std::string closed_form_why_not_;
  std::array<LegIk, 2> leg_ik_;
  std::array<std::array<int, 6>, 2> leg_joint_{};
  Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1> is_leg_;  ///< per joint
  // A leg's mass-weighted COM L = m f + G(p - f) (f its sole target, p the pelvis, the
  // orientations held): leg_jac_ is dG/d(p - f), a Broyden estimate per leg updated by
  // every pair of evaluations, within a tick and from one tick to the next.
  std::array<Eigen::Matrix3d, 2> leg_jac_init_{Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()};
  std::array<Eigen::Matrix3d, 2> leg_jac_{Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()};
  /// dL/dtheta of each leg (pelvis axes) for a turn of its sole target (from half-sitting,
  /// then learnt along large turns) and for a turn of the pelvis, the feet held.
  std::array<Eigen::Matrix3d, 2> leg_sole_turn_jac_init_{Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero()};
  std::array<Eigen::Matrix3d, 2> leg_sole_turn_jac_{Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero()};  ///< learnt
  std::array<Eigen::Vector3d, 2> sole_turn_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};  ///< this tick's, pelvis axes
  std::array<Eigen::Matrix3d, 2> leg_pelvis_turn_jac_{Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero()};
  std::array<double, 2> leg_mass_{0.0, 0.0};
  double com_matrix_init_det_ = 1.0;  ///< det of pelvisComMatrix() at half-sitting
  /// M dc/dp with the feet held: m_up I + K_0 + K_1.
  Eigen::Matrix3d pelvisComMatrix() const {
    return upper_mass_ * Eigen::Matrix3d::Identity() + leg_jac_[0] + leg_jac_[1];
  }
  /// The last converged closed-form solve: pelvis pose, sole targets, leg sums m c.
  bool have_last_ = false;
  Eigen::Vector3d last_p_ = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, 2> last_foot_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<Eigen::Vector3d, 2> last_leg_mc_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  Eigen::Matrix3d last_pelvis_R_ = Eigen::Matrix3d::Identity();
  /// Per leg: the first-order prediction of this tick's first evaluation, and what the
  /// last first evaluation differed from its prediction by (zero after a reset).
  std::array<Eigen::Vector3d, 2> predicted_mc_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<Eigen::Vector3d, 2> last_miss_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<Eigen::Matrix3d, 2> last_sole_R_{Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()};
  struct LegFrame {
    int frame = -1;
    int slot = -1;         ///< in leg_pose_
    int parent_slot = -1;  ///< in leg_pose_; -1 - side for a leg's first frame
    int joint = -1;
    int axis = -1;           ///< the joint turns about +-this coordinate axis; -1: general
    double axis_sign = 1.0;
    double mass = 0.0;
  };
  std::vector<LegFrame> leg_frames_;  ///< both leg subtrees, parents first
  std::array<size_t, 3> leg_frames_begin_{0, 0, 0};  ///< leg k: [begin[k], begin[k + 1])
  std::array<int, 2> leg_root_frame_{-1, -1};
  std::array<int, 2> leg_sole_slot_{-1, -1};
  template <typename T>
  using AlignedVector = std::vector<T, Eigen::aligned_allocator<T>>;
  AlignedVector<Eigen::Isometry3d> leg_pose_;  ///< world, by slot
  std::array<Eigen::Isometry3d, 2> leg_parent_in_base_{Eigen::Isometry3d::Identity(),
                                                       Eigen::Isometry3d::Identity()};
  std::array<Eigen::Vector3d, 2> leg_mass_com_world_{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  double upper_mass_ = 0.0;
  Eigen::Vector3d upper_mass_com_base_ = Eigen::Vector3d::Zero();  ///< sum m c, base frame
  Eigen::Matrix3d upper_torso_in_base_ = Eigen::Matrix3d::Identity();
  Eigen::VectorXd upper_q_;  ///< the posture the cache was computed at
  bool upper_valid_ = false;
};

}  // namespace softwalk
