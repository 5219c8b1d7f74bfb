// Swing-foot trajectory from the lift-off sole pose to the touch-down sole pose over one
// single support phase (the paper, section V, only says the swinging foot is "the
// interpolated trajectory of the ankle in the air"; this is our choice, documented in
// docs/walking_pattern.md).
//
// With T the swing duration and f the vertical-only fraction:
// - Horizontal position and yaw follow the quintic blend s(u) = 10u^3 - 15u^4 + 6u^5 over
//   [f T, (1 - f) T]: zero velocity and zero acceleration at both ends. Before f T and
//   after (1 - f) T they hold the lift-off resp. touch-down values, so with f > 0 the foot
//   leaves and meets the ground vertically (no scuffing on gravel).
// - Height: two quintic pieces, lift-off height -> apex over [0, T/2] and apex ->
//   touch-down height over [T/2, T], the apex `apex_height_m` above the higher end. Each
//   piece has zero velocity and acceleration at its ends, so the vertical velocity is zero
//   at lift-off, apex and touch-down and the height is monotonic on each half: the sole
//   never goes below the lower of its two end heights.
// - Yaw turns by the shortest angle; the yaw output is continuous (not wrapped).
// All values are analytic (position, velocity, acceleration), world frame, and
// evaluation is allocation- and exception-free.
#pragma once

#include "softwalk/footstep_plan.hpp"

#include <Eigen/Core>

namespace softwalk {

struct SwingTrajectoryConfig {
  double apex_height_m = 0.04;  ///< above the higher of lift-off and touch-down [m], >= 0
  /// Fraction of the swing duration spent moving vertically only, at take-off and again
  /// at landing, in [0, 0.5).
  double vertical_phase_fraction = 0.0;
};

/// Throws std::invalid_argument naming the field.
void validateSwingTrajectoryConfig(const SwingTrajectoryConfig& config);

struct SwingSample {
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_world = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
  double yaw_acceleration_rad_s2 = 0.0;
};

class SwingTrajectory {
 public:
  /// Sets the trajectory. Returns false (and leaves it unchanged) if a value is not
  /// finite, duration_s <= 0, or the config is out of range. No allocation, no throw.
  bool set(const FootPose& liftoff, const FootPose& touchdown, double duration_s,
           const SwingTrajectoryConfig& config) noexcept;

  /// Sample at `time_since_liftoff_s`, clamped to [0, duration]: the lift-off pose at
  /// rest before, the touch-down pose at rest after.
  SwingSample evaluate(double time_since_liftoff_s) const noexcept;

  /// Moves the touch-down position (x, y) during the swing (step adjustment): from
  /// `time_since_liftoff_s` on, the horizontal motion is a quintic that starts with the
  /// current motion's position, velocity and acceleration (the foot's motion stays C2) and
  /// reaches new_touchdown_xy at rest when the horizontal motion ends, or `max_duration_s`
  /// from now if that is sooner and positive (after a push the robot tips onto the swing
  /// foot early). False (nothing changed) if a value is not finite or less than
  /// `min_remaining_s` of the horizontal motion is left. Samples before
  /// `time_since_liftoff_s` are not kept.
  bool retarget(double time_since_liftoff_s, const Eigen::Vector2d& new_touchdown_xy,
                double min_remaining_s, double max_duration_s = 0.0) noexcept;

  double duration() const { return duration_s_; }
  const FootPose& liftoff() const { return liftoff_; }
  const FootPose& touchdown() const { return touchdown_; }
  /// Yaw at touch-down, continuous with the lift-off yaw (may differ from
  /// touchdown().yaw_rad by a multiple of 2 pi).
  double endYaw() const { return end_yaw_rad_; }
  /// Height of the apex (world z) [m].
  double apexHeight() const { return apex_z_; }

 private:
  FootPose liftoff_;
  FootPose touchdown_;
  double yaw_change_rad_ = 0.0;  ///< shortest turn from lift-off to touch-down
  double end_yaw_rad_ = 0.0;     ///< continuous with the lift-off yaw
  double duration_s_ = 1.0;
  double horizontal_start_s_ = 0.0;
  double horizontal_duration_s_ = 1.0;
  double apex_z_ = 0.0;
  // retarget(): the horizontal motion from correction_start_s_, a quintic per axis in
  // tau = t - correction_start_s_, at rest at correction_end_ from correction_end_s_ on.
  bool corrected_ = false;
  double correction_start_s_ = 0.0;
  double correction_end_s_ = 0.0;
  Eigen::Matrix<double, 2, 6> correction_coeffs_ = Eigen::Matrix<double, 2, 6>::Zero();
  Eigen::Vector2d correction_end_ = Eigen::Vector2d::Zero();
  void retargeted(double t, Eigen::Vector2d& p, Eigen::Vector2d& v, Eigen::Vector2d& acc) const noexcept;
};

/// The quintic blend s(u) = 10u^3 - 15u^4 + 6u^5 and its first two derivatives in u, for u
/// clamped to [0, 1] (outside, the derivatives are zero).
struct QuinticBlend {
  double s = 0.0, ds = 0.0, dds = 0.0;
};
QuinticBlend quinticBlend(double u) noexcept;

}  // namespace softwalk
