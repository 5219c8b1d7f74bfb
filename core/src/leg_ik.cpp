// Closed-form leg inverse kinematics. The chain form, the geometry and the reasons are in
// leg_ik.hpp; frame names J0..J5, K, H, A as there.
#include "softwalk/leg_ik.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace softwalk {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;
/// Axes meet when their lines pass within this of each other [m] (URDF numbers are exact
/// or carry rounding, far below this).
constexpr double kIntersectionTolerance_m = 1e-9;
/// Axes that must differ: sine of their angle at least this (the subproblems divide by it).
constexpr double kMinAxisSine = 1e-6;
/// The knee axis must pass at least this far from H and from A [m]: the lever arms of the
/// law of cosines (rho is their product).
constexpr double kMinKneeLever_m = 1e-6;
/// Rounding allowance of the reach tests, relative: a target just at the straight knee or
/// at the edge of the ankle's reach is clamped onto it rather than refused.
constexpr double kReachTolerance = 1e-12;
/// init()'s self-check: FK of the model at sample angles, solved back, to this [rad].
constexpr double kSelfCheckTolerance_rad = 1e-8;

/// x + 2 pi k in [-pi, pi]. The common case (angles near q_near) takes no floor, and is
/// then exact.
double wrapToPi(double x) {
  if (x >= -M_PI && x <= M_PI) return x;
  return x - kTwoPi * std::floor(x / kTwoPi + 0.5);
}

/// angle + 2 pi k nearest ref.
double nearest(double angle, double ref) { return ref + wrapToPi(angle - ref); }

/// atan2 through atan of the ratio of the smaller to the larger magnitude: |ratio| <= 1, so
/// its rounding moves the angle by at most ~1e-16 rad. glibc's atan2 takes about twice as
/// long as its atan (five of them are half of solve()'s libm time). (y, x) not both zero.
double atan2ByAtan(double y, double x) {
  if (std::abs(x) >= std::abs(y)) {
    const double a = std::atan(y / x);
    if (x >= 0.0) return a;
    return y >= 0.0 ? a + M_PI : a - M_PI;
  }
  const double a = -std::atan(x / y);
  return y > 0.0 ? a + 0.5 * M_PI : a - 0.5 * M_PI;
}

/// atan2 to 1e-5 rad (Abramowitz & Stegun 4.4.49 on the octant), a few multiplications: only
/// to choose between two solutions, whose angles are then computed exactly.
double approxAtan2(double y, double x) {
  const double ax = std::abs(x);
  const double ay = std::abs(y);
  if (ay == 0.0 && ax == 0.0) return 0.0;
  const bool steep = ay > ax;
  const double t = steep ? ax / ay : ay / ax;
  const double t2 = t * t;
  double a = t * (0.9998660 + t2 * (-0.3302995 + t2 * (0.1801410 + t2 * (-0.0851330 + t2 * 0.0208351))));
  if (steep) a = 0.5 * M_PI - a;
  if (x < 0.0) a = M_PI - a;
  return y < 0.0 ? -a : a;
}

/// x turned by the angle whose cosine and sine are (c, s) about the unit axis u (Rodrigues).
Eigen::Vector3d rotate(const Eigen::Vector3d& u, double c, double s, const Eigen::Vector3d& x) {
  return c * x + s * u.cross(x) + ((1.0 - c) * u.dot(x)) * u;
}

/// An angle with its cosine and sine (the solver builds rotations from atan2's arguments
/// instead of calling cos/sin again).
struct Turn {
  double angle;
  double c;
  double s;
};

/// Paden-Kahan subproblem 1, unnormalised: (sine, cosine) times |p_n| |q_n| of the angle
/// about the unit axis u that turns p onto q (p_n, q_n their components normal to u).
struct RawTurn {
  double s;
  double c;
};

/// False when p or q lies along u: any angle turns p onto q.
bool defined(const RawTurn& raw, const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
  return raw.s * raw.s + raw.c * raw.c > 1e-28 * (p.squaredNorm() * q.squaredNorm());
}

