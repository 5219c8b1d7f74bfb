// Footstep plans for the walking pattern generator: the sequence of sole poses the feet
// land on, with the timing of each step. Built at init (or outside the control tick) from
// either a few walk parameters or an explicit list; the WPG copies the steps into its own
// fixed-capacity queue (WalkingPatternGenerator::appendFootstep), so a plain std::vector
// is fine here.
//
// Conventions (docs/walking_pattern.md):
// - A sole pose is the world position of the centre of the sole's contact rectangle and
//   its yaw about the world z axis; the feet are flat.
// - A step moves one foot. Its timing is one double support phase (DSP, both feet down,
//   the ZMP moving onto the foot that will support) followed by one single support phase
//   (SSP, the stepping foot in the air). After the last step another DSP of the last
//   step's DSP duration brings the ZMP back to the middle of the feet.
// - The stance frame: origin at the midpoint of the two initial sole centres, x along the
//   feet's mean heading, z up. Parametric walks go straight along its x axis.
#pragma once

#include "softwalk/robot_description.hpp"

#include <Eigen/Core>

#include <array>
#include <optional>
#include <vector>

namespace softwalk {

/// Pose of a flat sole: centre of its contact rectangle (world) and yaw about world z.
struct FootPose {
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();  ///< [m]
  double yaw_rad = 0.0;
};

/// The two sole poses measured when the walk starts, indexed by index(Side).
struct InitialStance {
  std::array<FootPose, 2> feet{};

  /// The stance frame origin: midpoint of the two sole centres [m, world].
  Eigen::Vector3d midpointWorld() const;
  /// Mean heading of the two feet (circular mean) [rad].
  double headingYaw() const;
};

/// One step: `side` lifts off, swings for ssp_duration_s and lands at `touchdown`.
struct Footstep {
  Side side = Side::Right;
  FootPose touchdown;            ///< where the sole lands (world)
  double ssp_duration_s = 1.0;   ///< swing (single support) duration [s]
  double dsp_duration_s = 2.0;   ///< double support before the swing [s]
};

/// Straight walk along the stance frame's x axis.
struct FootstepPlanParameters {
  int num_steps = 4;
  /// Advance of each footstep over the previous footstep of the other foot along the
  /// walking direction [m] (the usual "step length": each foot moves twice this much in a
  /// swing, except the first and a closing last step). Negative walks backwards.
  double step_length_m = 0.2 / 3.0;
  /// Lateral distance between the left and right sole centres [m] (> 0); 0: the initial
  /// stance's (the robot's own at half-sitting, so the walk scales with the robot).
  double step_width_m = 0.0;
  double ssp_duration_s = 1.0;
  double dsp_duration_s = 2.0;
  Side first_swing_side = Side::Right;
  /// The last step lands beside the other foot (zero advance) so the walk ends with the
  /// feet side by side. It is one of the num_steps.
  bool close_feet_at_end = true;
};

/// One entry of an explicit list. The pose is in the world frame or in the stance frame
/// (see FootstepFrame); durations default to the list's defaults.
struct FootstepSpec {
  Side side = Side::Right;
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
  /// Sole height; unset means on the initial stance's ground height (the stance
  /// midpoint's z), in either frame.
  std::optional<double> z_m;
  std::optional<double> ssp_duration_s;
  std::optional<double> dsp_duration_s;
};

enum class FootstepFrame { World, InitialStance };

struct FootstepPlan {
  InitialStance initial;
  std::vector<Footstep> steps;

  /// Time from the start of the first DSP to the end of the DSP after the last step [s].
  double walkDuration() const;
  /// Sole pose of each foot once every step has landed.
  std::array<FootPose, 2> finalFeet() const;
};

/// Throws std::invalid_argument with one clear message on invalid parameters (count < 1,
/// non-finite values, width or durations not strictly positive), then validates the
/// result (validateFootstepPlan).
FootstepPlan makeFootstepPlan(const InitialStance& initial, const FootstepPlanParameters& params);

/// Explicit list. default_ssp_s / default_dsp_s are used where a spec leaves them unset.
/// Throws std::invalid_argument as validateFootstepPlan does.
FootstepPlan makeFootstepPlan(const InitialStance& initial, const std::vector<FootstepSpec>& specs,
                              FootstepFrame frame, double default_ssp_s, double default_dsp_s);

/// Throws std::invalid_argument naming the first offending step or value: non-finite
/// poses, durations not strictly positive, a step whose sole centre lands within
/// `min_foot_separation_m` of the other foot's sole centre.
void validateFootstepPlan(const FootstepPlan& plan, double min_foot_separation_m = 0.05);

/// Wraps an angle to (-pi, pi].
double wrapAngle(double angle_rad);

}  // namespace softwalk
