// Closed-form inverse kinematics of one 6-DOF leg: the six joint angles that put the sole
// frame at a pose given in the base (pelvis) frame. Exact to rounding, a few trig calls,
// no iteration; the numerical whole-body solver (whole_body_ik.hpp) is the reference it is
// tested against.
//
// Chain form (checked by init() on the model at zero joint angles)
// ----------
// base --fixed--> J0 --> J1 --> J2 --> J3 --> J4 --> J5 --fixed--> sole
// six revolute joints, any fixed placements (offsets and rotations) between them, and:
//   hip     the axes of J0, J1, J2 meet in one point H (a spherical hip, any axis order);
//           consecutive hip axes not parallel (J0/J1, J1/J2: the Euler decomposition).
//   ankle   the axes of J4 and J5 meet in one point A, and are not parallel.
//   knee    J3's axis passes neither through H nor through A, so that the hip-ankle
//           distance |H - A| changes with the knee angle.
// H is then fixed in the base frame whatever q0..q2, and A fixed in the sole frame
// whatever q4, q5 (each lies on the axes that move it). init() ends with a self-check: the
// model's own forwardKinematics() at two sample configurations, solved back. Nothing else
// is needed: HRP-4's
// planar knee (knee and ankle pitch parallel to the hip pitch) is the common case, and its
// 19 mm knee offset along the pitch axis is just one of the offsets the formulas carry,
// but the closed form below does not rely on the parallel axes.
//
// Solution (frames: K = J3's frame at zero knee angle, i.e. J2 * placement of J3)
// --------
//   1. Knee, law of cosines. H is a fixed point h in K, A a fixed point a in J3, and J3
//      turns about its axis u through K's origin, so
//        |H - A|^2 = |h|^2 + |a|^2 - 2 h . Rot(u, q3) a
//                  = |h|^2 + |a|^2 - 2 [ (h.u)(a.u) + rho cos(q3 - phi) ]
//      with rho, phi from the components of h and a normal to u (the offsets along u, as
//      HRP-4's 19 mm, only enter the constant term). |H - A| comes from the target; two
//      solutions symmetric about the straight knee q_straight = phi + pi (largest |H - A|):
//      q3 = q_straight +- delta, the sign taken from q_near.
//   2. Ankle, the hip seen from the foot. The vector A->H is known in the sole frame (from
//      the target) and, once q3 is known, in J4's zero frame; the two ankle rotations about
//      intersecting axes must map the first onto the second: Paden-Kahan subproblem 2,
//      Rot(u4, q4) Rot(u5, q5) w = v, two solutions (the second turns the ankle pitch by
//      about pi), the one nearest q_near taken. For HRP-4 this is "ankle roll and pitch
//      from the direction of the hip point in the foot frame".
//   3. Hip, from the remaining rotation. With q3..q5 the rotation K->sole is known, so the
//      target gives Rot(u0, q0) Rot(u1, q1) Rot(u2, q2) = N (axes in the base frame at
//      zero): subproblem 2 on N u2 for (q0, q1), then q2 from N alone (subproblem 1); two
//      solutions, the one nearest q_near taken.
// "Nearest q_near" for the ankle and hip pairs: the smaller sum of squared angle
// differences, compared on angles approximated to 1e-5 rad (only the chosen pair's are then
// computed exactly). Each angle is finally taken modulo 2 pi nearest its q_near value.
// Joint limits are not checked (the caller does). Unreachable: |H - A| outside the knee's
// range, or no ankle (or hip) rotation maps the hip direction as the target needs (e.g.
// HRP-4's hip along the foot's x axis, which the 19 mm knee offset cannot meet).
// Singular targets (straight knee: both knee branches meet; an angle left undetermined, as
// the hip yaw when the hip roll turns the pitch axis onto the yaw axis) still get an exact
// solution, the undetermined angle taken from q_near.
//
// Real time: init() does all the analysis and precomputation; solve() is noexcept,
// allocation-free, fixed-size Eigen only, one acos and five atan (no sin or cos), about
// 3100 instructions.
#pragma once

#include "softwalk/kinematics.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>

