#include "softwalk/swing_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace softwalk {

namespace {

bool finitePose(const FootPose& pose) {
  return pose.position_world.allFinite() && std::isfinite(pose.yaw_rad);
}

bool configValid(const SwingTrajectoryConfig& config) {
  return std::isfinite(config.apex_height_m) && config.apex_height_m >= 0.0 &&
         std::isfinite(config.vertical_phase_fraction) && config.vertical_phase_fraction >= 0.0 &&
         config.vertical_phase_fraction < 0.5;
}

// One quintic piece from z0 (at t = 0) to z1 (at t = duration), at rest at both ends.
void quinticPiece(double z0, double z1, double t, double duration, double* z, double* dz,
                  double* ddz) {
  const QuinticBlend b = quinticBlend(t / duration);
  const double dz_total = z1 - z0;
  *z = z0 + dz_total * b.s;
  *dz = dz_total * b.ds / duration;
  *ddz = dz_total * b.dds / (duration * duration);
}

}  // namespace

QuinticBlend quinticBlend(double u) noexcept {
  QuinticBlend b;
  if (!(u > 0.0)) return b;  // also NaN: at the start, at rest
  if (u >= 1.0) {
    b.s = 1.0;
    return b;
  }
  const double u2 = u * u, u3 = u2 * u;
  b.s = u3 * (10.0 + u * (-15.0 + 6.0 * u));
  b.ds = 30.0 * u2 * (1.0 + u * (-2.0 + u));    // 30u^2 (1 - u)^2
  b.dds = 60.0 * u * (1.0 + u * (-3.0 + 2.0 * u));  // 60u (1 - u)(1 - 2u)
  return b;
}

void validateSwingTrajectoryConfig(const SwingTrajectoryConfig& config) {
  if (!std::isfinite(config.apex_height_m) || config.apex_height_m < 0.0) {
    std::ostringstream os;
    os << "swing: apex_height_m must be finite and >= 0 (got " << config.apex_height_m << ")";
    throw std::invalid_argument(os.str());
  }
  if (!std::isfinite(config.vertical_phase_fraction) || config.vertical_phase_fraction < 0.0 ||
      config.vertical_phase_fraction >= 0.5) {
    std::ostringstream os;
    os << "swing: vertical_phase_fraction must be in [0, 0.5) (got "
       << config.vertical_phase_fraction << ")";
    throw std::invalid_argument(os.str());
  }
}

bool SwingTrajectory::set(const FootPose& liftoff, const FootPose& touchdown, double duration_s,
                          const SwingTrajectoryConfig& config) noexcept {
  if (!finitePose(liftoff) || !finitePose(touchdown) || !std::isfinite(duration_s) ||
      duration_s <= 0.0 || !configValid(config))
    return false;
  liftoff_ = liftoff;
  touchdown_ = touchdown;
  yaw_change_rad_ = wrapAngle(touchdown.yaw_rad - liftoff.yaw_rad);
  // Touch-down yaw given continuously with the lift-off yaw (|difference| <= pi) is kept
  // bit-exact; otherwise the end yaw is the lift-off yaw plus the shortest turn.
  end_yaw_rad_ = std::abs(touchdown.yaw_rad - liftoff.yaw_rad) <= 3.14159265358979323846
                     ? touchdown.yaw_rad
                     : liftoff.yaw_rad + yaw_change_rad_;
  duration_s_ = duration_s;
  horizontal_start_s_ = config.vertical_phase_fraction * duration_s;
  horizontal_duration_s_ = duration_s - 2.0 * horizontal_start_s_;
  apex_z_ = std::max(liftoff.position_world.z(), touchdown.position_world.z()) + config.apex_height_m;
  return true;
}

SwingSample SwingTrajectory::evaluate(double time_since_liftoff_s) const noexcept {
  const double t = std::clamp(std::isfinite(time_since_liftoff_s) ? time_since_liftoff_s : 0.0,
                              0.0, duration_s_);
  SwingSample out;

  // Horizontal position and yaw: one quintic blend over the non-vertical window.
  const QuinticBlend h = quinticBlend((t - horizontal_start_s_) / horizontal_duration_s_);
  const Eigen::Vector2d delta_xy =
      touchdown_.position_world.head<2>() - liftoff_.position_world.head<2>();
  const double inv_t = 1.0 / horizontal_duration_s_;
  out.position_world.head<2>() = liftoff_.position_world.head<2>() + h.s * delta_xy;
  out.velocity_world.head<2>() = (h.ds * inv_t) * delta_xy;
  out.acceleration_world.head<2>() = (h.dds * inv_t * inv_t) * delta_xy;
  out.yaw_rad = liftoff_.yaw_rad + h.s * yaw_change_rad_;
  out.yaw_rate_rad_s = h.ds * inv_t * yaw_change_rad_;
  out.yaw_acceleration_rad_s2 = h.dds * inv_t * inv_t * yaw_change_rad_;

  // Height: up to the apex over the first half, down over the second.
  const double half = 0.5 * duration_s_;
  double z = 0.0, dz = 0.0, ddz = 0.0;
  if (t < half)
    quinticPiece(liftoff_.position_world.z(), apex_z_, t, half, &z, &dz, &ddz);
  else
    quinticPiece(apex_z_, touchdown_.position_world.z(), t - half, half, &z, &dz, &ddz);
  out.position_world.z() = z;
  out.velocity_world.z() = dz;
  out.acceleration_world.z() = ddz;

  // Exact end pose: the landing sole is exactly where the plan says.
  if (t >= duration_s_) {
    out.position_world = touchdown_.position_world;
    out.yaw_rad = end_yaw_rad_;
  }
  return out;
}

}  // namespace softwalk