RawTurn rawAngleTaking(const Eigen::Vector3d& u, const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
  return {u.dot(p.cross(q)), p.dot(q) - u.dot(p) * u.dot(q)};
}

/// The exact angle of a raw turn, taken nearest ref; ref itself when undefined.
Turn exactTurn(const RawTurn& raw, bool defined, double ref) {
  if (!defined) return {ref, std::cos(ref), std::sin(ref)};
  const double r = std::sqrt(raw.s * raw.s + raw.c * raw.c);
  return {nearest(atan2ByAtan(raw.s, raw.c), ref), raw.c / r, raw.s / r};
}

Turn angleTaking(const Eigen::Vector3d& u, const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                 double ref) {
  const RawTurn raw = rawAngleTaking(u, p, q);
  return exactTurn(raw, defined(raw, p, q), ref);
}

/// Paden-Kahan subproblem 2: Rot(u1, t1) Rot(u2, t2) w = v for unit, non-parallel u1, u2
/// through one point, |w| = |v|. The middle vector c = Rot(u2, t2) w = Rot(u1, -t1) v keeps
/// w's component along u2 and v's along u1: c = alpha u1 + beta u2 + gamma (u1 x u2), with
/// gamma^2 from |c| = |w|; the two signs of gamma are the two solutions. Returns the one
/// nearest (n1, n2) (sum of squared angle differences, compared to 1e-5 rad), its angles
/// taken modulo 2 pi nearest n1, n2. False when gamma^2 < 0: no rotation pair maps w onto v.
bool rotationsTaking(const Eigen::Vector3d& u1, const Eigen::Vector3d& u2,
                     const Eigen::Vector3d& w, const Eigen::Vector3d& v, double n1, double n2,
                     Turn& t1, Turn& t2) {
  const double g = u1.dot(u2);
  const double den = 1.0 - g * g;  // |u1 x u2|^2 > 0 (checked at init)
  const double a = u1.dot(v);
  const double b = u2.dot(w);
  const double alpha = (a - g * b) / den;
  const double beta = (b - g * a) / den;
  const double r2 = 0.5 * (w.squaredNorm() + v.squaredNorm());
  const double gamma2 = (r2 - alpha * alpha - beta * beta - 2.0 * alpha * beta * g) / den;
  if (!(gamma2 >= -kReachTolerance * r2 / den)) return false;
  const double gamma = std::sqrt(std::max(gamma2, 0.0));
  const Eigen::Vector3d c0 = alpha * u1 + beta * u2;
  const Eigen::Vector3d n = gamma * u1.cross(u2);

  // The candidate nearest (n1, n2), compared on approximate angles (both are computed
  // exactly only for the one chosen). Where an angle is undefined (w or c along u2, c or v
  // along u1: a singular configuration) the comparison is arbitrary and exactTurn() takes
  // q_near's angle.
  Eigen::Vector3d c = c0 + n;
  RawTurn inner = rawAngleTaking(u2, w, c);
  RawTurn outer = rawAngleTaking(u1, c, v);
  if (gamma > 0.0) {
    const Eigen::Vector3d c_minus = c0 - n;
    const RawTurn inner_minus = rawAngleTaking(u2, w, c_minus);
    const RawTurn outer_minus = rawAngleTaking(u1, c_minus, v);
    const auto distance = [n1, n2](const RawTurn& o, const RawTurn& i) {
      const double d1 = wrapToPi(approxAtan2(o.s, o.c) - n1);
      const double d2 = wrapToPi(approxAtan2(i.s, i.c) - n2);
      return d1 * d1 + d2 * d2;
    };
    if (distance(outer_minus, inner_minus) < distance(outer, inner)) {
      c = c_minus;
      inner = inner_minus;
      outer = outer_minus;
    }
  }
  t1 = exactTurn(outer, defined(outer, c, v), n1);
  t2 = exactTurn(inner, defined(inner, w, c), n2);
  return true;
}