namespace softwalk {

/// Why a leg chain has no closed form (LegIk::init), or what solve() met.
enum class LegIkStatus : int {
  Ok = 0,
  Unreachable = 1,    ///< target outside the chain's reach (q_out untouched)
  NotApplicable = 2,  ///< init() not called or the chain is not of a supported form
  InvalidInput = 3,   ///< non-finite target or q_near, or a null pointer (q_out untouched)
};
const char* toString(LegIkStatus status);

class LegIk {
 public:
  /// Analyses the chain and precomputes the solver's constants. leg_joints: the 6 joint
  /// indices hip -> ankle (RobotDescription::leg_joints resolved by model.jointIndex);
  /// sole_frame: the sole frame index. Returns false (and then applicable() is false) when
  /// an index is invalid or the chain is not of the form above, with *why (if not null)
  /// naming the failed condition and the joints concerned; true clears *why. The model is
  /// not referenced after init().
  bool init(const KinematicModel& model, const std::array<int, 6>& leg_joints, int sole_frame,
            std::string* why);
  bool applicable() const { return applicable_; }

  /// The 6 joint angles (leg_joints order) that put the sole frame at sole_in_base (the
  /// sole pose in the base frame). q_near (6 values, the current leg angles) selects the
  /// branch: the knee bent to the same side of straight as q_near's, the ankle and hip
  /// solutions nearest q_near, each angle modulo 2 pi nearest q_near. Writes q_out only
  /// on Ok. No joint-limit check. cos_sin_out (if not null, 12 values, written on Ok):
  /// cos q_k, sin q_k for k = 0..5, which the solution has on the way (a forward
  /// kinematics of the leg needs no trigonometry).
  LegIkStatus solve(const Eigen::Isometry3d& sole_in_base, const double* q_near, double* q_out,
                    double* cos_sin_out = nullptr) const noexcept;

  /// Knee angle of the straight leg (largest hip-ankle distance), in [-pi, pi].
  double kneeStraightAngle() const { return knee_straight_; }
  /// Range of the hip-ankle distance |H - A| over all knee angles [m].
  double minHipAnkleDistance() const { return distance_min_; }
  double maxHipAnkleDistance() const { return distance_max_; }
  /// Hip point H in the base frame; ankle point A in the sole frame [m].
  const Eigen::Vector3d& hipPointInBase() const { return hip_in_base_; }
  const Eigen::Vector3d& anklePointInSole() const { return ankle_in_sole_; }

 private:
  bool applicable_ = false;

  // Hip: Rot(hip_axis_[0], q0) Rot(hip_axis_[1], q1) Rot(hip_axis_[2], q2) = N, axes in the
  // base frame at zero angles; N = R_base_sole (F R_K_sole)^T, F the product of the fixed
  // rotations base -> K.
  std::array<Eigen::Vector3d, 3> hip_axis_;
  Eigen::Vector3d hip_q2_ref_;         ///< unit vector normal to hip_axis_[2], for q2
  Eigen::Vector3d hip_fixed_t_axis2_;  ///< F^T hip_axis_[2]
  Eigen::Vector3d hip_fixed_t_ref_;    ///< F^T hip_q2_ref_
  Eigen::Vector3d hip_in_base_;

  // Knee (in K, J3's zero frame): H at knee_h_, A at knee_a_ in J3, axis knee_axis_.
  Eigen::Vector3d knee_axis_;
  Eigen::Vector3d knee_h_;
  Eigen::Vector3d knee_a_;
  double knee_const_ = 0.0;  ///< |h|^2 + |a|^2 - 2 (h.u)(a.u)
  double knee_rho_ = 0.0;    ///< |h_n| |a_n|, their components normal to u
  double knee_straight_ = 0.0;
  double knee_straight_c_ = 1.0;  ///< cos and sin of knee_straight_
  double knee_straight_s_ = 0.0;
  double distance_min_ = 0.0;
  double distance_max_ = 0.0;

  // Ankle (in J4's zero frame): Rot(ankle_axis_[0], q4) Rot(ankle_axis_[1], q5) w = v with
  // w = ankle_w_fixed_ * (A->H in the sole frame) and v = fixed_j3_j4_^T (Rot(knee_axis_,
  // -q3) knee_h_ - knee_a_), A->H in J4's zero frame.
  Eigen::Matrix3d fixed_j3_j4_;  ///< rotation of J4's placement (J3 -> J4 zero frame)
  std::array<Eigen::Vector3d, 2> ankle_axis_;  ///< J4's axis; J5's axis in J4's frame
  Eigen::Matrix3d ankle_w_fixed_;  ///< fixed rotations J4 -> J5 zero frame -> sole
  Eigen::Vector3d ankle_in_sole_;
};

}  // namespace softwalk
