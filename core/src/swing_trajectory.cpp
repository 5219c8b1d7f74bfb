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
  corrected_ = false;
  correction_coeffs_.setZero();
  correction_end_.setZero();
  return true;
}

void SwingTrajectory::retargeted(double t, Eigen::Vector2d& p, Eigen::Vector2d& v, Eigen::Vector2d& acc) const noexcept {
  if (t >= correction_end_s_) {
    p = correction_end_;
    v.setZero();
    acc.setZero();
    return;
  }
  const double tau = std::max(0.0, t - correction_start_s_);
  for (int a = 0; a < 2; ++a) {
    const auto k = correction_coeffs_.row(a);
    p[a] = k[0] + tau * (k[1] + tau * (k[2] + tau * (k[3] + tau * (k[4] + tau * k[5]))));
    v[a] = k[1] + tau * (2.0 * k[2] + tau * (3.0 * k[3] + tau * (4.0 * k[4] + tau * 5.0 * k[5])));
    acc[a] = 2.0 * k[2] + tau * (6.0 * k[3] + tau * (12.0 * k[4] + tau * 20.0 * k[5]));
  }
}

bool SwingTrajectory::retarget(double time_since_liftoff_s, const Eigen::Vector2d& new_touchdown_xy,
                               double min_remaining_s, double max_duration_s) noexcept {
  const double end = horizontal_start_s_ + horizontal_duration_s_;
  const double t0 = std::max(time_since_liftoff_s, horizontal_start_s_);
  const double left = end - t0;
  if (!std::isfinite(time_since_liftoff_s) || !new_touchdown_xy.allFinite() || !std::isfinite(min_remaining_s) ||
      !(left >= min_remaining_s) || !(left > 0.0) || std::isnan(max_duration_s))
    return false;
  const double T = max_duration_s > 0.0 ? std::min(left, max_duration_s) : left;
  // From the horizontal motion as it is at t0 (planned or already re-targeted).
  const SwingSample now = evaluate(t0);
  const Eigen::Vector2d p0 = now.position_world.head<2>();
  const Eigen::Vector2d v0 = now.velocity_world.head<2>();
  const Eigen::Vector2d a0 = now.acceleration_world.head<2>();
  // Quintic from (p0, v0, a0) at tau = 0 to (target, 0, 0) at tau = T.
  const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  for (int a = 0; a < 2; ++a) {
    const double h = new_touchdown_xy[a] - p0[a];
    auto k = correction_coeffs_.row(a);
    k[0] = p0[a];
    k[1] = v0[a];
    k[2] = 0.5 * a0[a];
    k[3] = (20.0 * h - 12.0 * v0[a] * T - 3.0 * a0[a] * T2) / (2.0 * T3);
    k[4] = (-30.0 * h + 16.0 * v0[a] * T + 3.0 * a0[a] * T2) / (2.0 * T4);
    k[5] = (12.0 * h - 6.0 * v0[a] * T - a0[a] * T2) / (2.0 * T5);
  }
  correction_start_s_ = t0;
  correction_end_s_ = t0 + T;
  correction_end_ = new_touchdown_xy;
  corrected_ = true;
  touchdown_.position_world.head<2>() = new_touchdown_xy;
  return true;
}

SwingSample SwingTrajectory::evaluate(double time_since_liftoff_s) const noexcept {
  const double t = std::clamp(std::isfinite(time_since_liftoff_s) ? time_since_liftoff_s : 0.0,
                              0.0, duration_s_);
  SwingSample out;

  // Horizontal position and yaw: one quintic blend over the non-vertical window.
  const QuinticBlend h = quinticBlend((t - horizontal_start_s_) / horizontal_duration_s_);
  const Eigen::Vector2d delta_xy = touchdown_.position_world.head<2>() - liftoff_.position_world.head<2>();
  const double inv_t = 1.0 / horizontal_duration_s_;
  out.position_world.head<2>() = liftoff_.position_world.head<2>() + h.s * delta_xy;
  out.velocity_world.head<2>() = (h.ds * inv_t) * delta_xy;
  out.acceleration_world.head<2>() = (h.dds * inv_t * inv_t) * delta_xy;
  out.yaw_rad = liftoff_.yaw_rad + h.s * yaw_change_rad_;
  out.yaw_rate_rad_s = h.ds * inv_t * yaw_change_rad_;
  out.yaw_acceleration_rad_s2 = h.dds * inv_t * inv_t * yaw_change_rad_;
  if (corrected_ && t >= correction_start_s_) {
    // Re-targeted (step adjustment): the horizontal motion from then on.
    Eigen::Vector2d p, v, acc;
    retargeted(t, p, v, acc);
    out.position_world.head<2>() = p;
    out.velocity_world.head<2>() = v;
    out.acceleration_world.head<2>() = acc;
  }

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