struct Line {
  Eigen::Vector3d point;
  Eigen::Vector3d direction;  // unit
};

/// Closest points of two non-parallel lines: their distance and the midpoint.
double lineDistance(const Line& l1, const Line& l2, Eigen::Vector3d* midpoint) {
  const Eigen::Vector3d r = l1.point - l2.point;
  const double b = l1.direction.dot(l2.direction);
  const double d = l1.direction.dot(r);
  const double e = l2.direction.dot(r);
  const double den = 1.0 - b * b;
  const double t1 = (b * e - d) / den;
  const double t2 = (e - b * d) / den;
  const Eigen::Vector3d c1 = l1.point + t1 * l1.direction;
  const Eigen::Vector3d c2 = l2.point + t2 * l2.direction;
  if (midpoint != nullptr) *midpoint = 0.5 * (c1 + c2);
  return (c1 - c2).norm();
}

double pointLineDistance(const Eigen::Vector3d& x, const Line& l) {
  const Eigen::Vector3d r = x - l.point;
  return (r - r.dot(l.direction) * l.direction).norm();
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

bool fail(std::string* why, const std::string& message) {
  if (why != nullptr) *why = message;
  return false;
}

}  // namespace

const char* toString(LegIkStatus status) {
  switch (status) {
    case LegIkStatus::Ok:
      return "ok";
    case LegIkStatus::Unreachable:
      return "unreachable";
    case LegIkStatus::NotApplicable:
      return "not applicable";
    case LegIkStatus::InvalidInput:
      return "invalid input";
  }
  return "unknown";
}

