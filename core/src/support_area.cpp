// Support area of the reference's contacts: see softwalk/support_area.hpp.
#include "softwalk/support_area.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace softwalk {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

}  // namespace

double tiltDeg(const Eigen::Matrix3d& R_world_body) noexcept {
  // R(2, 2) is the world z component of the body z axis: the cosine of the tilt.
  return std::acos(std::clamp(R_world_body(2, 2), -1.0, 1.0)) * kRadToDeg;
}

double yawOf(const Eigen::Matrix3d& R) noexcept { return std::atan2(R(1, 0), R(0, 0)); }

geometry2d::ConvexPolygon supportPolygon(StancePhase phase, const EstimatorOutput& est,
                                         const SoleGeometry& sole) noexcept {
  geometry2d::ConvexPolygon support;
  for (Side s : kSides) {
    if (!inContact(phase, s)) continue;
    const Eigen::Isometry3d& X = est[s].sole_pose_world;
    const geometry2d::ConvexPolygon rect = geometry2d::makeRectangle(
        X.translation().head<2>(), yawOf(X.linear()), sole.half_length_m, sole.half_width_m);
    support = support.empty() ? rect : geometry2d::convexHull(support, rect);
  }
  return support;
}

SupportBox supportBoundingBox(StancePhase phase, const EstimatorOutput& est,
                              const SoleGeometry& sole) noexcept {
  // Start from the empty interval [+inf, -inf] on each axis; a rectangle of heading yaw
  // extends |cos| hl + |sin| hw along x and |sin| hl + |cos| hw along y from its centre.
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  for (Side s : kSides) {
    if (!inContact(phase, s)) continue;
    const Eigen::Isometry3d& X = est[s].sole_pose_world;
    const double yaw = yawOf(X.linear());
    const double c = std::abs(std::cos(yaw)), sn = std::abs(std::sin(yaw));
    const double half[2] = {c * sole.half_length_m + sn * sole.half_width_m,
                            sn * sole.half_length_m + c * sole.half_width_m};
    for (int a = 0; a < 2; ++a) {
      lo[a] = std::min(lo[a], X.translation()[a] - half[a]);
      hi[a] = std::max(hi[a], X.translation()[a] + half[a]);
    }
  }
  SupportBox box;
  box.valid = true;
  for (int a = 0; a < 2; ++a) {
    const bool any = lo[a] <= hi[a];  // false while still the empty interval (or NaN)
    box.min_world[a] = any ? lo[a] : std::numeric_limits<double>::quiet_NaN();
    box.max_world[a] = any ? hi[a] : std::numeric_limits<double>::quiet_NaN();
    box.valid = box.valid && any;
  }
  return box;
}

}  // namespace softwalk