bool LegIk::init(const KinematicModel& model, const std::array<int, 6>& leg_joints,
                 int sole_frame, std::string* why) {
  applicable_ = false;
  const auto jointName = [&](int j) { return model.jointNames()[static_cast<size_t>(j)]; };

  // Indices and joint types.
  for (size_t k = 0; k < 6; ++k) {
    const int j = leg_joints[k];
    if (j < 0 || j >= model.numJoints())
      return fail(why, "leg joint " + std::to_string(k) + " has index " + std::to_string(j) +
                           ", not a joint of the model (" + std::to_string(model.numJoints()) +
                           " joints)");
    if (model.jointType(j) != KinematicModel::JointType::Revolute)
      return fail(why, "leg joint " + jointName(j) + " is not revolute");
  }
  if (sole_frame < 0 || sole_frame >= model.numFrames())
    return fail(why, "sole frame index " + std::to_string(sole_frame) + " is not a frame of the model (" +
                         std::to_string(model.numFrames()) + " frames)");
  const std::string& sole_name = model.frameNames()[static_cast<size_t>(sole_frame)];

  // The path base -> sole: exactly the six leg joints in order, plus fixed placements.
  std::vector<int> path;  // frames below the base, base side first
  for (int f = sole_frame; f > 0; f = model.frameParent(f)) path.push_back(f);
  std::reverse(path.begin(), path.end());
  std::vector<int> path_joints;
  for (int f : path)
    if (model.frameJoint(f) >= 0) path_joints.push_back(model.frameJoint(f));
  if (path_joints != std::vector<int>(leg_joints.begin(), leg_joints.end())) {
    std::string found;
    for (int j : path_joints) found += (found.empty() ? "" : ", ") + jointName(j);
    std::string wanted;
    for (int j : leg_joints) wanted += (wanted.empty() ? "" : ", ") + jointName(j);
    return fail(why, "the chain from " + model.baseFrameName() + " to " + sole_name +
                         " has the actuated joints [" + found + "], not the leg joints [" +
                         wanted + "] in this order");
  }

  // Fixed transforms: G[k] from J(k-1)'s frame (the base for k = 0) to Jk's zero frame,
  // G[6] from J5 to the sole. X[k]: Jk's frame in the base at zero angles.
  std::array<Eigen::Isometry3d, 7> G;
  {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    size_t k = 0;
    for (int f : path) {
      T = T * model.framePlacement(f);
      if (model.frameJoint(f) >= 0) {
        G[k++] = T;
        T = Eigen::Isometry3d::Identity();
      }
    }
    G[6] = T;
  }
  std::array<Eigen::Isometry3d, 7> X;
  X[0] = G[0];
  for (size_t k = 1; k < 7; ++k) X[k] = X[k - 1] * G[k];
  std::array<Eigen::Vector3d, 6> axis_local;
  std::array<Line, 6> axis_line;
  for (size_t k = 0; k < 6; ++k) {
    axis_local[k] = model.jointAxisLocal(leg_joints[k]);
    axis_line[k] = {X[k].translation(), X[k].linear() * axis_local[k]};
  }
  const auto parallel = [&](size_t k1, size_t k2) {
    return axis_line[k1].direction.cross(axis_line[k2].direction).norm() < kMinAxisSine;
  };
  const auto name = [&](size_t k) { return jointName(leg_joints[k]); };

  // Spherical hip: axes 0, 1 meet at H, axis 2 passes through H.
  for (size_t k : {size_t{0}, size_t{1}})
    if (parallel(k, k + 1))
      return fail(why, "hip axes of " + name(k) + " and " + name(k + 1) +
                           " are parallel (the hip angles need consecutive axes that are not)");
  Eigen::Vector3d hip;
  const double d01 = lineDistance(axis_line[0], axis_line[1], &hip);
  if (d01 > kIntersectionTolerance_m)
    return fail(why, "no spherical hip: the axes of " + name(0) + " and " + name(1) +
                         " do not intersect (" + fmt(d01) + " m apart)");
  const double d2 = pointLineDistance(hip, axis_line[2]);
  if (d2 > kIntersectionTolerance_m)
    return fail(why, "no spherical hip: the axis of " + name(2) + " passes " + fmt(d2) +
                         " m from the point where the axes of " + name(0) + " and " + name(1) +
                         " meet");

  // Ankle: axes 4 and 5 meet at A.
  if (parallel(4, 5))
    return fail(why, "ankle axes of " + name(4) + " and " + name(5) + " are parallel");
  Eigen::Vector3d ankle;
  const double d45 = lineDistance(axis_line[4], axis_line[5], &ankle);
  if (d45 > kIntersectionTolerance_m)
    return fail(why, "the ankle axes of " + name(4) + " and " + name(5) + " do not intersect (" +
                         fmt(d45) + " m apart)");

  // Knee: H and A in K = J3's zero frame (at zero angles J3's frame is K).
  const Eigen::Vector3d u = axis_local[3];
  const Eigen::Vector3d h = X[3].inverse() * hip;
  const Eigen::Vector3d a = X[3].inverse() * ankle;
  const Eigen::Vector3d h_normal = h - h.dot(u) * u;
  const Eigen::Vector3d a_normal = a - a.dot(u) * u;
  if (h_normal.norm() < kMinKneeLever_m)
    return fail(why, "the knee axis of " + name(3) + " passes " + fmt(h_normal.norm()) +
                         " m from the hip point: the knee does not change the hip-ankle distance");
  if (a_normal.norm() < kMinKneeLever_m)
    return fail(why, "the knee axis of " + name(3) + " passes " + fmt(a_normal.norm()) +
                         " m from the ankle point: the knee does not change the hip-ankle distance");
  // h . Rot(u, q) a = (h.u)(a.u) + alpha cos q + beta sin q = (h.u)(a.u) + rho cos(q - phi).
  const double alpha = h_normal.dot(a_normal);
  const double beta = h.dot(u.cross(a));
  const double phi = std::atan2(beta, alpha);

  knee_axis_ = u;
  knee_h_ = h;
  knee_a_ = a;
  knee_rho_ = std::hypot(alpha, beta);
  knee_const_ = h.squaredNorm() + a.squaredNorm() - 2.0 * h.dot(u) * a.dot(u);
  knee_straight_ = std::remainder(phi + M_PI, kTwoPi);
  knee_straight_c_ = std::cos(knee_straight_);
  knee_straight_s_ = std::sin(knee_straight_);
  distance_min_ = std::sqrt(std::max(knee_const_ - 2.0 * knee_rho_, 0.0));
  distance_max_ = std::sqrt(knee_const_ + 2.0 * knee_rho_);

  fixed_j3_j4_ = G[4].linear();
  ankle_axis_[0] = axis_local[4];
  ankle_axis_[1] = G[5].linear() * axis_local[5];
  ankle_w_fixed_ = G[5].linear() * G[6].linear();
  ankle_in_sole_ = X[6].inverse() * ankle;

  for (size_t k = 0; k < 3; ++k) hip_axis_[k] = axis_line[k].direction;
  hip_in_base_ = hip;
  // Any unit vector normal to the third hip axis.
  const Eigen::Vector3d& u2 = hip_axis_[2];
  const Eigen::Vector3d seed =
      std::abs(u2.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  hip_q2_ref_ = u2.cross(seed).normalized();
  // Fixed rotations base -> K (X[3] is K in the base at zero angles).
  hip_fixed_t_axis2_ = X[3].linear().transpose() * u2;
  hip_fixed_t_ref_ = X[3].linear().transpose() * hip_q2_ref_;
  applicable_ = true;

  // Self-check against the model's own forward kinematics at a few generic angles (knee
  // bent either way): catches any form of chain the analysis above would have missed.
  KinematicData data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.numJoints());
  const std::array<std::array<double, 6>, 2> samples{
      {{0.31, -0.17, -0.43, 0.0, 0.21, -0.13}, {-0.23, 0.11, 0.37, 0.0, -0.29, 0.19}}};
  for (size_t n = 0; n < samples.size(); ++n) {
    std::array<double, 6> truth = samples[n];
    truth[3] = knee_straight_ + (n == 0 ? 0.7 : -0.6);
    for (size_t k = 0; k < 6; ++k) q[leg_joints[k]] = truth[k];
    forwardKinematics(model, data, Eigen::Isometry3d::Identity(), q);
    std::array<double, 6> out{};
    const LegIkStatus status = solve(framePose(data, sole_frame), truth.data(), out.data());
    double err = 0.0;
    for (size_t k = 0; k < 6; ++k) err = std::max(err, std::abs(out[k] - truth[k]));
    if (status != LegIkStatus::Ok || !(err < kSelfCheckTolerance_rad)) {
      applicable_ = false;
      return fail(why, std::string("self-check failed: the closed form does not invert the model's ") +
                           "forward kinematics (" + toString(status) + ", error " + fmt(err) +
                           " rad): a chain form the analysis does not cover");
    }
  }
  if (why != nullptr) why->clear();
  return true;
}

LegIkStatus LegIk::solve(const Eigen::Isometry3d& sole_in_base, const double* q_near,
                         double* q_out, double* cos_sin_out) const noexcept {
  if (!applicable_) return LegIkStatus::NotApplicable;
  if (q_near == nullptr || q_out == nullptr || !sole_in_base.matrix().allFinite())
    return LegIkStatus::InvalidInput;
  for (int k = 0; k < 6; ++k)
    if (!std::isfinite(q_near[k])) return LegIkStatus::InvalidInput;
  const Eigen::Matrix3d R_base_sole = sole_in_base.linear();

  // 1. Knee from |H - A| (law of cosines, see the header): with delta the bend from
  //    straight, |H - A|^2 = knee_const_ + 2 rho cos(delta).
  const Eigen::Vector3d hip_from_ankle_sole =
      R_base_sole.transpose() * (hip_in_base_ - sole_in_base.translation()) - ankle_in_sole_;
  const double cos_delta = (hip_from_ankle_sole.squaredNorm() - knee_const_) / (2.0 * knee_rho_);
  if (!(std::abs(cos_delta) <= 1.0 + kReachTolerance)) return LegIkStatus::Unreachable;
  const double cd = std::clamp(cos_delta, -1.0, 1.0);
  const double side = wrapToPi(q_near[3] - knee_straight_) >= 0.0 ? 1.0 : -1.0;
  const double sd = side * std::sqrt(1.0 - cd * cd);
  // q3 = q_straight + delta, delta bent to q_near's side; its cos and sin by the sum formulas.
  const double knee_angle = nearest(knee_straight_ + side * std::acos(cd), q_near[3]);
  const double knee_c = knee_straight_c_ * cd - knee_straight_s_ * sd;
  const double knee_s = knee_straight_s_ * cd + knee_straight_c_ * sd;

  // 2. Ankle: the hip direction seen from the foot (w, sole side) against the same seen
  //    from the shank (v, J4's zero frame).
  const Eigen::Vector3d v =
      fixed_j3_j4_.transpose() * (rotate(knee_axis_, knee_c, -knee_s, knee_h_) - knee_a_);
  const Eigen::Vector3d w = ankle_w_fixed_ * hip_from_ankle_sole;
  Turn ankle0{};
  Turn ankle1{};
  if (!rotationsTaking(ankle_axis_[0], ankle_axis_[1], w, v, q_near[4], q_near[5], ankle0, ankle1))
    return LegIkStatus::Unreachable;

  // 3. Hip: Rot(u0, q0) Rot(u1, q1) Rot(u2, q2) = N = R_base_sole (F R_K_sole)^T, F the
  //    fixed rotations base -> K, R_K_sole = Rot(knee) fixed_j3_j4_ Rot(ankle 0) Rot(ankle 1)
  //    ankle_w_fixed_. Only N's images of u2 and of a normal of u2 are needed:
  //    matrix-vector products.
  const auto N_times = [&](const Eigen::Vector3d& hip_fixed_t_x) {
    const Eigen::Vector3d y = fixed_j3_j4_.transpose() * rotate(knee_axis_, knee_c, -knee_s, hip_fixed_t_x);
    const Eigen::Vector3d z = rotate(ankle_axis_[1], ankle1.c, -ankle1.s,
                                     rotate(ankle_axis_[0], ankle0.c, -ankle0.s, y));
    return Eigen::Vector3d(R_base_sole * (ankle_w_fixed_.transpose() * z));
  };
  Turn hip0{};
  Turn hip1{};
  if (!rotationsTaking(hip_axis_[0], hip_axis_[1], hip_axis_[2], N_times(hip_fixed_t_axis2_),
                       q_near[0], q_near[1], hip0, hip1))
    return LegIkStatus::Unreachable;
  // Rot(u2, q2) = Rot(u1, -q1) Rot(u0, -q0) N: the angle that turns a normal of u2 onto
  // its image.
  const Eigen::Vector3d ref_image =
      rotate(hip_axis_[1], hip1.c, -hip1.s, rotate(hip_axis_[0], hip0.c, -hip0.s, N_times(hip_fixed_t_ref_)));
  const Turn hip2 = angleTaking(hip_axis_[2], hip_q2_ref_, ref_image, q_near[2]);

  q_out[0] = hip0.angle;
  q_out[1] = hip1.angle;
  q_out[2] = hip2.angle;
  q_out[3] = knee_angle;
  q_out[4] = ankle0.angle;
  q_out[5] = ankle1.angle;
  if (cos_sin_out != nullptr) {
    const Turn knee{knee_angle, knee_c, knee_s};
    const Turn* turns[6] = {&hip0, &hip1, &hip2, &knee, &ankle0, &ankle1};
    for (size_t k = 0; k < 6; ++k) {
      cos_sin_out[2 * k] = turns[k]->c;
      cos_sin_out[2 * k + 1] = turns[k]->s;
    }
  }
  return LegIkStatus::Ok;
}

}  // namespace softwalk
